#!/usr/bin/env bash
# Instructions per iteration of each case of benches/instructions.rs under callgrind:
# (Ir(2N) - Ir(N)) / N, so setup (export, dlopen, instantiate) cancels. Usage:
#   benches/callgrind.sh [N]        (default N = 20000)
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-20000}
target=${CARGO_TARGET_DIR:-target}
cargo bench --no-run --bench instructions 2>/dev/null
bin=$(ls -t "$target"/release/deps/instructions-* | grep -v '\.d$' | head -1)
ir() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 | sed -n 's/.*Collected : *\([0-9]*\).*/\1/p'; }
printf '%-12s %14s\n' case "Ir/iteration"
for case in law2 law6 abi2 plant_abi plant_bare; do
  a=$(ir "$case" "$n"); b=$(ir "$case" $((2 * n)))
  printf '%-12s %14.1f\n' "$case" "$(echo "($b - $a) / $n" | bc -l)"
done
# One closed loop is 10 000 steps: 1 and 2 runs, per step.
a=$(ir master 1); b=$(ir master 2)
printf '%-12s %14.1f\n' "master/step" "$(echo "($b - $a) / 10000" | bc -l)"
