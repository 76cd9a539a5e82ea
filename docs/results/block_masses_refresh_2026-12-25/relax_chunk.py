"""Session script, kept with its results: ``spatula_pulloff.py --out OUT --device cpu --solver relax
--quiet --masses KIND [more flags]`` with Relaxation's chunk C (window 48 000 iterations):
    python docs/results/block_masses_refresh_2026-12-25/relax_chunk.py OUT KIND C [flags]"""
import sys
sys.path.insert(0, "scenarios")
import spatula_pulloff as scenario
from warpgecko.solvers.relaxation import Relaxation
out, kind, chunk = sys.argv[1], sys.argv[2], int(sys.argv[3])
d = list(Relaxation.__init__.__defaults__)
names = Relaxation.__init__.__code__.co_varnames[2:2 + len(d)]
d[names.index("chunk")] = chunk; d[names.index("window")] = 48000 // chunk
Relaxation.__init__.__defaults__ = tuple(d)
sys.exit(scenario.main(["--out", out, "--device", "cpu", "--solver", "relax", "--quiet", "--masses", kind] + sys.argv[4:]))
