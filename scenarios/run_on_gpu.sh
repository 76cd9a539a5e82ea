#!/usr/bin/env bash
# The GPU measurements of docs/benchmarks.md, one stage per device call, on a machine without
# network where Warp was unpacked into /tmp/site from the carried wheel (../shared/device/
# prepare-warp-wheel.sh) and tqdm's wheel travels in .whl/extra/. Every part is time-bounded; results
# accumulate in /tmp/results and are packed into $OUT/results.tgz after each part, so that a call
# cut short still returns what it finished.
#   bash scenarios/run_on_gpu.sh mini|agree|core|bench|spatula|seta|batch [SIZES [SOLVER [SINGLES]]]|accuracy
# mini:    the CPU/GPU agreement of the cantilever and the tree, the 336- and 2000-node throughput
# agree:   CPU/GPU agreement (cantilever, tree, the fast spatula curve, the stiff seta at 2 elements
#          per branch; CPU runs in the background), then the relaxation throughput with kernel times
# core:    what one 10-minute call after the wheel answers: agreement and throughput with kernel times,
#          the default spatula (Newton route) and the stiff seta (5 elements per branch) on the GPU
# bench:   the full relaxation benchmark (336 and 2000 nodes, batch 1 and 1024, three methods)
# spatula: the spatula curve on the GPU, relaxation alone and the Newton route, fast and default
# seta:    the stiff and the soft seta on the GPU (tip law from docs/results/spatula_paper_300)
# batch:   the batched spatula pull-off (bench_spatula_batch.py), B = SIZES (default 4,16: B = 64 outlasts a call
#          on an H100), fast preset, against the first SINGLES variants run alone; SOLVER: the preset's Newton
#          route (newton, the default) or relaxation alone (relax); SINGLES: how many variants also run
#          alone (default 4; one relaxation-alone variant takes minutes)
# accuracy: the accuracy sweep's reference, float32 and the three presets on the GPU
set -uo pipefail
stage=${1:?stage: mini, agree, core, bench, spatula, seta, batch or accuracy}
sizes=${2:-4,16}
solver=${3:-newton}
singles=${4:-4}
out=${OUT:-/tmp/gpu-out}
keep=/tmp/results
export PYTHONPATH=/tmp/site PYTHONUNBUFFERED=1
python3 -m pip install -q --upgrade --no-index --no-deps --target /tmp/site .whl/extra/*.whl 2>/dev/null
python3 -m pip install -q --upgrade --no-index --no-deps --no-build-isolation --target /tmp/site . || exit 3
mkdir -p "$keep" "$out"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader | tee "$keep/gpu.txt"
pack() { tar czf "$out/r$BASHPID.tgz" -C "$keep" . 2>/dev/null; mv -f "$out/r$BASHPID.tgz" "$out/results.tgz"; }
part() {  # part SECONDS NAME COMMAND...: run bounded, log to $keep/NAME.log, pack
  local limit=$1 name=$2; shift 2
  local t0=$SECONDS
  timeout "$limit" "$@" > "$keep/$name.log" 2>&1
  local rc=$?
  echo "$name: rc $rc, $((SECONDS - t0)) s" | tee -a "$keep/parts.txt"
  tail -n 12 "$keep/$name.log"
  pack
}
spatula_law=docs/results/spatula_paper_300
case $stage in
  agree)
    part 380 spatula_fast_cpu python3 scenarios/spatula_pulloff.py --out "$keep/spatula_fast_cpu" --accuracy fast \
      --device cpu --quiet &
    part 380 seta2_cpu python3 scenarios/seta_pulloff.py --out "$keep/seta2_cpu" --spatula $spatula_law \
      --n-per-branch 2 --device cpu --quiet &
    part 150 bench_agree python3 scenarios/bench_relaxation.py --out "$keep/bench_agree" --device cuda \
      --nodes 336,2000 --methods viscous --compare-cpu --max-solve-s 10 --no-pyelastica
    part 100 spatula_fast_gpu python3 scenarios/spatula_pulloff.py --out "$keep/spatula_fast_gpu" --accuracy fast \
      --device cuda --quiet
    part 130 seta2_gpu python3 scenarios/seta_pulloff.py --out "$keep/seta2_gpu" --spatula $spatula_law \
      --n-per-branch 2 --device cuda --quiet
    wait
    for s in spatula:spatula_fast seta:seta2; do
      python3 scenarios/compare_runs.py "$keep/${s#*:}_cpu" "$keep/${s#*:}_gpu" --name "${s%%:*}_pulloff" \
        --out "$keep/${s#*:}_cpu_vs_gpu.json" | tail -n 4
    done
    pack ;;
  mini)  # what a lease of a few minutes answers: the CPU/GPU agreement and the throughput
    part 170 bench_mini python3 scenarios/bench_relaxation.py --out "$keep/bench_mini" --device cuda \
      --nodes 336,2000 --methods viscous --compare-cpu --max-solve-s 5 --no-pyelastica ;;
  core)  # the spatula before the seta: Newton's device placement has not run on CUDA yet
    part 150 bench_agree python3 scenarios/bench_relaxation.py --out "$keep/bench_agree" --device cuda \
      --nodes 336,2000 --methods viscous --compare-cpu --max-solve-s 10 --no-pyelastica
    part 190 spatula_default_gpu python3 scenarios/spatula_pulloff.py --out "$keep/spatula_default_gpu" \
      --device cuda --quiet
    part 190 seta_stiff_gpu python3 scenarios/seta_pulloff.py --out "$keep/seta_stiff_gpu" --spatula $spatula_law \
      --device cuda --quiet ;;
  bench)
    part 560 bench python3 scenarios/bench_relaxation.py --out "$keep/bench" --device cuda --max-solve-s 60 \
      --no-pyelastica ;;
  spatula)
    part 150 spatula_fast_relax_gpu python3 scenarios/spatula_pulloff.py --out "$keep/spatula_fast_relax_gpu" \
      --accuracy fast --solver relax --device cuda --quiet
    part 200 spatula_default_gpu python3 scenarios/spatula_pulloff.py --out "$keep/spatula_default_gpu" \
      --device cuda --quiet
    part 220 spatula_default_relax_gpu python3 scenarios/spatula_pulloff.py --out "$keep/spatula_default_relax_gpu" \
      --solver relax --device cuda --quiet ;;
  seta)
    part 200 seta_stiff_gpu python3 scenarios/seta_pulloff.py --out "$keep/seta_stiff_gpu" --spatula $spatula_law \
      --device cuda --quiet
    part 360 seta_soft_gpu python3 scenarios/seta_pulloff.py --soft --out "$keep/seta_soft_gpu" \
      --spatula $spatula_law --device cuda --quiet ;;
  batch)
    part 560 bench_batch_gpu python3 scenarios/bench_spatula_batch.py --out "$keep/bench_batch_gpu" --sizes "$sizes" \
      --solver "$solver" --singles "$singles" --device cuda --quiet ;;
  accuracy)  # the README's preset rows and float32 (the whole sweep's relaxation-alone families outlast a call)
    part 560 accuracy python3 scenarios/accuracy_vs_time.py --out "$keep/accuracy" --device cuda \
      --families float32,preset --quiet ;;
  *) echo "unknown stage $stage" >&2; exit 2 ;;
esac
