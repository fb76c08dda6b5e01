#!/usr/bin/env bash
# The warm-start speed-up: studies/remus_warm.toml (a 20 s trim shared by every run, then 20 s
# after a set-point step) run with [warm_start] (the trim once, each run from its serialized
# FMU states) and cold (the same file without [warm_start]: every run from t = 0, its set
# point applied from the start; the same number of runs and steps per run after the trim, so
# the same work but the trim). 1 thread and 2 threads each; the warm table also through the
# Dask driver (2 workers), which must equal the local one. A benchmark, not a test: the
# ratios of one run of this script (docs/sweeps.md has the numbers).
#
#   cargo build --release && target/release/fsmc export && bash benches/sweep_warm_start.sh [samples]
set -euo pipefail
cd "$(dirname "$0")/.."
fsmc=target/release/fsmc
samples=${1:-1000}
python=.venv/bin/python
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed -e "s|\"../target/fmu/|\"$PWD/target/fmu/|" -e "s/^samples = .*/samples = $samples/" \
  studies/remus_warm.toml >"$work/warm.toml"
# Cold: the [warm_start] table and its line removed.
sed -e '/^\[warm_start\]/,/^until/d' "$work/warm.toml" >"$work/cold.toml"
grep -q "^\[warm_start\]\|^until" "$work/cold.toml" && { echo "cold study still warm" >&2; exit 1; }

seconds() {
  local start end
  start=$(date +%s.%N)
  "$@" >/dev/null
  end=$(date +%s.%N)
  echo "$end - $start" | bc -l
}
report() {
  printf '%-30s %8.2f s  %8.1f runs/s\n' "$1" "$2" "$(echo "$samples / $2" | bc -l)"
}

echo "studies/remus_warm.toml: $samples runs of 40 s at 10 ms (warm: from 20 s) on $(nproc) cores"
c1=$(seconds "$fsmc" sweep "$work/cold.toml" --out "$work/c1" --threads 1 --no-progress)
report "cold, 1 thread" "$c1"
w1=$(seconds "$fsmc" sweep "$work/warm.toml" --out "$work/w1" --threads 1 --no-progress)
report "warm start, 1 thread" "$w1"
c2=$(seconds "$fsmc" sweep "$work/cold.toml" --out "$work/c2" --threads 2 --no-progress)
report "cold, 2 threads" "$c2"
w2=$(seconds "$fsmc" sweep "$work/warm.toml" --out "$work/w2" --threads 2 --no-progress)
report "warm start, 2 threads" "$w2"
cmp "$work/w1/table.csv" "$work/w2/table.csv"
if [ -x "$python" ]; then
  wd=$(seconds "$python" python/fsmc_dask_sweep.py "$work/warm.toml" --out "$work/wd" --workers 2)
  report "warm start, 2 Dask workers" "$wd"
  cmp "$work/w1/table.csv" "$work/wd/table.csv"
  echo "the warm tables of 1 thread, 2 threads and Dask are identical"
else
  echo "no $python: Dask not measured (tests/run.sh makes the venv)"
fi
printf 'warm-start speed-up: %.2fx on 1 thread, %.2fx on 2 threads\n' \
  "$(echo "$c1 / $w1" | bc -l)" "$(echo "$c2 / $w2" | bc -l)"
