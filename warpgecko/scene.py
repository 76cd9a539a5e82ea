"""A Scene: a model, the effects acting on it, and the clamps that hold it.

Solvers see a scene through this interface only: ``evaluate_forces`` (all static effects),
``effects`` with their flags, ``apply_constraints`` and the free-DOF masks, ``residual``, the
force measure of the shared stopping rule (``solvers.convergence``),

    r = max( max_free_nodes |f_n| / F_s,  max_free_frames |tau_k| / (F_s L_s) )   per copy,

with F_s = ``force_scale`` (nN) and L_s = ``length_scale`` (nm), and the round-off floors of the
rule's two measures (``roundoff_floor``, ``displacement_floor``).
"""
from __future__ import annotations

import numpy as np
import warp as wp

from .effects.base import Effect
from .effects.clamp import Clamp
from .model import Model
from .validation import positive


class Scene:
    """A model, the effects acting on it and the clamps holding it: what the solvers solve.

    ``effects``: ``Effect`` instances built for ``model`` (``Elasticity``, loads, adhesion, tip
    laws); ``constraints``: ``Clamp`` instances; ``force_scale`` (nN) and ``length_scale`` (nm) make
    the residual dimensionless (module docstring), so a solver's ``tol`` means the same on any
    scene. ``check_rigid_body``: refuse a scene whose clamps leave a component free to move as a
    rigid body (the static problem would be singular).
    """

    def __init__(self, model: Model, effects: list[Effect], constraints: list[Clamp], force_scale: float,
                 length_scale: float, check_rigid_body: bool = True):
        self.model = model
        self.effects = list(effects)
        self.constraints = list(constraints)
        for e in self.effects + self.constraints:
            if e.model is not model:
                raise ValueError(f"{type(e).__name__} was built for another model")
        self.force_scale = float(positive("force_scale (nN)", force_scale))
        self.length_scale = float(positive("length_scale (nm)", length_scale))
        node_free = np.ones(model.n_nodes, dtype=np.int32)
        frame_free = np.ones(model.n_frames, dtype=np.int32)
        for c in self.constraints:
            node_free[c.nodes] = 0
            frame_free[c.frames] = 0
        self.node_free, self.frame_free = node_free, frame_free
        if check_rigid_body:
            self._check_rigid_body()
        t, dev = model.types, model.device
        self._f = wp.zeros(model.n_nodes, dtype=t.vec3, device=dev)
        self._tau = wp.zeros(model.n_frames, dtype=t.vec3, device=dev)
        self._measure = None  # the force measure's kernel data, built on first use

    # ------------------------------------------------------------------ checks
    def _check_rigid_body(self):
        """Each connected component must have its 6 rigid-body modes stopped by the clamps."""
        m, h = self.model, self.model.host
        N = m.n_nodes
        parent = np.arange(N + m.n_frames)

        def find(a):
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a

        pairs = [(h["edge_i"], h["edge_j"]), (h["edge_i"], N + h["edge_frame"]), (N + h["hinge_a"], N + h["hinge_b"])]
        for a_arr, b_arr in pairs:
            for a, b in zip(a_arr, b_arr):
                ra, rb = find(a), find(b)
                if ra != rb:
                    parent[ra] = rb
        roots = np.array([find(a) for a in range(N + m.n_frames)])
        X = h["node_X0"]
        for r in np.unique(roots):
            comp = np.flatnonzero(roots[:N] == r)
            fixed = comp[self.node_free[comp] == 0]
            # positions relative to the component's first fixed node, rotations scaled by its size,
            # so that the rank test is independent of where and how large the component is
            origin = X[fixed[0]] if fixed.size else X[comp[0]]
            size = max(float(np.ptp(X[comp], axis=0).max()), 1e-30)
            rows = []
            for n in fixed:
                modes = np.cross(np.eye(3), (X[n] - origin) / size).T  # column k: node motion under rotation e_k
                for c in range(3):
                    rows.append(np.concatenate([np.eye(3)[c], modes[c]]))
            for k in np.flatnonzero((roots[N:] == r) & (self.frame_free == 0)):
                for c in range(3):
                    rows.append(np.concatenate([np.zeros(3), np.eye(3)[c]]))
            if not rows or np.linalg.matrix_rank(np.array(rows), tol=1e-9) < 6:
                raise ValueError(
                    f"the rod component with nodes {comp[0]}..{comp[-1]} (copy {h['node_copy'][comp[0]]}) has "
                    "unconstrained rigid-body motion: clamp at least one node and one frame of it "
                    "(or three non-collinear nodes)")

    # ------------------------------------------------------------------ evaluation
    def state(self):
        """The model's reference state with the arrays the effects keep in ``aux``."""
        st = self.model.state()
        for e in self.effects:
            e.init_state(st)
        return st

    def control(self):
        """The model's control (clamp displacement 0, load factor 1) with every activation the
        effects declare (``Effect.activations``), at its default: the one Control constructor for a
        scene."""
        ctl = self.model.control()
        for e in self.effects:
            for name, default in e.activations.items():
                if name not in ctl.activations:
                    ctl.activations[name] = wp.full(self.model.n_copies, self.model.dtype(default),
                                                    dtype=self.model.dtype, device=self.model.device)
        return ctl

    def update_events(self, state) -> int:
        """Let every effect switch its discrete states at a converged ``state``; how many switched."""
        return sum(e.update_events(state) for e in self.effects)

    def apply_constraints(self, state, control) -> None:
        for c in self.constraints:
            c.apply(state, control)

    def evaluate_forces(self, state, control, f=None, tau=None, static_only: bool = True):
        """Zero f, tau and add the forces of all (static) effects at ``state``; returns (f, tau)."""
        f = self._f if f is None else f
        tau = self._tau if tau is None else tau
        f.zero_()
        tau.zero_()
        for e in self.effects:
            if e.static or not static_only:
                e.apply(state, control, f, tau)
        return f, tau

    def residual(self, f, tau) -> np.ndarray:
        """The force measure r per copy (module docstring; inf where a force is not finite), from
        force arrays, by the kernel the solvers' checks use."""
        if self._measure is None:
            from .solvers.convergence import Measure

            self._measure = Measure(self)
        return self._measure(f, tau)[0]

    def _position_bounds(self) -> np.ndarray:
        """Per copy the |x| (nm) up to which round-off is estimated: its reference geometry or L_s."""
        return np.maximum(self.model.per_copy("node").max(np.abs(self.model.host["node_X0"]).max(axis=1)),
                          self.length_scale)

    def roundoff_floors(self) -> np.ndarray:
        """Per copy the estimated force measure that round-off alone produces at equilibrium: a
        position error of eps |x| on an edge of length L0 gives a strain eps |x|/L0 and a force
        eps |x| C_s/L0 (nN); a rotation error eps gives a moment eps C_b/l (aJ); effects add their
        own (``Effect.roundoff_floor``: one value or one per copy). Each copy's depends on its own
        items only, so that its tolerances do not depend on the other copies of a batch."""
        h, m = self.model.host, self.model
        eps = float(np.finfo(m.types.np).eps)
        xmax = self._position_bounds()
        f = self.model.per_copy("edge").max(h["edge_Cs"].max(axis=1) * xmax[h["edge_copy"]] / h["edge_L0"])
        mom = self.model.per_copy("hinge").max(h["hinge_Cb"].max(axis=1) / h["hinge_ell"]) if m.n_hinges else 0.0
        effects = np.zeros(m.n_copies)
        for e in self.effects:
            effects = np.maximum(effects, np.broadcast_to(np.asarray(e.roundoff_floor(), dtype=float), m.n_copies))
        return np.maximum(eps * np.maximum(f / self.force_scale, mom / (self.force_scale * self.length_scale)),
                          effects / self.force_scale)

    def roundoff_floor(self) -> float:
        """The largest of ``roundoff_floors`` (all copies)."""
        return float(self.roundoff_floors().max())

    def displacement_floors(self) -> np.ndarray:
        """Per copy the estimated displacement measure that round-off alone produces at
        equilibrium: position errors eps |x| leave at DOF i a residual of at most k_i eps max|x|
        (k_i its Gershgorin stiffness, the row sum of |K_ij|), i.e. e_i <= eps max|x| / L_s,
        whatever the stiffnesses; twice that for the rounding of the force arithmetic itself.
        Effects' force floors divided by their own stiffness (force per range of the law) lie far
        below it."""
        eps = float(np.finfo(self.model.types.np).eps)
        return 2.0 * eps * self._position_bounds() / self.length_scale

    def displacement_floor(self) -> float:
        """The largest of ``displacement_floors`` (all copies)."""
        return float(self.displacement_floors().max())

    def energy(self, state, control) -> np.ndarray:
        """Total energy per copy (aJ) of the effects that have one."""
        total = np.zeros(self.model.n_copies)
        for e in self.effects:
            if e.static:
                en = e.energy(state, control)
                if en is not None:
                    total += en
        return total

    def reactions(self, state, control):
        """Reaction (force nN, moment aJ) of each clamp, per copy, at ``state``."""
        f, tau = self.evaluate_forces(state, control)
        return [c.reaction(state, f, tau) for c in self.constraints]
