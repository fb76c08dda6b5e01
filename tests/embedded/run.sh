#!/usr/bin/env bash
# The Cortex-M test: builds the fsmc_* static library for thumbv7em-none-eabihf (build-lib.sh),
# links it into C firmware for QEMU's mps2-an386 (a Cortex-M4F board), runs the firmware under
# QEMU with -icount shift=0 (one instruction = 1 ns of virtual time) and checks it against the
# same C program on linux64 with target/release/libfsmc.so:
#   - the paper's closed loop (closed_loop_fw.c, plant integrated as in tests/c/closed_loop.c):
#     u every 500 samples and the final x equal linux64's to 1e-12, with the library first on
#     the link line and with the C libraries first (newlib's libm, libgcc's soft-float);
#   - bad designs: the same status codes and messages as on linux64;
#   - a panic inside the library (a test build, feature fault-probe) is recorded, the firmware's
#     hook resets the board, the record survives the reset; a hook that returns ends in a
#     HardFault;
#   - SysTick counts one tick per 40 instructions (the clock of the per-sample figure);
#   - no panic call site in the project's own code of the linked firmware.
# Prints the figures docs/embedded.md quotes: instructions per sample, stack, RAM per
# controller, flash by origin. Installs what it needs (setup.sh). Output in
# $CARGO_TARGET_DIR/embedded-test (default target/embedded-test).
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
here=$root/tests/embedded
target=${CARGO_TARGET_DIR:-$root/target}
o=$target/embedded-test
mkdir -p "$o"
start=$SECONDS

bash "$here/test_needs.sh" | tail -1
bash "$here/setup.sh"

t=$SECONDS
lib_dir=$target/thumbv7em-none-eabihf/embedded
bash "$here/build-lib.sh" -q
lib=$lib_dir/libfsmc_capi.a
# The test build with fsmc_fault_probe, in a target directory of its own (so that neither
# build invalidates the other).
CARGO_TARGET_DIR=$target/embedded-probe bash "$here/build-lib.sh" -q --features fault-probe
probe_lib=$target/embedded-probe/thumbv7em-none-eabihf/embedded/libfsmc_capi.a
echo "build: the Cortex-M library ($((SECONDS - t)) s): $lib"
t=$SECONDS
cargo build --release -q -p fsmc-fmu
host_lib=$target/release
echo "build: the linux64 library ($((SECONDS - t)) s): $host_lib/libfsmc.so"

t=$SECONDS
ARM_CFLAGS=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2 -g -std=c99
  -Wall -Wextra -Werror -ffunction-sections -fdata-sections -DFSMC_EMBEDDED
  -I"$here" -I"$root/tests/c" -I"$root/include")
ARM_LDFLAGS=(-nostartfiles -T "$here/mps2_an386.ld" -Wl,--gc-sections -Wl,-z,noexecstack)
fw() { # name library sources-and-flags...
  local name=$1 library=$2
  shift 2
  arm-none-eabi-gcc "${ARM_CFLAGS[@]}" "${ARM_LDFLAGS[@]}" -Wl,-Map="$o/$name.map" \
    "$here/startup.c" "$here/semihost.c" "$@" "$library" -lm -o "$o/$name.elf"
}
# The library's archive carries compiler_builtins, which defines (weak) the soft-float
# routines, memcpy/memset and C maths (sin, ...): with the library first on the link line the
# firmware's own C gets those too; with `-lm -lc -lgcc` first it gets newlib's libm, and the
# whole image libgcc's soft-float (docs/embedded.md).
fw closed_loop "$lib" "$here/closed_loop_fw.c" "$here/fault_hook_exit.c"
fw closed_loop_clibs "$lib" "$here/closed_loop_fw.c" "$here/fault_hook_exit.c" -lm -lc -lgcc
fw fault "$probe_lib" "$here/fault_fw.c"
fw fault_hook_returns "$probe_lib" "$here/fault_fw.c" -DHOOK_RETURNS
fw clock "$lib" "$here/clock_fw.c" "$here/fault_hook_exit.c"
fw probe "$lib" "$here/probe_fw.c" "$here/fault_hook_exit.c"
fw probe_clibs "$lib" "$here/probe_fw.c" "$here/fault_hook_exit.c" -lm -lc -lgcc
cc -O2 -g -std=c99 -Wall -Wextra -Werror -I"$here" "$here/probe_fw.c" "$here/host_out.c" -lm -o "$o/host_probe"
cc -O2 -g -std=c99 -Wall -Wextra -Werror -I"$here" -I"$root/tests/c" -I"$root/include" \
  "$here/closed_loop_fw.c" "$here/host_out.c" -L "$host_lib" -lfsmc -Wl,-rpath,"$host_lib" -lm \
  -o "$o/host_closed_loop"
echo "build: firmware and the linux64 program ($((SECONDS - t)) s)"

QEMU=(qemu-system-arm -M mps2-an386 -nographic -monitor none -serial none
  -chardev stdio,id=sh0,signal=off -semihosting-config enable=on,target=native,chardev=sh0
  -icount shift=0)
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
# Runs a program into a file and wants an exit status; one that hangs is stopped by timeout
# (status 124) and fails.
expect_status() { # status file command...
  local want=$1 file=$2 status=0
  shift 2
  timeout 120 "$@" >"$file" 2>&1 || status=$?
  [ "$status" = "$want" ] || {
    echo "  exit status $status, expected $want: $file"
    tail -5 "$file"
    return 1
  }
}
contains() { grep -qF -- "$2" "$1" || {
  echo "  $1 lacks: $2"
  return 1
}; }
compare() { python3 "$here/compare.py" "$@"; }

t=$SECONDS
check "closed loop on the Cortex-M4F (QEMU mps2-an386): every status, |x| < 0.05 after 6 s, reset, wrong n" \
  expect_status 0 "$o/target_closed_loop.txt" "${QEMU[@]}" -no-reboot -kernel "$o/closed_loop.elf"
check "closed loop on linux64 with libfsmc.so" \
  expect_status 0 "$o/host_closed_loop.txt" "$o/host_closed_loop"
check "Cortex-M4F against linux64: bad designs' status codes and messages equal, u and x to 1e-12" \
  compare closed "$o/target_closed_loop.txt" "$o/host_closed_loop.txt" --tol 1e-12
clibs_case() {
  expect_status 0 "$o/target_closed_loop_clibs.txt" "${QEMU[@]}" -no-reboot -kernel "$o/closed_loop_clibs.elf" &&
    compare closed "$o/target_closed_loop_clibs.txt" "$o/host_closed_loop.txt" --tol 1e-12
}
check "the same with the C libraries first on the link line (newlib's sin, libgcc's soft-float)" clibs_case
embedded_case() {
  contains "$o/target_closed_loop.txt" "embedded n_too_large fsmc_create: design.n = 9 exceeds FSMC_MAX_ORDER = 8 of this build" &&
    contains "$o/target_closed_loop.txt" "embedded pool_full fsmc_create: all 2 controllers of this build are in use (fsmc_free one)"
}
check "the embedded build's limits: n > FSMC_MAX_ORDER and a full pool are refused with a message" embedded_case
# Without -no-reboot: the hook's system reset restarts the firmware, which must find the record.
fault_case() {
  expect_status 0 "$o/target_fault.txt" "${QEMU[@]}" -kernel "$o/fault.elf" &&
    contains "$o/target_fault.txt" "boot 2: recorded fault: fsmc: panicked at crates/capi/src/embedded.rs"
}
check "a panic in the library: recorded, the hook resets the board, the record survives the reset" fault_case
hook_returns_case() {
  expect_status 4 "$o/target_fault_returns.txt" "${QEMU[@]}" -no-reboot -kernel "$o/fault_hook_returns.elf" &&
    contains "$o/target_fault_returns.txt" "FAULT: exception 0x00000003"
}
check "a fault hook that returns: the library stops with a HardFault (exit 4)" hook_returns_case
clock_case() {
  expect_status 0 "$o/target_clock.txt" "${QEMU[@]}" -no-reboot -kernel "$o/clock.elf" &&
    awk '/^calibration/ { d = $3 - 40 * $5; ok = (d >= 0 && d < 40) } END { exit !ok }' "$o/target_clock.txt"
}
check "clock: SysTick counts one tick per 40 instructions under -icount shift=0" clock_case
probe_case() { # firmware
  expect_status 0 "$o/target_$1.txt" "${QEMU[@]}" -no-reboot -kernel "$o/$1.elf" &&
    expect_status 0 "$o/host_probe.txt" "$o/host_probe" &&
    compare probe "$o/target_$1.txt" "$o/host_probe.txt"
}
check "double precision, 300 cases per function: + - * / sqrt bit-identical; newlib's libm against glibc counted" \
  probe_case probe_clibs
check "the same with the Rust libm crate's functions (compiler_builtins' copies, library first on the link line)" \
  probe_case probe
# The C API's unit tests (crates/capi) on the embedded shell, on this machine: one thread, as
# that shell requires.
check "the C API's unit tests with the embedded shell (pool, static buffers), on linux64" \
  expect_status 0 "$o/capi_embedded_tests.txt" \
  cargo test --release -p fsmc-capi --no-default-features --features embedded -- --test-threads=1
check "no panic call site in the project's own code (crates/) in the linked firmware" \
  python3 "$here/panic_sites.py" "$o/closed_loop.elf" crates/
echo "(QEMU runs and comparisons: $((SECONDS - t)) s)"

echo
echo "== work per sample (fsmc_step, the paper's design, n = 2): QEMU -icount shift=0, 40 instructions per SysTick tick (emulated, not cycles)"
for f in "$o/target_closed_loop.txt" "$o/target_closed_loop_clibs.txt"; do
  awk -v f="$(basename "$f" .txt)" '/^ticks/ { printf "  %-28s %6.0f instructions per sample (min %d, max %d)\n", f, 40 * $5 / $3, 40 * $7, 40 * $9 }' "$f"
done
awk '/^stack/ { printf "  stack high-water mark: fsmc_create %d B, fsmc_step %d B\n", $3, $5 }' "$o/target_closed_loop.txt"
awk '/^embedded controller_size/ { printf "  one controller (a pool slot): %d B of RAM\n", $3 }' "$o/target_closed_loop.txt"
echo "== code size (closed-loop firmware, from the link map)"
python3 "$here/size_report.py" "$o/closed_loop.map"
echo
echo "embedded: $passed passed, $failed failed ($((SECONDS - start)) s)"
[ "$failed" = 0 ]
