"""Warp kernels of warpgecko, installed as ``warpgecko.kernels``.

Every module here is a set of *factories* keyed by the floating-point type
(``wp.float64`` by default, ``wp.float32`` where measured to be good enough):
``rotations(dtype)``, ``rod(dtype)``, ... return namespaces of ``wp.func`` and
``wp.kernel`` objects specialised for that type, built once and cached.

Units everywhere: nm, nN, GPa (= nN/nm^2), aJ (= nN nm).
"""
