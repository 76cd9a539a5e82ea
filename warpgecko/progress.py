"""Progress of a load protocol: one tqdm bar whose total is the protocol's plan, phase by phase.

A protocol names the phase of every solve it ticks and, when a phase starts, the number of solves it
plans there: an exact count where the phase's end is known (a push by ``u_push`` in steps of
``du``), else the protocol's bound on it. The bar's total is

    solves of the finished phases + max(planned, done) of the current phase + planned of the later ones,

so it is corrected each time a phase ends (early or late) and converges on the number of solves the
run really takes. The ETA is tqdm's: the remaining count over the rate of recent solves (an
exponential moving average of the time per solve, ``SMOOTHING``).
"""
from __future__ import annotations

from tqdm.auto import tqdm

#: weight of the latest solve in tqdm's moving average of the time per solve (about the last ten)
SMOOTHING = 0.1


class Progress:
    """A bar over the phases ``plan`` (phase name -> planned solves, in protocol order).

    ``enabled=False`` shows nothing (the counts are kept all the same)."""

    def __init__(self, desc: str, plan: dict[str, int], enabled: bool = True, unit: str = "solve"):
        self.plan = {name: max(int(n), 0) for name, n in plan.items()}
        self.order = list(self.plan)
        self.phase: str | None = None
        self.done: dict[str, int] = {}
        self.desc = desc
        self.bar = tqdm(desc=desc, total=self.total, unit=unit, disable=not enabled, smoothing=SMOOTHING,
                        leave=True, dynamic_ncols=True)

    @property
    def total(self) -> int:
        """The current estimate of all solves of the run."""
        cur = self.order.index(self.phase) if self.phase in self.order else -1
        out = 0
        for k, name in enumerate(self.order):
            done = self.done.get(name, 0)
            out += done if k < cur else max(done, self.plan[name]) if k == cur else self.plan[name]
        return out

    def start(self, phase: str, planned: int | None = None, later: dict[str, int] | None = None) -> None:
        """Enter ``phase`` (a name of the plan), replacing its planned count by ``planned`` and the
        later phases' by ``later``; the phases before it count with the solves they took."""
        if phase not in self.plan:
            raise ValueError(f"phase must be one of {self.order}; got {phase!r}")
        self.phase = phase
        if planned is not None:
            self.plan[phase] = max(int(planned), 0)
        for name, n in (later or {}).items():
            self.plan[name] = max(int(n), 0)
        self.bar.set_description_str(f"{self.desc} [{phase}]", refresh=False)
        self._refresh_total()

    def tick(self, info: str = "") -> None:
        """One solve of the current phase done; ``info`` is shown after the bar."""
        self.done[self.phase] = self.done.get(self.phase, 0) + 1
        self._refresh_total()
        self.bar.update(1)
        if info:
            self.bar.set_postfix_str(info, refresh=False)

    def finish(self) -> None:
        """The run has ended: the total becomes the solves it took (phases not reached drop out)."""
        self.plan = {name: self.done.get(name, 0) for name in self.order}
        self._refresh_total()
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()

    def _refresh_total(self) -> None:
        self.bar.total = self.total
