"""Pseudo-arc-length continuation of a scene's equilibrium path in one load parameter u.

The unknowns are the free DOFs q and u (a clamp displacement, nm, or a load factor, set on the
``Control`` by a setter as in ``protocol.follow``), the equations the static residual on the free
DOFs, g_f(q, u) = 0, bordered by the arc-length constraint (Keller's pseudo-arc length)

    <t, (z(q) - z_b, u - u_b)> = ds,     <a, b> = mean_i(a_z,i b_z,i) + u_s^2 a_u b_u,

with z the free DOFs in nm (positions, and rotations x the frame's length l: ``Newton``'s scaled
norm times L_s), (z_b, u_b) the last point of the path and t its unit tangent: the step ds (nm)
mixes the RMS displacement of the free DOFs with the change of u (times u_s, nm per unit of u:
1 for a clamp displacement in nm), so the path can turn back in u.
Newton's corrector solves, with the exact tangent K = -dg/dq,

    [ K_ff        -g_u ] [dq]   [ g_f            ]
    [ t_z S / n  u_s^2 t_u ] [du] = [ ds - <t, dz> ]    (S: nm per DOF unit, n: free DOFs)

by SuperLU: the bordered matrix is regular at a simple fold, where K_ff is singular.
g_u = dg_f/du at fixed free DOFs = -K_fc dc/du + d g_f/du|explicit, exact for a setter affine in
u (``displacement_setter``, ``set_load_factor``; checked). The tangent at a point solves the same
matrix with the right-hand side (0, 1), oriented along the previous tangent. A step is accepted
only if the corrected point lies within ``MAX_CORRECTION`` ds of the predicted one and the tangent
turns by less than acos(``MIN_TURN_COS``); else it is retried with ds halved (so that the corrector
cannot cross to another branch where the path is curved, next to a fold).

Folds: the sign of det K_ff (SuperLU's pivots and the parities of its permutations) changes at a
limit point, where du/ds = t_u changes sign too. A change between two points is refined by
regula falsi on t_u (every third step a bisection) along the pseudo-arc length from the point
before it, until |u_a - u_b| and max |t_u| (s_b - s_a) are both <= ``fold_tol`` (nm): u varies by
less than that over the bracket, which holds the extremum of u. A sign change of det K_ff
without one of t_u is reported as a bifurcation (not followed). A segment is the part of the path
between folds; at the middle point of each, the 12 eigenvalues of K_ff nearest zero (shift-invert
Arnoldi; K_ff need not be symmetric) and det K_ff bound its unstable modes (eigenvalues with a
negative real part) from below: a segment is called stable where none is found and det K_ff > 0.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .. import so3
from ..validation import positive, positive_int
from .newton import Newton
from .result import NotConverged
from .tangent import stiffness

#: the smallest cosine between successive unit tangents of an accepted step (about 26 degrees)
MIN_TURN_COS = 0.9
#: the largest distance of the corrected point from the predicted one, as a fraction of ds: a corrector
#: that travels farther may have crossed to another branch (the step is retried shorter)
MAX_CORRECTION = 0.3
#: eigenvalues of K_ff nearest zero examined for a segment's unstable modes
UNSTABLE_PROBE = 12


@dataclass
class PathPoint:
    """One converged equilibrium of the path: u (the parameter), s (arc length from the start, nm),
    du_ds (the tangent's u component), det_sign (of K_ff), segment (folds passed before it),
    iterations (corrector), state."""

    u: float
    s: float
    du_ds: float
    det_sign: int
    segment: int
    iterations: int
    state: object
    tangent: tuple = field(repr=False, default=None)  # (t_z (nm), t_u) at the point


@dataclass
class Fold:
    """A limit point: ``kind`` 'max' (u turns back) or 'min'; ``u`` its parameter (to ``fold_tol``);
    ``point`` the index in the path of the located equilibrium next to it; ``bracket_u`` the
    spread of u over the final bracket; ``eigenvalue`` of K_ff nearest zero there."""

    kind: str
    u: float
    s: float
    point: int
    bracket_u: float
    refinements: int
    eigenvalue: float = float("nan")


@dataclass
class ContinuationResult:
    points: list[PathPoint]
    folds: list[Fold]
    bifurcations: list[int]  # point indices after which det K_ff changed sign without a fold
    segment_index: dict  # segment -> its unstable modes at its middle point (``Continuation.unstable_modes``)
    wall_s: float = 0.0
    message: str = ""

    @property
    def u(self) -> np.ndarray:
        return np.array([p.u for p in self.points])


class Continuation:
    """Arc-length continuation on ``scene`` (module docstring): ``setter(control, u)`` prescribes u
    (affine in u); ``ds`` (nm) the first step, adapted between ``ds_min`` and ``ds_max`` to
    ``target_iter`` corrector iterations; ``fold_tol`` (in units of u) the accuracy of each fold's
    u; ``u_scale`` (nm per unit of u; 1 for a displacement in nm, e.g. L_s for a load factor) weighs
    u in the arc length. The tolerances are those of the exact-tangent ``Newton`` of ``scene``
    (``newton``)."""

    def __init__(self, scene, setter: Callable, ds: float = 2.0, ds_min: float = 1e-6, ds_max: float | None = None,
                 fold_tol: float = 1e-3, max_iter: int = 12, target_iter: int = 4, newton: Newton | None = None,
                 u_scale: float = 1.0):
        self.scene, self.setter = scene, setter
        self.newton = newton or Newton(scene, tangent="exact")
        if not self.newton.exact:
            raise ValueError("the continuation needs a Newton with tangent='exact'")
        self.ds = positive("ds (arc-length step, nm)", ds)
        self.ds_min = positive("ds_min (nm)", ds_min)
        self.ds_max = positive("ds_max (nm)", ds if ds_max is None else ds_max)
        self.fold_tol = positive("fold_tol (nm)", fold_tol)
        self.max_iter = positive_int("max_iter", max_iter)
        self.target_iter = positive_int("target_iter", target_iter)
        self.u_scale = positive("u_scale (nm per unit of u)", u_scale)
        nt = self.newton
        self.free = nt.free
        self.n = len(self.free)
        self.S = nt.dof_weights * scene.length_scale  # nm per DOF unit: 1 on positions, the frame's length on rotations
        self.tol = nt.tolerances
        self._dc = self._explicit = self._ff = None

    # ------------------------------------------------------------------ pieces
    def _set(self, state, control, u: float) -> None:
        self.setter(control, u)
        self.scene.apply_constraints(state, control)

    def _rates(self, state, control, u: float) -> None:
        """dc/du (all DOFs: the clamped ones' motion per unit u) and the explicit dg/du at fixed
        DOFs, from the setter at u, u + 1, u + 2; refuses a setter that is not affine in u."""
        st = state.copy()
        xs, qs, gs = [], [], []
        for k in range(3):
            self._set(st, control, u + k)
            xs.append(st.positions())
            qs.append(st.rotations())
            gs.append(self._g(st, control))
        dc = [np.concatenate([(xs[k + 1] - xs[k]).ravel(),
                              so3.spin_between(qs[k + 1], qs[k]).ravel()])
              for k in range(2)]
        # the explicit part: the forces at the clamp of u + 1 under the control of u + 1 and u
        self._set(st, control, u + 1)
        self.setter(control, u)
        g_u_at = self._g(st, control)
        self.setter(control, u + 2)
        g_2 = self._g(st, control)
        ex = [gs[1] - g_u_at, g_2 - gs[1]]
        scale = max(np.abs(dc[0]).max(), 1e-300)
        gscale = max(np.abs(ex[0]).max(), np.abs(gs[1]).max(), 1e-300)
        if np.abs(dc[1] - dc[0]).max() > 1e-9 * scale or np.abs(ex[1] - ex[0]).max() > 1e-9 * gscale:
            raise ValueError("setter must prescribe the clamps and loads as an affine function of u "
                             "(as protocol.displacement_setter and set_load_factor do)")
        self._dc, self._explicit = dc[0], ex[0][self.free]
        self._set(state, control, u)

    def _g(self, state, control) -> np.ndarray:
        return self.newton.forces(state, control)[0]

    def _jacobian(self, state, control):
        """K_ff (CSC) and g_u at ``state`` (its clamps at u under ``control``)."""
        K = stiffness(self.scene, state, True, control)
        g_u = -(K @ self._dc)[self.free] + self._explicit
        if self._ff is None or self._ff[0] != K.data.shape:  # where each entry of K_ff sits in K's blocks
            tag = sp.bsr_matrix((np.arange(1.0, K.data.size + 1.0).reshape(K.data.shape), K.indices, K.indptr),
                                shape=K.shape)
            pattern = tag.tocsr()[self.free][:, self.free].tocsc()
            self._ff = (K.data.shape, pattern, pattern.data.astype(np.int64) - 1)
        _, pattern, where = self._ff
        Kff = pattern.copy()
        Kff.data = K.data.ravel()[where]
        return Kff, g_u

    def _bordered(self, Kff, g_u, t):
        """SuperLU of [K_ff, -g_u; t_z S / n, u_s^2 t_u] (assembled in CSC directly), None if singular."""
        t_z, t_u = t
        n, ends = self.n, Kff.indptr[1:]
        data = np.insert(Kff.data, ends, t_z * self.S / n)  # the last row: one entry at the end of each column
        indices = np.insert(Kff.indices, ends, n)
        data = np.concatenate([data, -g_u, [self.u_scale * self.u_scale * t_u]])  # the last column, dense
        indices = np.concatenate([indices, np.arange(n + 1)])
        indptr = np.concatenate([Kff.indptr + np.arange(n + 1), [Kff.indptr[-1] + 2 * n + 1]])
        try:
            return spla.splu(sp.csc_matrix((data, indices, indptr), shape=(n + 1, n + 1)))
        except RuntimeError:
            return None

    def _offset(self, state, base) -> np.ndarray:
        """z(state) - z(base) on the free DOFs, nm (rotations x frame length)."""
        dx = state.positions() - base.positions()
        dth = so3.spin_between(state.rotations(), base.rotations())
        return np.concatenate([dx.ravel(), dth.ravel()])[self.free] * self.S

    def _dot(self, a, b) -> float:
        uu = self.u_scale * self.u_scale * a[1] * b[1]
        return float(np.mean(a[0] * b[0])) + uu if self.n else uu

    def _move(self, st, control, u, dq_free, du):
        """st <- st moved by the free-DOF correction dq_free (x + dx, q <- exp(dtheta) q: the steps
        are short, so the additive update does not stretch the rods) and u + du (the clamps with it)."""
        full = np.zeros(self.scene.model.n_dofs)
        full[self.free] = dq_free
        dx, dth = self.newton.split(full)
        st.x.assign(st.positions() + dx)
        st.q.assign(so3.quat_mul(so3.quat_from_rotvec(dth), st.rotations()))
        self._set(st, control, u + du)
        return u + du

    def det_sign(self, Kff) -> int:
        """Sign of det K_ff from its SuperLU factors (0 if singular)."""
        try:
            lu = spla.splu(Kff)
        except RuntimeError:
            return 0
        d = lu.U.diagonal()
        return int(np.prod(np.sign(d))) * _parity(lu.perm_r) * _parity(lu.perm_c)

    def _near_zero(self, state, control, k: int) -> np.ndarray:
        """The k eigenvalues of K_ff nearest zero (shift-invert Arnoldi), by distance; NaN if
        ARPACK fails."""
        Kff, _ = self._jacobian(state, control)
        k = max(1, min(k, self.n - 2))
        try:
            w = spla.eigs(Kff, k=k, sigma=0.0, which="LM", return_eigenvectors=False)
        except (RuntimeError, spla.ArpackNoConvergence):
            return np.full(k, np.nan)
        return w[np.argsort(np.abs(w))]

    def eigenvalue_near_zero(self, state, control) -> float:
        """The real part of the eigenvalue of K_ff nearest zero."""
        return float(self._near_zero(state, control, 1)[0].real)

    def unstable_modes(self, state, control, k: int = UNSTABLE_PROBE) -> int:
        """A lower bound of the unstable modes at ``state`` (eigenvalues of K_ff with a negative
        real part): those among the k nearest zero, and at least 1 where det K_ff < 0; -1 if
        ARPACK fails."""
        w = self._near_zero(state, control, k)
        if not np.all(np.isfinite(w)):
            return -1
        n = int(np.sum(w.real < 0))
        return max(n, 1) if self.det_sign(self._jacobian(state, control)[0]) < 0 else n

    def _tangent(self, Kff, g_u, t_prev):
        """The unit tangent solving [K_ff, -g_u; t_prev] v = (0, 1), oriented along t_prev."""
        lu = self._bordered(Kff, g_u, t_prev)
        if lu is None:
            return None
        rhs = np.zeros(self.n + 1)
        rhs[-1] = 1.0
        v = lu.solve(rhs)
        if not np.all(np.isfinite(v)):
            return None
        t = (v[:-1] * self.S, float(v[-1]))
        norm = np.sqrt(self._dot(t, t))
        sign = 1.0 if self._dot(t, t_prev) >= 0 else -1.0
        return t[0] * sign / norm, t[1] * sign / norm

    # ------------------------------------------------------------------ one step
    def _correct(self, base: PathPoint, control, ds: float):
        """The point at pseudo-arc length ds from ``base`` along its tangent: (state, u,
        iterations, K_ff, g_u), or None if the corrector fails."""
        t_z, t_u = base.tangent
        st = base.state.copy()
        u = self._move(st, control, base.u, t_z * ds / self.S, t_u * ds)
        predicted, u_pred = st.copy(), u
        nt = self.newton
        for it in range(1, self.max_iter + 1):
            g = self._g(st, control)
            if not np.all(np.isfinite(g)):
                return None
            Kff, g_u = self._jacobian(st, control)
            lu = self._bordered(Kff, g_u, base.tangent)
            if lu is None:
                return None
            N0 = self._dot((t_z, t_u), (self._offset(st, base.state), u - base.u))
            d = lu.solve(np.concatenate([g[self.free], [ds - N0]]))
            if not np.all(np.isfinite(d)) or nt.step_cap(d[:-1]) < 1.0:
                return None
            small = np.all(nt.correction_error(d[:-1]) <= self.tol.displacement) and \
                abs(d[-1]) <= self.tol.displacement * self.scene.length_scale
            x0, q0, u0 = st.positions(), st.rotations(), u
            u = self._move(st, control, u, d[:-1], d[-1])
            if small:
                ok, *_ = nt.check(st, control)
                if not ok:  # the corrected state misses the residual measures: try the iterate itself
                    st.x.assign(x0)
                    st.q.assign(q0)
                    u = u0
                    self._set(st, control, u)
                    ok, *_ = nt.check(st, control)
                if ok:
                    dz = self._offset(st, predicted)
                    if np.sqrt(self._dot((dz, u - u_pred), (dz, u - u_pred))) > MAX_CORRECTION * ds:
                        return None  # too far from the prediction: perhaps another branch
                    Kff, g_u = self._jacobian(st, control)
                    return st, u, it, Kff, g_u
        return None

    def _point(self, base: PathPoint, control, ds: float):
        """The next point at ds from ``base`` (tangent and det sign included), or None."""
        found = self._correct(base, control, ds)
        if found is None:
            return None
        st, u, it, Kff, g_u = found
        t = self._tangent(Kff, g_u, base.tangent)
        if t is None or self._dot(t, base.tangent) < MIN_TURN_COS:
            return None
        return PathPoint(u, base.s + ds, t[1], self.det_sign(Kff), base.segment, it, st, t)

    # ------------------------------------------------------------------ the path
    def start(self, state, control, u0: float, direction: float = 1.0) -> PathPoint:
        """The first point: the equilibrium at u0 from ``state`` (exact Newton; raises if it does not
        converge), its tangent oriented so that u grows with s if ``direction`` > 0."""
        state = state.copy()
        self._set(state, control, u0)
        self._rates(state, control, u0)
        res = self.newton.solve(state, control).require()
        st = res.state
        Kff, g_u = self._jacobian(st, control)
        t = self._tangent(Kff, g_u, (np.zeros(self.n), 1.0 if direction > 0 else -1.0))
        if t is None:
            raise NotConverged(f"the tangent at the start (u = {u0}) is singular: a fold or a bifurcation")
        return PathPoint(u0, 0.0, t[1], self.det_sign(Kff), 0, res.iterations, st, t)

    def trace(self, state, control, u0: float, stop: Callable[[PathPoint, "ContinuationResult"], bool],
              max_points: int = 10_000, direction: float = 1.0, progress=None) -> ContinuationResult:
        """Follow the path from the equilibrium at u0 near ``state`` until ``stop(point, result)``
        (after each point) or ``max_points``; locates every fold on the way. ``progress(point)``:
        called after each accepted point. Raises NotConverged when the step falls below ds_min."""
        t0 = time.perf_counter()
        first = self.start(state, control, u0, direction)
        out = ContinuationResult([first], [], [], {})
        ds = self.ds
        while len(out.points) < max_points:
            last = out.points[-1]
            new = self._point(last, control, ds)
            if new is None:
                ds *= 0.5
                if ds < self.ds_min:
                    err = NotConverged(f"continuation stalled at u = {last.u:.6g} (s = {last.s:.6g} nm): no "
                                       f"step down to ds_min = {self.ds_min:g} nm converged")
                    err.result = out  # the path so far (every point of it converged)
                    raise err
                continue
            if np.sign(new.du_ds) != np.sign(last.du_ds) and new.du_ds != 0.0:
                fold = self._locate(last, new, control, out)
                new.segment = last.segment + 1
                out.folds.append(fold)
            elif new.det_sign != last.det_sign:
                out.bifurcations.append(len(out.points) - 1)
            out.points.append(new)
            if progress is not None:
                progress(new)
            it = new.iterations
            grow = 1.5 if it <= self.target_iter else (0.7 if it > self.target_iter + 2 else 1.0)
            ds = float(np.clip(ds * grow, self.ds_min, self.ds_max))
            if stop(new, out):
                break
        else:
            out.message = f"stopped after max_points = {max_points} points"
        for k in sorted({p.segment for p in out.points}):
            on = [p for p in out.points if p.segment == k]
            out.segment_index[k] = self.unstable_modes(on[len(on) // 2].state, control)
        out.wall_s = time.perf_counter() - t0
        return out

    def _locate(self, a: PathPoint, b: PathPoint, control, out: ContinuationResult) -> Fold:
        """The fold between a and b (t_u changes sign): regula falsi on t_u(sigma) (every third step
        a bisection), sigma the pseudo-arc length from a along a's tangent, until u is bracketed to
        fold_tol. The bracket's ends are added to the path (b itself is added by the caller)."""
        lo, hi = (0.0, a), (b.s - a.s, b)
        for k in range(200):
            (s_l, p_l), (s_r, p_r) = lo, hi
            if abs(p_l.u - p_r.u) <= self.fold_tol and \
                    max(abs(p_l.du_ds), abs(p_r.du_ds)) * (s_r - s_l) <= self.fold_tol:
                break
            sig = s_l + (s_r - s_l) * p_l.du_ds / (p_l.du_ds - p_r.du_ds)
            if k % 3 == 2 or not s_l < sig < s_r:
                sig = 0.5 * (s_l + s_r)
            p = self._point(a, control, sig)
            if p is None:  # no convergence there: bisect instead
                sig = 0.5 * (s_l + s_r)
                p = self._point(a, control, sig)
                if p is None:
                    raise NotConverged(f"fold near u = {p_l.u:.6g}: no corrector converged at pseudo-arc {sig:.3g} nm")
            if np.sign(p.du_ds) == np.sign(a.du_ds):
                lo = (sig, p)
            else:
                hi = (sig, p)
        else:
            raise NotConverged(f"fold near u = {a.u:.6g} not located to {self.fold_tol} nm in 200 refinements")
        (s_l, p_l), (s_r, p_r) = lo, hi
        # the extremum of u where the tangent's u component, linear over the bracket, vanishes
        w = p_l.du_ds / (p_l.du_ds - p_r.du_ds)
        u_f = p_l.u + 0.5 * p_l.du_ds * w * (s_r - s_l)
        p_r.segment = a.segment + 1
        located = [p for p in (p_l, p_r) if p is not a and p is not b]
        first = len(out.points)
        out.points.extend(located)
        near = p_l if abs(p_l.du_ds) <= abs(p_r.du_ds) else p_r
        ids = [id(p) for p in located]
        index = first + ids.index(id(near)) if id(near) in ids else (first - 1 if near is a else first + len(located))
        return Fold("max" if a.du_ds > 0 else "min", float(u_f), a.s + s_l + w * (s_r - s_l), index,
                    abs(p_l.u - p_r.u), k, self.eigenvalue_near_zero(near.state, control))


def _parity(perm: np.ndarray) -> int:
    """+1 for an even permutation, -1 for an odd one."""
    perm = np.asarray(perm)
    seen = np.zeros(len(perm), dtype=bool)
    cycles = 0
    for i in range(len(perm)):
        if not seen[i]:
            cycles += 1
            j = i
            while not seen[j]:
                seen[j] = True
                j = perm[j]
    return -1 if (len(perm) - cycles) % 2 else 1
