"""Session script, kept with its results: ``relax_batch_rate.py`` (docs/results/gpu_relax_batch_2026-12-24_late)
with the relaxation's masses set to KIND (blocks or diagonal) in every batch and route it builds.
   python3 docs/results/block_masses_2026-12-25/rate_with_masses.py KIND OUTDIR DEVICE B:LIMIT_S [...]"""
import runpy, sys
kind = sys.argv.pop(1)
import warpgecko.gecko.spatula_batch as batch
import warpgecko.solvers.route as route
_run, _route = batch.run_batch, route.solver_route
batch.run_batch = lambda *a, **k: _run(*a, **{**k, "masses": kind})
route.solver_route = lambda *a, **k: _route(*a, **{**k, "masses": kind})
runpy.run_path("docs/results/gpu_relax_batch_2026-12-24_late/relax_batch_rate.py", run_name="__main__")
