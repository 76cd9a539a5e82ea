"""Generic kernels for local stencil terms of an energy.

A *stencil function* returns a local energy W (aJ) together with its negative gradient, the
generalized forces on the stencil's degrees of freedom (nN on nodes, aJ on frames). Three shapes:

* ``edge``:  func(p, live, s, x_i, x_j, q_f) -> (W, f_i, f_j, tau_f)     items[s] = an edge
* ``hinge``: func(p, live, s, q_a, q_b)      -> (W, tau_a, tau_b)        items[s] = a hinge
* ``node``:  func(p, live, s, x_n)           -> (W, f_n)                 items[s] = a node

``p`` is the effect's own ``wp.struct`` of parameter arrays (static: from the model and the
effect), indexed by the stencil number s. ``live`` (``Live``) holds what a launch reads from the
State and the Control, passed explicitly with every launch and never stored in ``p``:
``live.aux[s]``, a per-term integer of ``State.aux`` (e.g. a seta tip's branch), and
``live.act[c]``, a per-copy activation of the Control (e.g. the pad's attraction factor), and
``live.hold[c]``: the forces kernels skip the terms of a copy a solver holds (``Control.hold``).
For each (shape, func, Params) this module builds

* ``forces``: gathers the state, calls func and scatter-adds the forces (atomics), one thread per
  term of ``terms`` (the terms s to evaluate, ascending: all of them, or a solver's running copies');
* ``local``: calls func on the state plus local perturbations d0, d1, d2 (positions added,
  rotations retracted as spatial spins) and writes W and the local forces per stencil, without
  scatter (the energies);
* ``stiffness``: the fused tangent. One thread per (term s of ``terms``, local force row r = (block, comp));
  it evaluates func at the state with the perturbation of each local block b read from a zero
  array at the index of the row's destination, ``zero[3 slot[s, block nb + b] + comp]`` (times the
  block's ``keep`` factor, 0 for a column an approximate tangent drops), and outputs that force
  component. Its adjoint, seeded with -1 on every output, therefore *adds* row ``comp`` of the
  stiffness block K_sb = -d(force of block)/d(perturbation of b) to row ``3 slot + comp`` of the
  adjoint array of ``zero``: one launch writes every term's blocks wherever ``slot`` sends them
  (the solver's block-sparse layout, or each term's own blocks), summing the terms that share a
  block. ``opposite = (r, r2)`` declares that block r2's force is exactly minus block r's for every
  state (internal forces: the rod's f_j = -f_i, tau_b = -tau_a); then no thread runs for r2's rows:
  r's threads read the perturbation as ``zero[row of r] - zero[row of r2]``, whose adjoint writes
  the negated rows to r2's destination as well. ``force_rows``, a tuple of (block, comp), declares
  the only local force components func can make nonzero (the paper's adhesion pushes its nodes
  along the substrate normal alone): threads run for those rows only, the others' rows of the
  tangent being exactly zero;
* ``add_row_abs``: the Gershgorin row sums of every term's own blocks (the relaxation masses).
"""

import functools
from types import SimpleNamespace

import warp as wp

from .precision import module_name, types
from .rotations import rotations
from .topology import Topology


@functools.cache
def live_type(dtype):
    """The ``Live`` struct of a precision: the per-launch inputs of a stencil from State and Control."""

    @wp.struct
    class Live:
        aux: wp.array(dtype=wp.int32)  # per term: an integer of State.aux (or a dummy of length 1)
        act: wp.array(dtype=dtype)  # per copy: an activation of the Control (or ones)
        hold: wp.array(dtype=wp.int32)  # per copy: != 0 where a solver needs no forces (Control.hold)

    return Live

#: number of vec3 blocks of local degrees of freedom, and which are frames (else nodes)
SHAPES = {"edge": (False, False, True), "hinge": (True, True), "node": (False,)}


@functools.cache
def stencil_kernels(shape: str, func, params_type, dtype, opposite=None, force_rows=None) -> SimpleNamespace:
    t = types(dtype)
    vec3, quat = t.vec3, t.quat
    Live = live_type(dtype)
    retract = rotations(dtype).retract
    n_blocks = len(SHAPES.get(shape, ()))
    if opposite is not None and not (len(opposite) == 2 and 0 <= opposite[0] < opposite[1] < n_blocks):
        raise ValueError(f"opposite must be two local blocks r < r2 of a {shape!r} stencil (0..{n_blocks - 1}); "
                         f"got {opposite!r}")
    src, dst = opposite if opposite is not None else (-1, -1)
    every = [(b, c) for b in range(n_blocks) for c in range(3)]
    if force_rows is not None and not (force_rows and set(force_rows) <= set(every)):
        raise ValueError(f"force_rows must be (block, component) pairs of a {shape!r} stencil "
                         f"(blocks 0..{n_blocks - 1}, components 0..2); got {force_rows!r}")
    computed = [(b, c) for b, c in every if b != dst and (force_rows is None or (b, c) in force_rows)]
    rows = len(computed)  # local force rows per term that threads compute
    row_block = wp.constant(wp.types.vector(length=rows, dtype=wp.int32)(*[b for b, _ in computed]))
    row_comp = wp.constant(wp.types.vector(length=rows, dtype=wp.int32)(*[c for _, c in computed]))
    tag = (f".opp{src}{dst}" if opposite else "") + \
        ("" if force_rows is None else ".rows" + "".join(f"{b}{c}" for b, c in computed))
    mod = module_name(f"{__name__}.{shape}.{func.key}" + tag, dtype)
    kernel = wp.kernel(enable_backward=False, module=mod)
    differentiable = wp.kernel(enable_backward=True, module=mod)

    @wp.func(module=mod)
    def unit(c: int):
        """The unit vector e_c."""
        one = dtype(1.0)
        zero = dtype(0.0)
        return vec3(wp.where(c == 0, one, zero), wp.where(c == 1, one, zero), wp.where(c == 2, one, zero))

    @wp.func(module=mod)
    def row_of(terms: wp.array(dtype=wp.int32), tid: int):
        """(term, local block, component) of a stiffness thread: row tid % rows (the rows computed:
        all but ``opposite[1]``'s, and of ``force_rows`` only) of term ``terms[tid // rows]``."""
        n = tid // rows
        k = tid - n * rows
        return terms[n], row_block[k], row_comp[k]

    @wp.func(module=mod)
    def perturbation(zero: wp.array(dtype=vec3), slot: wp.array2d(dtype=wp.int32), s: int, block: int, b: int,
                     comp: int, keep: dtype):
        """The (zero) perturbation of local block b seen by row (block, comp) of term s."""
        d = zero[3 * slot[s, block * n_blocks + b] + comp]
        if wp.static(dst >= 0):
            if block == src:
                d = d - zero[3 * slot[s, dst * n_blocks + b] + comp]
        return d * keep

    if shape == "edge":

        @kernel
        def forces(topo: Topology, p: params_type, live: Live, items: wp.array(dtype=wp.int32),
                   terms: wp.array(dtype=wp.int32), x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                   f: wp.array(dtype=vec3), tau: wp.array(dtype=vec3)):
            s = terms[wp.tid()]
            e = items[s]
            if live.hold[topo.edge_copy[e]] != 0:
                return
            i = topo.edge_i[e]
            j = topo.edge_j[e]
            k = topo.edge_frame[e]
            W, fi, fj, tk = func(p, live, s, x[i], x[j], q[k])
            wp.atomic_add(f, i, fi)
            wp.atomic_add(f, j, fj)
            wp.atomic_add(tau, k, tk)

        @differentiable
        def local(topo: Topology, p: params_type, live: Live, items: wp.array(dtype=wp.int32),
                  x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                  d0: wp.array(dtype=vec3), d1: wp.array(dtype=vec3), d2: wp.array(dtype=vec3),
                  W: wp.array(dtype=dtype), g0: wp.array(dtype=vec3), g1: wp.array(dtype=vec3),
                  g2: wp.array(dtype=vec3)):
            s = wp.tid()
            e = items[s]
            w, a, b, c = func(p, live, s, x[topo.edge_i[e]] + d0[s], x[topo.edge_j[e]] + d1[s],
                              retract(d2[s], q[topo.edge_frame[e]]))
            W[s] = w
            g0[s] = a
            g1[s] = b
            g2[s] = c

        @differentiable
        def stiffness(topo: Topology, p: params_type, live: Live, items: wp.array(dtype=wp.int32),
                      terms: wp.array(dtype=wp.int32), x: wp.array(dtype=vec3), q: wp.array(dtype=quat), keep: vec3,
                      slot: wp.array2d(dtype=wp.int32), zero: wp.array(dtype=vec3), out: wp.array(dtype=dtype)):
            s, block, comp = row_of(terms, wp.tid())
            e = items[s]
            d0 = perturbation(zero, slot, s, block, 0, comp, keep[0])
            d1 = perturbation(zero, slot, s, block, 1, comp, keep[1])
            d2 = perturbation(zero, slot, s, block, 2, comp, keep[2])
            w, a, b, c = func(p, live, s, x[topo.edge_i[e]] + d0, x[topo.edge_j[e]] + d1, retract(d2, q[topo.edge_frame[e]]))
            out[wp.tid()] = wp.dot(wp.where(block == 0, a, wp.where(block == 1, b, c)), unit(comp))

        @kernel
        def dofs(topo: Topology, items: wp.array(dtype=wp.int32), out: wp.array2d(dtype=wp.int32)):
            s = wp.tid()
            e = items[s]
            out[s, 0] = topo.edge_i[e]
            out[s, 1] = topo.edge_j[e]
            out[s, 2] = topo.edge_frame[e]

    elif shape == "hinge":

        @kernel
        def forces(topo: Topology, p: params_type, live: Live, items: wp.array(dtype=wp.int32),
                   terms: wp.array(dtype=wp.int32), x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                   f: wp.array(dtype=vec3), tau: wp.array(dtype=vec3)):
            s = terms[wp.tid()]
            h = items[s]
            if live.hold[topo.hinge_copy[h]] != 0:
                return
            a = topo.hinge_a[h]
            b = topo.hinge_b[h]
            W, ta, tb = func(p, live, s, q[a], q[b])
            wp.atomic_add(tau, a, ta)
            wp.atomic_add(tau, b, tb)

        @differentiable
        def local(topo: Topology, p: params_type, live: Live, items: wp.array(dtype=wp.int32),
                  x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                  d0: wp.array(dtype=vec3), d1: wp.array(dtype=vec3), d2: wp.array(dtype=vec3),
                  W: wp.array(dtype=dtype), g0: wp.array(dtype=vec3), g1: wp.array(dtype=vec3),
                  g2: wp.array(dtype=vec3)):
            s = wp.tid()
            h = items[s]
            w, a, b = func(p, live, s, retract(d0[s], q[topo.hinge_a[h]]), retract(d1[s], q[topo.hinge_b[h]]))
            W[s] = w
            g0[s] = a
            g1[s] = b

        @differentiable
        def stiffness(topo: Topology, p: params_type, live: Live, items: wp.array(dtype=wp.int32),
                      terms: wp.array(dtype=wp.int32), x: wp.array(dtype=vec3), q: wp.array(dtype=quat), keep: vec3,
                      slot: wp.array2d(dtype=wp.int32), zero: wp.array(dtype=vec3), out: wp.array(dtype=dtype)):
            s, block, comp = row_of(terms, wp.tid())
            h = items[s]
            d0 = perturbation(zero, slot, s, block, 0, comp, keep[0])
            d1 = perturbation(zero, slot, s, block, 1, comp, keep[1])
            w, a, b = func(p, live, s, retract(d0, q[topo.hinge_a[h]]), retract(d1, q[topo.hinge_b[h]]))
            out[wp.tid()] = wp.dot(wp.where(block == 0, a, b), unit(comp))

        @kernel
        def dofs(topo: Topology, items: wp.array(dtype=wp.int32), out: wp.array2d(dtype=wp.int32)):
            s = wp.tid()
            h = items[s]
            out[s, 0] = topo.hinge_a[h]
            out[s, 1] = topo.hinge_b[h]

    elif shape == "node":

        @kernel
        def forces(topo: Topology, p: params_type, live: Live, items: wp.array(dtype=wp.int32),
                   terms: wp.array(dtype=wp.int32), x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                   f: wp.array(dtype=vec3), tau: wp.array(dtype=vec3)):
            s = terms[wp.tid()]
            n = items[s]
            if live.hold[topo.node_copy[n]] != 0:
                return
            W, fn = func(p, live, s, x[n])
            wp.atomic_add(f, n, fn)

        @differentiable
        def local(topo: Topology, p: params_type, live: Live, items: wp.array(dtype=wp.int32),
                  x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                  d0: wp.array(dtype=vec3), d1: wp.array(dtype=vec3), d2: wp.array(dtype=vec3),
                  W: wp.array(dtype=dtype), g0: wp.array(dtype=vec3), g1: wp.array(dtype=vec3),
                  g2: wp.array(dtype=vec3)):
            s = wp.tid()
            w, a = func(p, live, s, x[items[s]] + d0[s])
            W[s] = w
            g0[s] = a

        @differentiable
        def stiffness(topo: Topology, p: params_type, live: Live, items: wp.array(dtype=wp.int32),
                      terms: wp.array(dtype=wp.int32), x: wp.array(dtype=vec3), q: wp.array(dtype=quat), keep: vec3,
                      slot: wp.array2d(dtype=wp.int32), zero: wp.array(dtype=vec3), out: wp.array(dtype=dtype)):
            s, block, comp = row_of(terms, wp.tid())
            d0 = perturbation(zero, slot, s, block, 0, comp, keep[0])
            w, a = func(p, live, s, x[items[s]] + d0)
            out[wp.tid()] = wp.dot(a, unit(comp))

        @kernel
        def dofs(topo: Topology, items: wp.array(dtype=wp.int32), out: wp.array2d(dtype=wp.int32)):
            s = wp.tid()
            out[s, 0] = items[s]

    else:
        raise ValueError(f"stencil shape must be one of {sorted(SHAPES)}; got {shape!r}")

    @kernel
    def add_row_abs(blocks: wp.array(dtype=vec3), n: int, dof: wp.array2d(dtype=wp.int32), frame_blocks: wp.vec3i,
                    frame_len: wp.array(dtype=dtype), node_rows: wp.array(dtype=vec3),
                    frame_rows: wp.array(dtype=vec3)):
        """Gershgorin bound of every local row r = (block, comp) of every term s, added to its global
        DOF: sum_j |K_rj| / s_j with s_j = 1 for translations and the frame length l for rotations,
        times l if the row itself is a rotation (rotations measured as l * theta, nm). ``blocks``:
        the terms' own stiffness blocks (row c of block (s, block, b) at 3 ((s nb + block) nb + b) + c);
        threads ordered row-major over (block, comp), then s."""
        tid = wp.tid()
        rc = tid // n
        s = tid - rc * n
        block = rc // 3
        comp = rc - 3 * block
        r = dtype(0.0)
        for bl in range(n_blocks):
            a = blocks[3 * ((s * n_blocks + block) * n_blocks + bl) + comp]
            sa = wp.abs(a[0]) + wp.abs(a[1]) + wp.abs(a[2])
            if frame_blocks[bl] != 0:
                sa = sa / frame_len[dof[s, bl]]
            r = r + sa
        v = vec3()
        if frame_blocks[block] != 0:
            k = dof[s, block]
            v[comp] = r * frame_len[k]
            wp.atomic_add(frame_rows, k, v)
        else:
            v[comp] = r
            wp.atomic_add(node_rows, dof[s, block], v)

    return SimpleNamespace(forces=forces, local=local, stiffness=stiffness, dofs=dofs, add_row_abs=add_row_abs,
                           blocks=SHAPES[shape], rows=rows)
