#!/usr/bin/env bash
# Runs per second of the REMUS autopilot study (studies/remus_autopilot.toml, 2000 runs of
# 60 s at 10 ms) with `fsmc sweep` on 1 and 2 threads and with the Dask driver on a
# LocalCluster of 2 worker processes (python/fsmc_dask_sweep.py). A benchmark, not a test:
# the ratios of one run of this script on one machine (docs/sweeps.md has the numbers).
#
#   cargo build --release && target/release/fsmc export && bash benches/sweep_throughput.sh
#
# Needs the test venv (.venv with dask[distributed], made by tests/run.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
fsmc=target/release/fsmc
study=${1:-studies/remus_autopilot.toml}
python=.venv/bin/python
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
runs=$("$fsmc" sweep "$study" --count)

seconds() {
  local start end
  start=$(date +%s.%N)
  "$@" >/dev/null
  end=$(date +%s.%N)
  echo "$end - $start" | bc -l
}
report() {
  printf '%-28s %8.2f s  %8.1f runs/s\n' "$1" "$2" "$(echo "$runs / $2" | bc -l)"
}

echo "$study: $runs runs on $(nproc) cores"
t1=$(seconds "$fsmc" sweep "$study" --out "$work/t1" --threads 1 --no-progress)
report "fsmc sweep, 1 thread" "$t1"
t2=$(seconds "$fsmc" sweep "$study" --out "$work/t2" --threads 2 --no-progress)
report "fsmc sweep, 2 threads" "$t2"
td=$(seconds "$python" python/fsmc_dask_sweep.py "$study" --out "$work/dask" --workers 2)
report "Dask, 2 worker processes" "$td"
cmp "$work/t1/table.csv" "$work/t2/table.csv"
cmp "$work/t1/table.csv" "$work/dask/table.csv"
echo "the three tables are identical"
printf 'speed-up: 2 threads %.2fx, 2 Dask workers %.2fx (against 1 thread)\n' \
  "$(echo "$t1 / $t2" | bc -l)" "$(echo "$t1 / $td" | bc -l)"
