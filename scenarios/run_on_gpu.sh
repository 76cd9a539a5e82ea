#!/usr/bin/env bash
# The GPU measurements of docs/ (benchmarks, spatula, seta, accuracy), one stage per call, on a
# machine without network where Warp was installed into /tmp/site from a carried wheel
# (docs/benchmarks.md says how). Results stay in /tmp/results between stages and are copied to $OUT.
#   bash scenarios/run_on_gpu.sh bench|spatula|seta|accuracy|quick
# quick: what fits one short call (the CPU/GPU agreement and the 336-node throughput, then the
# spatula pull-off with the fast preset's mesh by relaxation alone), each part time-bounded.
set -euo pipefail
stage=${1:?stage: bench, spatula, seta, accuracy or quick}
out=${OUT:-/tmp/gpu-out}
keep=/tmp/results
export PYTHONPATH=/tmp/site PYTHONUNBUFFERED=1
[ -d /tmp/site/warpgecko ] || python3 -m pip install -q --no-index --no-deps --no-build-isolation --target /tmp/site .
mkdir -p "$keep" "$out"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
case $stage in
  bench)
    python3 scenarios/bench_relaxation.py --out "$keep/bench" --device cuda --compare-cpu --max-solve-s 120 ;;
  spatula)
    python3 scenarios/spatula_pulloff.py --out "$keep/spatula" --device cuda --quiet
    python3 scenarios/spatula_pulloff.py --out "$keep/spatula_consistent" --adhesion consistent --device cuda --quiet ;;
  seta)
    python3 scenarios/seta_pulloff.py --out "$keep/seta" --spatula "$keep/spatula" --device cuda --quiet
    python3 scenarios/seta_pulloff.py --soft --out "$keep/seta_soft" --spatula "$keep/spatula" --device cuda --quiet ;;
  quick)  # each part bounded, so that a short lease still returns the first one
    timeout 170 python3 scenarios/bench_relaxation.py --out "$keep/quick_bench" --device cuda --nodes 336 \
      --methods viscous --compare-cpu --max-solve-s 8 --no-pyelastica || echo "bench: rc $?"
    timeout 150 python3 scenarios/spatula_pulloff.py --out "$keep/quick_spatula" --accuracy fast --solver relax \
      --device cuda --quiet || echo "spatula: rc $?" ;;
  accuracy)
    python3 scenarios/accuracy_vs_time.py --out "$keep/accuracy" --device cuda --quiet ;;
  *) echo "unknown stage $stage" >&2; exit 2 ;;
esac
cp -r "$keep/$stage"* "$out/"
