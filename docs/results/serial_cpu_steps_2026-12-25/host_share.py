"""Session script, kept with its results: the host's share of relaxation alone on the paper's mesh
with block masses, timed for LIMIT s (an alarm ends it): the captured loop against the rest of
Relaxation.solve (the mass refreshes, the host's checks, the backups, the kinetic energy).
    python docs/results/serial_cpu_steps_2026-12-25/host_share.py LIMIT OUT_DIR"""
import sys, time, signal, collections
import os
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "scenarios"))
import warpgecko.solvers.relaxation as R
from warpgecko.state import State
acc = collections.Counter()
def timed(cls, name, key):
    f = getattr(cls, name)
    def g(*a, **k):
        t = time.perf_counter(); r = f(*a, **k); acc[key] += time.perf_counter() - t; return r
    setattr(cls, name, g)
timed(R.Relaxation, "_run_chunk", "loop")
timed(R.Relaxation, "solve", "solve")
timed(R.Relaxation, "_masses", "masses")
timed(R.Relaxation, "_measures", "measures")
timed(R.Relaxation, "_kinetic_energy", "kinetic")
timed(State, "assign_copies", "assign_copies")
import spatula_pulloff as scenario
class Stop(Exception): pass
def alarm(*a): raise Stop()
signal.signal(signal.SIGALRM, alarm); signal.alarm(int(sys.argv[1]))
try:
    scenario.main(["--out", sys.argv[2], "--device", "cpu", "--solver", "relax", "--quiet", "--masses", "blocks"])
except Stop:
    pass
for k, v in acc.most_common(): print(f"{k:15s} {v:8.2f} s")
print("host in solve", acc["solve"] - acc["loop"])
