#!/usr/bin/env bash
# Instructions per sample under callgrind, deterministic (independent of the machine's load):
#   bash callgrind.sh RUST_FSMC_DIR C_FSMC_DIR [PLANT_DIR] [N] [--varying]
# (run.sh calls it with the FMUs it exports and builds; BENCH_HOST names the host binary)
# For each FMU: (Ir(2N) - Ir(N)) / N of `bench_host count DIR N`, so setup (dlopen, XML,
# instantiate, initialize) cancels; then the inclusive cost of fmi2SetReal, fmi2DoStep and
# fmi2GetReal per call (callgrind_annotate of the 2N run, divided by 2N).
# Needs valgrind (callgrind_annotate comes with it) and bc. Default N = 20000.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
rust=$1 c=$2 plant=${3:-} n=${4:-20000} varying=${5:-}
for tool in valgrind callgrind_annotate bc; do
  command -v "$tool" >/dev/null || { echo "callgrind.sh: $tool is not installed" >&2; exit 1; }
done
if ! [[ $n =~ ^[1-9][0-9]*$ ]]; then echo "callgrind.sh: N must be a positive integer, got '$n'" >&2; exit 2; fi
bin=${BENCH_HOST:-$here/build/bench_host}
[[ -x $bin ]] || bash "$here/build_host.sh" "$(dirname "$bin")" >/dev/null
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

ir() { # DIR ITERATIONS OUT -> total instructions
  local log="$work/log" status=0
  valgrind --tool=callgrind --callgrind-out-file="$3" "$bin" count "$1" "$2" $varying >"$log" 2>&1 || status=$?
  if ((status != 0)); then
    echo "callgrind.sh: bench_host count $1 $2 failed ($status):" >&2; tail -n 20 "$log" >&2; return 1
  fi
  sed -n 's/.*Collected : *\([0-9][0-9]*\).*/\1/p' "$log"
}

printf '%-12s %12s   %s\n' FMU "Ir/sample" "inclusive Ir per call"
for pair in "FSMC.fmu:$rust" "FSMC_C.fmu:$c" ${plant:+"Plant.fmu:$plant"}; do
  name=${pair%%:*} dir=${pair#*:}
  a=$(ir "$dir" "$n" "$work/a.out") || exit 1
  b=$(ir "$dir" $((2 * n)) "$work/b.out") || exit 1
  calls=$(callgrind_annotate --inclusive=yes --threshold=100 "$work/b.out" 2>/dev/null |
    awk -v n=$((2 * n)) '/fmi2SetReal|fmi2DoStep|fmi2GetReal/ {
        gsub(",", "", $1); fn = $0; sub(/.*(fmi2SetReal|fmi2DoStep|fmi2GetReal).*/, "", fn);
        match($0, /fmi2(SetReal|DoStep|GetReal)/); f = substr($0, RSTART, RLENGTH);
        if (!(f in seen)) { seen[f] = 1; printf "%s %.1f  ", f, $1 / n } }')
  printf '%-12s %12.1f   %s\n' "$name" "$(echo "($b - $a) / $n" | bc -l)" "$calls"
done
