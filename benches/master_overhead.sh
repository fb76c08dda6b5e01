#!/usr/bin/env bash
# The master's own share of the paper's closed loop (10 s at 1 ms, FSMC.fmu + Plant.fmu in
# run_jacobi), in instructions under callgrind: the loop's instructions per step, the
# instructions inside the FMUs' fmi2GetReal, fmi2SetReal and fmi2DoStep (callgrind's
# --toggle-collect: only what runs inside those calls, both FMUs, callees included), inside
# the calls made once per run (fmi2Instantiate ... fmi2FreeInstance: the FSMC FMU reads its
# design file there), and the rest, which is the master's work: input transfer, recording,
# bookkeeping. One and two runs are made in one process and subtracted, so loading the FMUs
# (unzip, dlopen) cancels; instantiating does not (every run instantiates afresh), so the
# once-per-run calls are shown on a line of their own, spread over the run's 10 000 steps.
# The master's share is printed both ways: without the FMUs' once-per-run calls (they are the
# FMUs' work) and, the wider measure, with them. Usage:
#   bash benches/master_overhead.sh
set -euo pipefail
# A failed measurement inside $(...) must stop the script, not print zeros.
shopt -s inherit_errexit
cd "$(dirname "$0")/.."
for tool in valgrind bc; do
  command -v "$tool" >/dev/null || { echo "master_overhead.sh: $tool is not installed" >&2; exit 1; }
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The FMUs' binary too: the bench exports FMUs whose GUIDs come from the CLI built with it.
if ! { cargo build --release --quiet -p fsmc-fmu -p fsmc && cargo bench --no-run --bench instructions; } >"$work/build.log" 2>&1; then
  echo "master_overhead.sh: building benches/instructions.rs failed:" >&2
  cat "$work/build.log" >&2
  exit 1
fi
bin=$(sed -n 's/^ *Executable .*(\(.*\))$/\1/p' "$work/build.log" | tail -n 1)
[[ -n $bin && -x $bin ]] || { echo "master_overhead.sh: no bench executable in cargo's output" >&2; exit 1; }

# Instructions of one run of R loops: all of them, or (with --toggle-collect) only those
# inside the named FMI functions, callees included.
ir() {
  local r=$1 log="$work/log" status=0 count
  shift
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" "$bin" master "$r" >"$log" 2>&1 || status=$?
  if ((status != 0)); then
    echo "master_overhead.sh: the master case ($r loops) failed with exit status $status:" >&2
    tail -n 20 "$log" >&2
    return 1
  fi
  count=$(sed -n 's/.*Collected : *\([0-9][0-9]*\).*/\1/p' "$log")
  [[ $count =~ ^[0-9]+$ ]] || { echo "master_overhead.sh: no 'Collected' line" >&2; return 1; }
  echo "$count"
}
steps=10000
# Instructions per step: two loops minus one, over the steps of one loop.
per() {
  local one two
  one=$(ir 1 "$@")
  two=$(ir 2 "$@")
  echo "($two - $one) / $steps" | bc -l
}
total=$(per)
get=$(per --toggle-collect=fmi2GetReal)
set=$(per --toggle-collect=fmi2SetReal)
step=$(per --toggle-collect=fmi2DoStep)
# The calls of one run outside the loop; none of them calls another, so one run can
# toggle them all.
per_run=(fmi2Instantiate fmi2SetupExperiment fmi2EnterInitializationMode
  fmi2ExitInitializationMode fmi2Terminate fmi2FreeInstance)
toggles=()
for function in "${per_run[@]}"; do toggles+=("--toggle-collect=$function"); done
setup=$(per "${toggles[@]}")
fmus=$(echo "$get + $set + $step" | bc -l)
master=$(echo "$total - $fmus - $setup" | bc -l)
with_setup=$(echo "$master + $setup" | bc -l)
printf 'per closed-loop step (instructions):\n'
printf '  total              %8.1f\n' "$total"
printf '  in fmi2GetReal     %8.1f\n' "$get"
printf '  in fmi2SetReal     %8.1f\n' "$set"
printf '  in fmi2DoStep      %8.1f\n' "$step"
printf '  in the once-per-run FMI calls %8.1f  (fmi2Instantiate ... fmi2FreeInstance, over 10 000 steps)\n' "$setup"
printf '  the master itself  %8.1f  (%.1f %% of the total)\n' "$master" "$(echo "100 * $master / $total" | bc -l)"
printf '  the master with the once-per-run calls %8.1f  (%.1f %%)\n' "$with_setup" "$(echo "100 * $with_setup / $total" | bc -l)"
