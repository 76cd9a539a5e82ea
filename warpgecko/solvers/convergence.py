"""The stopping rule every solver shares: two measures per free DOF and the tolerances they meet.

For a free node or frame i with generalized force g_i (nN on nodes, aJ on frames) at a state,

    force measure         r_i = |g_i| / F_s  (nodes),   |g_i| / (F_s L_s)  (frames)
    displacement measure  e_i = |g_i| s_i / (k_i L_s)

with F_s, L_s the scene's force and length scales, k_i the DOF's Gershgorin stiffness (the largest
absolute row sum of its rows of the tangent, rotations measured as l theta; nN/nm) and s_i = 1 for
nodes, the frame's length l for frames. e_i is the displacement (nm, or rotation x l) that would
balance g_i against the DOF's own stiffness, relative to L_s. A copy is converged when

    max_i r_i <= tol_force   and   max_i e_i <= tol_disp.

The force measure alone cannot be tight where stiffnesses differ: its round-off floor is set by
the stiffest element (eps |x| k_max / F_s), so a soft region could stay unbalanced under a
tolerance that the stiff region can just reach. The displacement measure divides each DOF's
residual by its own stiffness, and its round-off floor is eps max|x| / L_s whatever the
stiffnesses (the residual that a position error eps |x| leaves at a DOF is at most k_i eps |x|, by
the definition of k_i): a tight displacement tolerance is always reachable. Neither measure bounds
the distance to the discrete equilibrium by itself -- the error is K^-1 g, up to cond(D^-1 K) times
e -- which is why Newton also requires its own correction, K^-1 g per DOF, below tol_disp L_s
(``solvers.newton``).

The measures are computed by one device function (``kernels.relaxation.dof_measures``) for the
relaxation's in-loop check, for its check on the returned state and for Newton, in the model's
precision: the in-loop and host checks of the same forces give the same answer.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import warp as wp

from ..kernels.relaxation import relaxation
from .tangent import gershgorin_masses

#: the default tolerances where the scene's round-off floors allow them
FORCE_TOL = 1e-8
DISP_TOL = 1e-12
#: a default tolerance is at least this many times the round-off floor of its measure
FLOOR_MARGIN = 8.0


@dataclass(frozen=True)
class Tolerances:
    """force: on max r_i (-); displacement: on max e_i (-), both as in the module docstring: one
    value for every copy, or an array with one per copy (copies whose round-off floors differ)."""

    force: float | np.ndarray
    displacement: float | np.ndarray

    def met(self, force: np.ndarray, disp: np.ndarray) -> np.ndarray:
        """Per copy: both measures at or below their tolerances."""
        return (np.asarray(force) <= self.force) & (np.asarray(disp) <= self.displacement)

    def __str__(self) -> str:
        def show(v):
            a = np.atleast_1d(v)
            return f"{a.min():.3g}" if a.min() == a.max() else f"{a.min():.3g} to {a.max():.3g} (per copy)"

        return f"force {show(self.force)}, displacement {show(self.displacement)}"


def tolerances(scene, force=None, displacement=None, force_default: float = FORCE_TOL, disp_default: float = DISP_TOL,
               force_margin: float = FLOOR_MARGIN) -> Tolerances:
    """Tolerances for ``scene``, per copy from each copy's round-off floors
    (``Scene.roundoff_floors``, ``displacement_floors``): given values (one, or one per copy) are
    kept (refused below twice the measure's round-off floor, where they could never be reached); a
    missing one is the default, raised to a margin (``force_margin`` for the force measure,
    FLOOR_MARGIN for the displacement measure) times the floor where the copy's round-off does not
    allow the default. A tolerance equal for every copy is one float."""
    out = []
    B = scene.model.n_copies
    floors = (scene.roundoff_floors(), scene.displacement_floors())
    for name, value, default, floor, margin in (
            ("tol (relative residual)", force, force_default, floors[0], force_margin),
            ("disp_tol (relative displacement)", displacement, disp_default, floors[1], FLOOR_MARGIN)):
        if value is None:
            tol = np.maximum(float(default), margin * floor)
        else:
            tol = np.asarray(value, dtype=float)
            if not (np.all(np.isfinite(tol)) and np.all(tol > 0)) or tol.size not in (1, B) or tol.ndim > 1:
                raise ValueError(f"{name} must be > 0, one value or one per copy ({B},); got {value!r}")
            tol = np.broadcast_to(tol.reshape(-1), (B,))
            if np.any(tol < 2.0 * floor):
                raise ValueError(f"{name} = {tol.min():g} is below twice the round-off floor of this scene in "
                                 f"{scene.model.dtype.__name__} ({floor.max():.2e}); it could never be reached")
        out.append(float(tol[0]) if np.all(tol == tol[0]) else np.array(tol))
    return Tolerances(*out)


def reachable_force_tol(scene, tol: float | None) -> float | None:
    """A force tolerance the scene can reach: ``tol`` (None: left to the solvers' defaults) where it
    is at least twice the scene's round-off floor of the force measure, else FLOOR_MARGIN x that
    floor, with a warning that says so. The force measure's floor is set by the stiffest element
    (a rod whose E jumps by 1e6 between its halves), while
    the displacement measure's is not: with its tolerance, that one still bounds the error of the
    soft parts, so raising the force tolerance to the floor loses no accuracy that round-off had
    allowed."""
    if tol is None:
        return None
    tol = float(tol)
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol (relative residual) must be > 0; got {tol!r}")
    floor = scene.roundoff_floor()
    if tol >= 2.0 * floor:
        return tol
    raised = FLOOR_MARGIN * floor
    warnings.warn(f"tol (relative residual) = {tol:g} is below twice this scene's round-off floor of the force "
                  f"measure ({floor:.2e} in {scene.model.dtype.__name__}, set by its stiffest element): using "
                  f"{raised:.3g}; the displacement measure (disp_tol) still bounds the error", stacklevel=3)
    return raised


def dofs(scene, stiff, mass=None, inv_mass=None):
    """The kernels' per-DOF struct for ``scene`` with the Gershgorin stiffness ``stiff`` (k_i per
    group: node n -> n, frame k -> N + k) and, for a relaxation, its masses (``solvers.masses``)."""
    m = scene.model
    kern = relaxation(m.dtype)
    d = kern.Dofs()
    d.n_nodes, d.n_copies = m.n_nodes, m.n_copies
    d.node_free = wp.array(scene.node_free, dtype=wp.int32, device=m.device)
    d.frame_free = wp.array(scene.frame_free, dtype=wp.int32, device=m.device)
    d.node_copy, d.frame_copy = m.node_copy, m.frame_copy
    d.stiff = stiff
    if mass is not None:
        d.mass, d.inv_mass = mass, inv_mass
    d.frame_length = m.frame_length
    d.inv_force_scale = m.dtype(1.0 / scene.force_scale)
    d.inv_moment_scale = m.dtype(1.0 / (scene.force_scale * scene.length_scale))
    d.inv_length_scale = m.dtype(1.0 / scene.length_scale)
    return d


def evaluate(scene, d, f, tau, out=None) -> tuple[np.ndarray, np.ndarray]:
    """(max r_i, max e_i) per copy over the free DOFs of ``d`` for the forces f, tau (inf where a
    force is not finite). ``out``: two device arrays (n_copies) to reduce into (default: new ones)."""
    m = scene.model
    kern = relaxation(m.dtype)
    if out is None:
        out = tuple(wp.zeros(m.n_copies, dtype=m.dtype, device=m.device) for _ in range(2))
    else:
        for a in out:
            a.zero_()
    force, disp = out
    wp.launch(kern.residual_measures, dim=m.n_nodes + m.n_frames, device=m.device, inputs=[d, f, tau, force, disp])
    return force.numpy().astype(np.float64), disp.numpy().astype(np.float64)


class Measure:
    """Both measures of a scene with the Gershgorin stiffness k_i of a chosen state (``refresh``);
    the force measure alone needs no refresh."""

    def __init__(self, scene):
        m = scene.model
        self.scene = scene
        self.stiff = wp.ones(m.n_nodes + m.n_frames, dtype=m.dtype, device=m.device)
        self.dofs = dofs(scene, self.stiff)
        self._out = tuple(wp.zeros(m.n_copies, dtype=m.dtype, device=m.device) for _ in range(2))

    def refresh(self, state, control=None) -> None:
        """k_i from the tangent at ``state`` under ``control`` (mass factor 1: safety 4 at dt = 1)."""
        N = self.scene.model.n_nodes
        gershgorin_masses(self.scene, state, self.stiff[:N], self.stiff[N:], safety=4.0, control=control)

    def __call__(self, f, tau) -> tuple[np.ndarray, np.ndarray]:
        return evaluate(self.scene, self.dofs, f, tau, self._out)
