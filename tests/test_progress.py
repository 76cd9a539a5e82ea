"""The progress bar of the protocols (warpgecko.progress): its total is the plan, corrected as the
phases end, and becomes the number of solves done when the run ends."""
import pytest

from warpgecko.progress import Progress


def test_total_follows_the_plan_and_the_phases_that_ended():
    bar = Progress("run", {"approach": 10, "push": 5, "pull": 20}, enabled=False)
    assert bar.total == 35
    bar.start("approach")
    for _ in range(4):
        bar.tick()
    assert bar.total == 35  # within the plan
    bar.start("push", 5, later={"pull": 30})  # the approach ended early; the pull re-planned
    assert bar.total == 4 + 5 + 30
    for _ in range(7):  # the push ran past its plan: the total grows with it
        bar.tick()
    assert bar.total == 4 + 7 + 30
    bar.start("pull")
    bar.tick()
    bar.finish()
    assert bar.total == sum(bar.done.values()) == 12
    with pytest.raises(ValueError, match="phase must be one of"):
        bar.start("unplanned")
    bar.close()
