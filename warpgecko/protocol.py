"""Loading protocols: sequences of prescribed loads or clamp displacements.

Each step is warm-started from the last equilibrium. The steps adapt: a solve that fails is retried
from the last equilibrium with the increment halved (up to ``max_cuts`` times in a row); after a
success short of the target the increment doubles again, up to the target. A step that still fails
raises ``NotConverged`` -- an unconverged state is never recorded as an equilibrium. Every
recorded step (the intermediate ones too) keeps the solver's statistics and the clamp reactions.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

from tqdm.auto import tqdm

from .solvers.result import NotConverged, SolveResult
from .validation import finite


@dataclass
class LoadStep:
    """One converged step: the load parameter, the solve, and the reactions of every clamp
    (list of (force (n_copies, 3) nN, moment (n_copies, 3) aJ))."""

    value: float
    result: SolveResult
    reactions: list = field(default_factory=list)

    @property
    def state(self):
        return self.result.state


def set_load_factor(control, value: float) -> None:
    control.set_load_factor(value)


def displacement_setter(direction) -> Callable:
    """A setter that prescribes the clamp displacement u * direction (nm)."""
    d = finite("direction", direction).reshape(3)
    return lambda control, u: control.set_displacement(u * d)


def follow(solver, state, control, values: Sequence[float], setter: Callable = set_load_factor,
           max_cuts: int = 6, progress: bool | str = False, start_value: float | None = None,
           on_step: Callable[[LoadStep], None] | None = None) -> list[LoadStep]:
    """Solve at each of ``values`` in turn (load factors by default; see ``displacement_setter``).

    ``start_value`` is the parameter of ``state`` (default 0, the unloaded reference). A failed
    step is cut in halves from the last equilibrium's value (``max_cuts`` consecutive failures
    raise); after each success the increment doubles, never past the target."""
    values = [float(v) for v in finite("values", values).ravel()]
    scene = solver.scene
    last_value = 0.0 if start_value is None else float(start_value)
    last_state = state
    steps: list[LoadStep] = []
    bar = tqdm(values, desc=progress if isinstance(progress, str) else "load steps", disable=not progress,
               leave=False, unit="step")
    for target in bar:
        increment, cuts = target - last_value, 0
        while True:
            value = target if abs(increment) >= abs(target - last_value) else last_value + increment
            setter(control, value)
            res = solver.solve(last_state, control)
            if res.converged:
                step = LoadStep(value, res, scene.reactions(res.state, control))
                steps.append(step)
                last_state, last_value = res.state, value
                if on_step:
                    on_step(step)
                if value == target:
                    break
                cuts, increment = 0, 2.0 * increment
                continue
            cuts += 1
            if cuts > max_cuts:
                raise NotConverged(f"{res.method} failed at load parameter {value:.6g} after {max_cuts} step cuts "
                                   f"from {last_value:.6g}: {res.message} (residual {res.max_residual:.3e})")
            increment = 0.5 * (value - last_value)
        bar.set_postfix(value=f"{target:.4g}", it=res.iterations, res=f"{res.max_residual:.1e}")
    return steps
