"""Host-side description of one rod network (one copy of a batch): the builder's input.

A network holds nodes (reference positions, nm), edges (node i -> node j, a material frame, a
section and a material), frames (reference rotations) and hinges (pairs of frames whose relative
rotation is resisted by bending and twisting). The reference shape is stress-free whatever it is:
straight, curved or branched.

Hinge stiffness: for frames a and b of edges with reference lengths L_a, L_b, the hinge's Voronoi
length is l = (L_a + L_b)/2 and its stiffness the series value
    C_b = l / (L_a/(2 C_a) + L_b/(2 C_b))      (componentwise, C = (E I1, E I2, G J)),
exact for a piecewise-constant section. A clamp's *boundary frame* sits at the rod end and is
joined to the end edge by a half hinge (l = L/2, C of that edge), so that the clamped cross-section
is the one at the node, not at the edge midpoint (second-order accurate end rotations).
"""
from __future__ import annotations

import numpy as np

from . import so3
from .sections import Material, Section
from .validation import finite


class RodNetwork:
    """The builder of one rod network (one copy of a batch), on the host; ``Model`` uploads it.

    ``add_node(X)``: a node at X (3,) nm. ``add_edge(i, j, section, material, d1=None)``: an edge
    from node i to node j with its own frame (d3 along j - i, d1 towards the (3,) vector ``d1``).
    ``add_hinge(edge_a, edge_b)``: bending and twisting between the frames of two edges that share
    a node. ``add_boundary_frame(edge)``: a frame at the edge's end for a ``Clamp``.
    ``add_polyline(points, sections, material, d1=None, start_node=None)``: nodes through points
    (n, 3) nm, n - 1 edges (one ``Section`` or a list of n - 1) and the hinges between them. Every
    method returns the new item's index in this network (0-based; nodes, edges, frames and hinges
    are numbered separately; an edge's frame is ``frame_of(edge)``).
    """

    def __init__(self):
        self._X: list[np.ndarray] = []
        self._edges: list[tuple[int, int, int]] = []
        self._frames: list[np.ndarray] = []
        self._sections: list[Section] = []
        self._materials: list[Material] = []
        self._hinges: list[tuple[int, int, float, np.ndarray]] = []
        self._frame_edge: list[int] = []  # the edge carrying each frame, -1 for boundary frames
        self._frame_len: list[float] = []  # length scale of each frame (its edge's length), nm

    # ------------------------------------------------------------------ construction
    def add_node(self, X) -> int:
        """Add a node at reference position X (nm); returns its index."""
        X = finite("node position X (nm)", X).reshape(3)
        self._X.append(X)
        return len(self._X) - 1

    def add_edge(self, i: int, j: int, section: Section, material: Material, d1=None) -> int:
        """Add an edge from node i to node j with a new frame (d3 along j - i, d1 from ``d1``)."""
        n = len(self._X)
        for name, k in (("i", i), ("j", j)):
            if not (isinstance(k, (int, np.integer)) and 0 <= k < n):
                raise ValueError(f"edge node {name} = {k!r} names a missing node; nodes are 0..{n - 1}")
        if i == j:
            raise ValueError(f"edge must join two different nodes; got i = j = {i}")
        if not isinstance(section, Section) or not isinstance(material, Material):
            raise ValueError("edge needs a warpgecko.Section and a warpgecko.Material")
        d = self._X[j] - self._X[i]
        if not np.linalg.norm(d) > 0:
            raise ValueError(f"edge length must be > 0 nm; nodes {i} and {j} coincide")
        self._frames.append(so3.frame_from_axis(d, d1))
        self._frame_edge.append(len(self._edges))
        self._frame_len.append(float(np.linalg.norm(d)))
        self._edges.append((int(i), int(j), len(self._frames) - 1))
        self._sections.append(section)
        self._materials.append(material)
        return len(self._edges) - 1

    def frame_of(self, edge: int) -> int:
        """The frame carried by ``edge``."""
        return self._edges[edge][2]

    def edge_nodes(self, edge: int) -> tuple[int, int]:
        """The nodes (i, j) that ``edge`` joins, from i to j."""
        return self._edges[edge][:2]

    def add_hinge(self, edge_a: int, edge_b: int) -> int:
        """Join the frames of two edges that meet at a node (series bending/twisting stiffness)."""
        for name, e in (("edge_a", edge_a), ("edge_b", edge_b)):
            if not (isinstance(e, (int, np.integer)) and 0 <= e < len(self._edges)):
                raise ValueError(f"hinge {name} = {e!r} names a missing edge; edges are 0..{len(self._edges) - 1}")
        if not set(self._edges[edge_a][:2]) & set(self._edges[edge_b][:2]):
            raise ValueError(f"hinge edges {edge_a} and {edge_b} share no node")
        La, Lb = self.edge_length(edge_a), self.edge_length(edge_b)
        Ca, Cb = self._bend_stiffness(edge_a), self._bend_stiffness(edge_b)
        ell = 0.5 * (La + Lb)
        C = ell / (0.5 * La / Ca + 0.5 * Lb / Cb)
        self._hinges.append((self.frame_of(edge_a), self.frame_of(edge_b), ell, C))
        return len(self._hinges) - 1

    def add_boundary_frame(self, edge: int) -> int:
        """A frame at the end of ``edge`` with the edge's reference orientation, joined to the edge's
        frame by a half hinge (l = L/2). Clamp it to fix the cross-section at the node."""
        self._frames.append(self._frames[self.frame_of(edge)].copy())
        self._frame_edge.append(-1)
        self._frame_len.append(self.edge_length(edge))
        k = len(self._frames) - 1
        self._hinges.append((k, self.frame_of(edge), 0.5 * self.edge_length(edge), self._bend_stiffness(edge)))
        return k

    def add_polyline(self, points, sections, material: Material, d1=None, start_node: int | None = None) -> list[int]:
        """Nodes through ``points`` (n, 3), edges between consecutive ones with ``sections`` (one
        Section or one per edge), and hinges between consecutive edges. If ``start_node`` is given,
        the polyline starts at that existing node (points[0] is then ignored). Returns edge indices."""
        P = finite("polyline points (nm)", points).reshape(-1, 3)
        if len(P) < 2:
            raise ValueError(f"polyline needs at least 2 points; got {len(P)}")
        secs = [sections] * (len(P) - 1) if isinstance(sections, Section) else list(sections)
        if len(secs) != len(P) - 1:
            raise ValueError(f"polyline needs {len(P) - 1} sections (one per edge); got {len(secs)}")
        nodes = [start_node if start_node is not None else self.add_node(P[0])]
        nodes += [self.add_node(p) for p in P[1:]]
        edges = [self.add_edge(a, b, s, material, d1) for a, b, s in zip(nodes[:-1], nodes[1:], secs)]
        for ea, eb in zip(edges[:-1], edges[1:]):
            self.add_hinge(ea, eb)
        return edges

    # ------------------------------------------------------------------ queries
    @property
    def n_nodes(self) -> int:
        return len(self._X)

    @property
    def n_edges(self) -> int:
        return len(self._edges)

    @property
    def n_frames(self) -> int:
        return len(self._frames)

    @property
    def n_hinges(self) -> int:
        return len(self._hinges)

    def edge_length(self, e: int) -> float:
        i, j, _ = self._edges[e]
        return float(np.linalg.norm(self._X[j] - self._X[i]))

    def _bend_stiffness(self, e: int) -> np.ndarray:
        s, m = self._sections[e], self._materials[e]
        return np.array([m.E * s.I1, m.E * s.I2, m.G * s.J])

    def arrays(self) -> dict[str, np.ndarray]:
        """Flat float64/int32 arrays of this network (reference state, stiffnesses)."""
        if not self._edges:
            raise ValueError("a rod network needs at least one edge")
        X = np.array(self._X)
        E = np.array(self._edges, dtype=np.int32)
        Q = np.array(self._frames)
        d = X[E[:, 1]] - X[E[:, 0]]
        L0 = np.linalg.norm(d, axis=1)
        gamma0 = np.einsum("eji,ej->ei", so3.matrix_from_quat(Q[E[:, 2]]), d) / L0[:, None]
        Cs = np.array([[m.G * s.k1 * s.A, m.G * s.k2 * s.A, m.E * s.A] for s, m in zip(self._sections, self._materials)])
        H = self._hinges
        ha = np.array([h[0] for h in H], dtype=np.int32)
        hb = np.array([h[1] for h in H], dtype=np.int32)
        phi0 = so3.rotvec_from_quat(so3.quat_mul(so3.quat_conj(Q[ha]), Q[hb])) if H else np.zeros((0, 3))
        return {
            "node_X0": X,
            "edge_i": E[:, 0].copy(),
            "edge_j": E[:, 1].copy(),
            "edge_frame": E[:, 2].copy(),
            "edge_L0": L0,
            "edge_gamma0": gamma0,
            "edge_Cs": Cs,
            "edge_A": np.array([s.A for s in self._sections]),
            "edge_E": np.array([m.E for m in self._materials]),
            "frame_q0": Q,
            "frame_edge": np.array(self._frame_edge, dtype=np.int32),
            "frame_length": np.array(self._frame_len),
            "hinge_a": ha,
            "hinge_b": hb,
            "hinge_ell": np.array([h[2] for h in H]),
            "hinge_phi0": phi0.reshape(-1, 3),
            "hinge_Cb": np.array([h[3] for h in H]).reshape(-1, 3),
        }
