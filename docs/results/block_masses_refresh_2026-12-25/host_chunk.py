"""Session script, kept with its results: a cProfile of the paper's spatula by relaxation alone with
block masses for LIMIT s (an alarm ends it), by cumulative time: the host's share of each chunk.
    python docs/results/block_masses_refresh_2026-12-25/host_chunk.py LIMIT"""
import cProfile, pstats, signal, sys, io
sys.path.insert(0, "scenarios")
import spatula_pulloff as scenario
class Stop(Exception): pass
def alarm(*a): raise Stop()
signal.signal(signal.SIGALRM, alarm)
pr = cProfile.Profile()
signal.alarm(int(sys.argv[1]))
try:
    pr.enable()
    scenario.main(["--out", "/tmp/runs/prof_out", "--device", "cpu", "--solver", "relax", "--quiet", "--masses", "blocks"])
except Stop:
    pass
finally:
    pr.disable()
s = io.StringIO()
pstats.Stats(pr, stream=s).sort_stats("cumulative").print_stats(45)
print(s.getvalue())
