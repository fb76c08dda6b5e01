#!/usr/bin/env bash
# Instructions per step against the order n (2, 6, 20, 50) under callgrind, for the cases of
# benches/instructions.rs: law:N (Fsmc::step), fmu:N (the FSMC FMU's sample), plant:N (the
# exact LinearPlant::advance), plant_rk4:N (the RK4 step it replaced), plant_fmu:N (the Plant
# FMU's set u + fmi2DoStep + get x, d), master:N (the closed loop, per step). Each is
# (Ir(2M) - Ir(M)) / M, so setup cancels. Usage:
#   bash benches/cost_curves.sh [M]     (default M = 2000; the master runs 1 and 2 loops)
# Prints a table and writes target/cost-curves/instructions.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
m=${1:-2000}
if ! [[ $m =~ ^[1-9][0-9]*$ ]]; then
  echo "cost_curves.sh: M must be a positive integer, got '$m'" >&2
  exit 2
fi
for tool in valgrind bc; do
  command -v "$tool" >/dev/null || { echo "cost_curves.sh: $tool is not installed" >&2; exit 1; }
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if ! cargo bench --no-run --bench instructions >"$work/build.log" 2>&1; then
  echo "cost_curves.sh: building benches/instructions.rs failed:" >&2
  cat "$work/build.log" >&2
  exit 1
fi
bin=$(sed -n 's/^ *Executable .*(\(.*\))$/\1/p' "$work/build.log" | tail -n 1)
[[ -n $bin && -x $bin ]] || { echo "cost_curves.sh: no bench executable in cargo's output" >&2; exit 1; }

ir() {
  local log="$work/run.log" status=0 count
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" >"$log" 2>&1 || status=$?
  if ((status != 0)); then
    echo "cost_curves.sh: case $1 (M = $2) failed with exit status $status:" >&2
    tail -n 20 "$log" >&2
    return 1
  fi
  count=$(sed -n 's/.*Collected : *\([0-9][0-9]*\).*/\1/p' "$log")
  [[ $count =~ ^[0-9]+$ ]] || { echo "cost_curves.sh: case $1: no 'Collected' line" >&2; return 1; }
  echo "$count"
}

mkdir -p target/cost-curves
csv=target/cost-curves/instructions.csv
echo "case,n,instructions_per_step" >"$csv"
printf '%-12s %4s %14s\n' case n "Ir/step"
for n in 2 6 20 50; do
  for case in law fmu plant plant_rk4 plant_fmu; do
    a=$(ir "$case:$n" "$m") || exit 1
    b=$(ir "$case:$n" $((2 * m))) || exit 1
    v=$(echo "($b - $a) / $m" | bc -l)
    printf '%-12s %4d %14.1f\n' "$case" "$n" "$v"
    printf '%s,%d,%.1f\n' "$case" "$n" "$v" >>"$csv"
  done
  a=$(ir "master:$n" 1) || exit 1
  b=$(ir "master:$n" 2) || exit 1
  v=$(echo "($b - $a) / 10000" | bc -l)
  printf '%-12s %4d %14.1f\n' master "$n" "$v"
  printf '%s,%d,%.1f\n' master "$n" "$v" >>"$csv"
done
echo "wrote $csv"
