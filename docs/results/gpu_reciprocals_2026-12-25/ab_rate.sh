#!/usr/bin/env bash
# Session script, kept with its results: one tree's per-kernel CUDA times of a relaxation iteration and
# its rate on a batch of B spatulas by relaxation alone (the `fast` preset, the bench's variants), on a
# device machine where Warp was unpacked into /tmp/site.
#   bash docs/results/gpu_reciprocals_2026-12-25/ab_rate.sh NAME TREE B RATE_S
# TREE: a source tree to install into /tmp/site_NAME (the working tree: .); results in $OUT/NAME.
set -uo pipefail
name=$1 tree=$2 B=$3 limit=$4
here=docs/results
python3 -m pip install -q --no-index --no-deps --target /tmp/site .whl/extra/*.whl 2>/dev/null
python3 -m pip install -q --no-index --no-deps --no-build-isolation --target "/tmp/site_$name" "$tree" || exit 3
export PYTHONPATH="/tmp/site_$name:/tmp/site" PYTHONUNBUFFERED=1
mkdir -p "$OUT/$name"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader | tee "$OUT/$name/gpu.txt"
python3 -c "import warpgecko; print(warpgecko.__file__)"
t0=$SECONDS
timeout 150 python3 $here/gpu_relax_batch_2026-12-25_b1024/profile_b1024.py "$OUT/$name" cuda "$B" 1 2>&1 | grep -v '^Module'
echo "profile: $((SECONDS - t0)) s"
t0=$SECONDS
timeout $((limit + 90)) python3 $here/gpu_relax_batch_2026-12-24_late/relax_batch_rate.py "$OUT/$name" cuda "$B:$limit" 2>&1 | grep -v '^Module'
echo "rate: $((SECONDS - t0)) s"
