"""Session script, kept with its results: rewrites kernels/relaxation.py's viscous step without a part
(A: the measures, B: the per-copy reduction, C: the 3x3 mass products, D: the frames' spin), for
timing only; restore the file with git checkout afterwards:
    python docs/results/block_masses_refresh_2026-12-25/variant.py A && python .../cpu_step.py; git checkout kernels/relaxation.py"""
import sys
src = open("kernels/relaxation.py").read()
head, rest = src.split("    def viscous_velocity", 1)
body, tail = rest.split("    # ---------------------------------------------------------------- FIRE", 1)
v = sys.argv[1]
if "A" in v:
    body = body.replace("r, e = dof_measures(d, i, g)", "pass").replace("r, e = dof_measures(d, tid, g)", "pass")
if "B" in v:
    body = body.replace("        reduce_to_slots(d, s, ids, slot, block, lane, mine, r, e, vec4(dtype(0.0), num, den, dtype(0.0)))\n", "")
if "C" in v:
    body = body.replace("den = wp.dot(v, d.mass[tid] * v)", "den = wp.dot(v, v)").replace("(d.inv_mass[tid] * g) * ac[1]", "g * ac[1]")
if "D" in v:  # no spin
    body = body.replace("q[k] = spin(q[k], wk, dt)", "")
open("kernels/relaxation.py", "w").write(head + "    def viscous_velocity" + body + "    # ---------------------------------------------------------------- FIRE" + tail)
