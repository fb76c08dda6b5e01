#!/usr/bin/env bash
# Builds and runs the C programs of tests/c under valgrind (0 errors, 0 bytes definitely lost).
# Needs: target/release/libfsmc.so and target/release/fsmc (cargo build --release), the FMUs
# in target/fmu (cargo run --release -- export), cc, valgrind, unzip. Called by tests/run.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
target="${CARGO_TARGET_DIR:-$root/target}"
lib="$target/release"
fmu="$root/target/fmu"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

CFLAGS=(-std=c99 -Wall -Wextra -Werror -pedantic -O2 -g -I "$root/include")
VALGRIND=(valgrind -q --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite)
passed=0
failed=0
check() { # name command...
  local name=$1
  shift
  if "$@"; then
    echo "ok: $name"
    passed=$((passed + 1))
  else
    echo "FAILED: $name"
    failed=$((failed + 1))
  fi
}

# The reference trajectory: the project's master co-simulating the two FMUs.
"$lib/fsmc" cosim "$fmu/FSMC.fmu" "$fmu/Plant.fmu" --stop 10 --step 0.001 \
  --out "$work/master.csv" --no-plot >/dev/null
for id in FSMC Plant FSMC_Heading RemusSteering; do
  unzip -q "$fmu/$id.fmu" -d "$work/$id"
done

link=(-L "$lib" -lfsmc -Wl,-rpath,"$lib" -lm)
cc "${CFLAGS[@]}" tests/c/closed_loop.c -o "$work/closed_loop" "${link[@]}"
cc "${CFLAGS[@]}" tests/c/readme_example.c -o "$work/readme_example" "${link[@]}"
cc "${CFLAGS[@]}" tests/c/fmi_host.c -o "$work/fmi_host" -ldl -lm
cc "${CFLAGS[@]}" tests/c/strict_host.c -o "$work/strict_host" -ldl -lm
cc "${CFLAGS[@]}" tests/c/panic_host.c -o "$work/panic_host" -ldl
cc "${CFLAGS[@]}" tests/c/state_host.c -o "$work/state_host" -ldl -lm
cc "${CFLAGS[@]}" tests/c/fmi3_host.c -o "$work/fmi3_host" -ldl -lm
for id in FSMC Plant; do
  unzip -q "$fmu/fmi3/scalar/$id.fmu" -d "$work/$id-fmi3"
done
# The flags README and docs/use-from-c.md name (cc -std=c99 -Wall -Wextra -Werror, without
# -pedantic), too.
cc -std=c99 -Wall -Wextra -Werror -I include -fsyntax-only tests/c/closed_loop.c tests/c/fmi_host.c \
  tests/c/strict_host.c tests/c/panic_host.c tests/c/state_host.c tests/c/fmi3_host.c

check "closed_loop (direct API, exact C plant, = master: x to 1e-11, the law to 1e-10) under valgrind" \
  "${VALGRIND[@]}" "$work/closed_loop" "$work/master.csv" "$work/Plant"
check "fmi_host (dlopen FSMC.so + Plant.so, = master to 1e-12) under valgrind" \
  "${VALGRIND[@]}" "$work/fmi_host" "$work/FSMC" "$work/Plant" "$work/master.csv"
check "fmi3_host (dlopen the FMI 3.0 FSMC.so + Plant.so, fmi3* only, = master to 1e-12) under valgrind" \
  "${VALGRIND[@]}" "$work/fmi3_host" "$work/FSMC-fmi3" "$work/Plant-fmi3" "$work/master.csv"
check "readme_example under valgrind" "${VALGRIND[@]}" "$work/readme_example"
# fmusim-like: stops on any status but fmi2OK, no stop time, fmi2Terminate at the end; every
# step 0.1 ms to 0.1 s, jittered, accumulated and variable (about 6 s and 16 s under valgrind).
check "strict_host paper (FSMC + Plant, seven step sizes and three grids) under valgrind" \
  "${VALGRIND[@]}" "$work/strict_host" paper "$work/FSMC" "$work/Plant"
check "strict_host heading (FSMC_Heading + RemusSteering) under valgrind" \
  "${VALGRIND[@]}" "$work/strict_host" heading "$work/FSMC_Heading" "$work/RemusSteering"
check "panic_host: the shipped binary has no panic probe, under valgrind" \
  "${VALGRIND[@]}" "$work/panic_host" "$work/FSMC" shipped
# The same binary on both sides here; tests/cross/run.sh passes states between platforms.
mkdir -p "$work/state"
check "state_host save (FMU states at t = 5 s) under valgrind" \
  "${VALGRIND[@]}" "$work/state_host" save "$work/FSMC" "$work/Plant" "$work/state"
check "state_host load: the restored FMUs continue bit-identically, under valgrind" \
  "${VALGRIND[@]}" "$work/state_host" load "$work/FSMC" "$work/Plant" "$work/state" 0

echo "C: $passed passed, $failed failed"
[ "$failed" = 0 ]
