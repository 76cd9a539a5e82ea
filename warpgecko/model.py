"""The Model: static device arrays of a batch of rod networks.

A batch of B copies is stored as one network of B disconnected components: every per-item array
is flat over the batch (copy c's items follow copy c-1's) and ``*_copy`` arrays name each item's
copy, so kernels never see the batch except in per-copy reductions. Copies may differ in any
parameter (give a list of networks) or be identical (one network and ``copies=B``).
"""
from __future__ import annotations

import numpy as np
import warp as wp

from .device import resolve_device
from .kernels.precision import resolve_dtype, types
from .kernels.rod import rod
from .kernels.topology import Topology
from .network import RodNetwork
from .per_copy import PerCopy
from .state import Control, State
from .validation import positive_int

#: which item count offsets each index array when copies are concatenated
_INDEX_OF = {"edge_i": "node", "edge_j": "node", "edge_frame": "frame", "hinge_a": "frame", "hinge_b": "frame",
             "frame_edge": "edge"}
_ITEM_OF = {"node": "node_X0", "edge": "edge_L0", "frame": "frame_q0", "hinge": "hinge_ell"}


class Model:
    """Static arrays of ``copies`` rod networks on one device, in one precision.

    ``networks``: one ``RodNetwork`` (repeated ``copies`` times) or a list of them, one per copy;
    ``dtype``: 'float64' (default) or 'float32'; ``device``: None or 'auto' (a GPU if there is one),
    'cpu', 'cuda' or 'cuda:N'. Items are numbered over the batch: copy c's nodes follow copy c-1's
    (``n_nodes`` in all), and likewise edges, frames and hinges. ``state()`` and ``control()``
    give a fresh ``State`` (the reference configuration) and ``Control`` (no load, no displacement).

    Attributes (host numpy copies in ``host``; device arrays as attributes of the same name):
    node_X0 (nm), edge_i/j/frame, edge_L0 (nm), edge_gamma0 (-), edge_Cs (nN), frame_q0,
    hinge_a/b, hinge_ell (nm), hinge_phi0 (rad), hinge_Cb (nN nm^2), and ``*_copy``.
    """

    def __init__(self, networks: RodNetwork | list[RodNetwork], copies: int = 1, dtype="float64", device=None):
        if isinstance(networks, RodNetwork):
            nets = [networks] * positive_int("copies", copies)
        else:
            nets = list(networks)
            if not nets or not all(isinstance(n, RodNetwork) for n in nets):
                raise ValueError("networks must be a RodNetwork or a non-empty list of RodNetwork")
        self.device = resolve_device(device)
        self.dtype = resolve_dtype(dtype)
        self.types = types(self.dtype)
        self.n_copies = len(nets)
        cache: dict[int, dict] = {}
        parts = [cache.setdefault(id(n), n.arrays()) for n in nets]
        self.host = self._concatenate(parts)
        h = self.host
        self.n_nodes, self.n_edges = len(h["node_X0"]), len(h["edge_L0"])
        self.n_frames, self.n_hinges = len(h["frame_q0"]), len(h["hinge_ell"])
        #: per item kind ('node', 'edge', 'frame', 'hinge'): each copy's first global index and count
        self.copy_offsets = {item: np.searchsorted(h[f"{item}_copy"], np.arange(self.n_copies)) for item in _ITEM_OF}
        self.copy_counts = {item: np.bincount(h[f"{item}_copy"], minlength=self.n_copies) for item in _ITEM_OF}
        self._per_copy = {}
        self._upload()

    # ------------------------------------------------------------------ building
    @staticmethod
    def _concatenate(parts: list[dict]) -> dict[str, np.ndarray]:
        if len(parts) == 1:
            out = {k: v.copy() for k, v in parts[0].items()}
            for item, key in _ITEM_OF.items():
                out[f"{item}_copy"] = np.zeros(len(out[key]), dtype=np.int32)
            return out
        counts = {item: np.array([len(p[key]) for p in parts]) for item, key in _ITEM_OF.items()}
        starts = {item: np.concatenate([[0], np.cumsum(c)[:-1]]) for item, c in counts.items()}
        out = {}
        for k in parts[0]:
            if k in _INDEX_OF:
                off = starts[_INDEX_OF[k]]
                out[k] = np.concatenate([np.where(p[k] >= 0, p[k] + o, -1) for p, o in zip(parts, off)]).astype(np.int32)
            else:
                out[k] = np.concatenate([p[k] for p in parts])
        for item, c in counts.items():
            out[f"{item}_copy"] = np.repeat(np.arange(len(parts), dtype=np.int32), c)
        return out

    def _upload(self):
        t, dev, h = self.types, self.device, self.host

        def arr(v, dtype):
            return wp.array(np.ascontiguousarray(v), dtype=dtype, device=dev)

        for k, v in h.items():
            if v.dtype.kind in "iu":
                setattr(self, k, arr(v.astype(np.int32), wp.int32))
            elif v.ndim == 2 and v.shape[1] == 3:
                setattr(self, k, arr(v.astype(t.np), t.vec3))
            elif v.ndim == 2 and v.shape[1] == 4:
                setattr(self, k, arr(v.astype(t.np), t.quat))
            else:
                setattr(self, k, arr(v.astype(t.np), self.dtype))
        topo = Topology()
        for k in ("edge_i", "edge_j", "edge_frame", "hinge_a", "hinge_b", "node_copy", "edge_copy", "hinge_copy"):
            setattr(topo, k, getattr(self, k))
        self.topology = topo
        R = rod(self.dtype)
        p = R.RodParams()
        for k in ("edge_L0", "edge_gamma0", "edge_Cs", "hinge_ell", "hinge_phi0", "hinge_Cb"):
            setattr(p, k, getattr(self, k))
        self.rod_params = p

    # ------------------------------------------------------------------ states
    def state(self) -> State:
        """The reference (stress-free) state with zero velocities."""
        t, dev = self.types, self.device
        return State(
            x=wp.clone(self.node_X0),
            q=wp.clone(self.frame_q0),
            v=wp.zeros(self.n_nodes, dtype=t.vec3, device=dev),
            w=wp.zeros(self.n_frames, dtype=t.vec3, device=dev),
        )

    def control(self) -> Control:
        """Per-copy loading inputs: clamp displacement (nm) and load factor (-)."""
        return Control(
            displacement=wp.zeros(self.n_copies, dtype=self.types.vec3, device=self.device),
            load_factor=wp.ones(self.n_copies, dtype=self.dtype, device=self.device),
        )

    def each_copy(self, item: str, local) -> np.ndarray:
        """Global indices, shape (n_copies, n), of copy-local indices of ``item`` ('node', 'edge',
        'frame', 'hinge'): ``local`` holds n indices in a copy's own numbering (0 .. its count - 1),
        the same for every copy, or an (n_copies, n) array with each copy's own."""
        if item not in _ITEM_OF:
            raise ValueError(f"item must be one of {tuple(_ITEM_OF)}; got {item!r}")
        idx = np.asarray(local, dtype=np.int64)
        if idx.ndim == 2 and idx.shape[0] == self.n_copies:
            per_copy = idx
        elif idx.ndim <= 1:
            per_copy = np.broadcast_to(idx.reshape(1, -1), (self.n_copies, idx.size))
        else:
            raise ValueError(f"copy-local {item} indices must have shape (n,) or ({self.n_copies}, n); "
                             f"got {idx.shape}")
        counts = self.copy_counts[item][:, None]
        if per_copy.size and (per_copy.min() < 0 or np.any(per_copy >= counts)):
            raise ValueError(f"copy-local {item} indices must lie in 0..{int(counts.min()) - 1} (the smallest copy "
                             f"has {int(counts.min())} {item}s); got {np.unique(per_copy).tolist()[:8]}")
        return self.copy_offsets[item][:, None] + per_copy

    def per_copy(self, item: str) -> PerCopy:
        """The per-copy reductions (``PerCopy``) of vectors over all items of one kind ('node',
        'edge', 'frame', 'hinge'), built once."""
        got = self._per_copy.get(item)
        if got is None:
            got = self._per_copy[item] = PerCopy(self.host[f"{item}_copy"], self.n_copies)
        return got

    def copy_slices(self, item: str) -> list[slice]:
        """Index ranges of each copy's items ('node', 'edge', 'frame', 'hinge')."""
        return [slice(int(a), int(a + n)) for a, n in zip(self.copy_offsets[item], self.copy_counts[item])]

    @property
    def n_dofs(self) -> int:
        """3 translations per node and 3 rotations (spatial spins) per frame."""
        return 3 * (self.n_nodes + self.n_frames)
