"""Session script, kept with its results: the scenario's relaxation alone on the paper's spatula
with the former scalar (Underwood) masses, for a same-machine A/B against the block masses:
    python docs/results/block_masses_2026-12-25/relax_alone_diagonal.py OUTDIR
(the same as ``spatula_pulloff.py --out OUTDIR --device cpu --solver relax --masses diagonal --quiet``)."""
import sys
sys.path.insert(0, "scenarios")
import spatula_pulloff as scenario
from warpgecko.solvers.relaxation import Relaxation

d = list(Relaxation.__init__.__defaults__)
d[-1] = "diagonal"  # the last keyword: masses
Relaxation.__init__.__defaults__ = tuple(d)
sys.exit(scenario.main(["--out", sys.argv[1], "--device", "cpu", "--solver", "relax", "--quiet"]))
