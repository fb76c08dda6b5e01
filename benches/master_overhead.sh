#!/usr/bin/env bash
# The master's own share of the paper's closed loop (10 s at 1 ms, FSMC.fmu + Plant.fmu in
# run_jacobi), in instructions under callgrind: the loop's instructions per step, the
# instructions inside the FMUs' fmi2GetReal, fmi2SetReal and fmi2DoStep (inclusive, both
# FMUs), and the rest, which is the master's work: input transfer, recording, bookkeeping.
# One and two loops are run and subtracted, so loading and instantiating cancel. Usage:
#   bash benches/master_overhead.sh
set -euo pipefail
cd "$(dirname "$0")/.."
for tool in valgrind callgrind_annotate bc; do
  command -v "$tool" >/dev/null || { echo "master_overhead.sh: $tool is not installed" >&2; exit 1; }
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if ! cargo bench --no-run --bench instructions >"$work/build.log" 2>&1; then
  echo "master_overhead.sh: building benches/instructions.rs failed:" >&2
  cat "$work/build.log" >&2
  exit 1
fi
bin=$(sed -n 's/^ *Executable .*(\(.*\))$/\1/p' "$work/build.log" | tail -n 1)
[[ -n $bin && -x $bin ]] || { echo "master_overhead.sh: no bench executable in cargo's output" >&2; exit 1; }

# total instructions and the inclusive instructions of each fmi2 call of one run of R loops
run() {
  local r=$1 out="$work/cg.$1" log="$work/log.$1" status=0
  valgrind --tool=callgrind --callgrind-out-file="$out" "$bin" master "$r" >"$log" 2>&1 || status=$?
  if ((status != 0)); then
    echo "master_overhead.sh: the master case ($r loops) failed with exit status $status:" >&2
    tail -n 20 "$log" >&2
    return 1
  fi
  total=$(sed -n 's/.*Collected : *\([0-9][0-9]*\).*/\1/p' "$log")
  # Inclusive cost of every function named fmi2GetReal/fmi2SetReal/fmi2DoStep (in the FMUs'
  # libraries: the master calls them through dlopen'ed pointers), summed per name.
  callgrind_annotate --inclusive=yes --threshold=100 "$out" 2>/dev/null |
    awk -v total="$total" '
      { line = $0; gsub(",", "", $1) }
      line ~ /:fmi2(GetReal|SetReal|DoStep) / || line ~ /:fmi2(GetReal|SetReal|DoStep)$/ {
        match(line, /fmi2(GetReal|SetReal|DoStep)/); f = substr(line, RSTART, RLENGTH); sum[f] += $1 }
      END { printf "%s %d %d %d\n", total, sum["fmi2GetReal"], sum["fmi2SetReal"], sum["fmi2DoStep"] }'
}
read -r t1 g1 s1 d1 < <(run 1)
read -r t2 g2 s2 d2 < <(run 2)
steps=10000
per() { echo "($2 - $1) / $steps" | bc -l; }
total=$(per "$t1" "$t2") get=$(per "$g1" "$g2") set=$(per "$s1" "$s2") step=$(per "$d1" "$d2")
fmus=$(echo "$get + $set + $step" | bc -l)
master=$(echo "$total - $fmus" | bc -l)
printf 'per closed-loop step (instructions):\n'
printf '  total              %8.1f\n' "$total"
printf '  fmi2GetReal        %8.1f\n' "$get"
printf '  fmi2SetReal        %8.1f\n' "$set"
printf '  fmi2DoStep         %8.1f\n' "$step"
printf '  the master itself  %8.1f  (%.1f %% of the total)\n' "$master" "$(echo "100 * $master / $total" | bc -l)"
