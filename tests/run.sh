#!/usr/bin/env bash
# The project's test command: builds, exports the FMUs, runs the Rust tests and the Python
# tests against real FMI hosts. Installs what it needs on a fresh machine.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

# Each phase prints its duration when the next one starts; the end lists them all.
phase_name=""
phase_start=$SECONDS
phases=()
end_phase() {
  [ -n "$phase_name" ] || return 0
  phases+=("$(printf '%6d s  %s' $((SECONDS - phase_start)) "$phase_name")")
  printf '    (%s: %d s)\n' "$phase_name" $((SECONDS - phase_start))
  phase_name=""
}
step() {
  end_phase
  phase_name=$*
  phase_start=$SECONDS
  printf '\n==> %s\n' "$*"
}

# Everything printed also goes to a log, so that the last line can sum up the whole run.
log=$(mktemp)
exec > >(tee "$log") 2>&1

# Tools from Debian's packages (tests/setup/needs.sh says what each is for and how it is found).
. tests/setup/needs.sh
step "setup: the detection of what is missing, against fake roots"
bash tests/setup/test_needs.sh
mapfile -t missing < <(needs_missing_packages)
if [ ${#missing[@]} -gt 0 ]; then
  step "installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" = 0 ] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
  mapfile -t still < <(needs_missing_packages)
  if [ ${#still[@]} -gt 0 ]; then
    echo "tests/run.sh: still missing after apt-get install: ${still[*]}" >&2
    exit 1
  fi
fi

# Python environment with the FMI hosts used by the tests (tests/python/requirements.txt).
# A venv whose pip does not run (left half-made by an interrupted run, or moved: its scripts
# name the old path) is made anew.
venv="$root/.venv"
if ! "$venv/bin/pip" --version >/dev/null 2>&1; then
  step "creating $venv"
  python3 -m venv --clear "$venv"
  "$venv/bin/pip" install -q --upgrade pip
fi
# pip decides from the installed metadata whether every requirement is met (no download
# when it is), so the check is exactly the list in requirements.txt.
step "Python test hosts: tests/python/requirements.txt"
"$venv/bin/pip" install -q --disable-pip-version-check -r tests/python/requirements.txt

step "cargo build --release"
cargo build --release --all-targets

step "export the FMUs"
cargo run --release --quiet -- export

step "cargo test --release"
cargo test --release

# The C-level checks under valgrind (installed above): the state-machine tables of FMI 2.0 and 3.0 (every
# function in every state, NULL arguments) and the FMU-state tests (foreign/freed pointers,
# corrupted buffers).
for t in conformance_states conformance_fmu_state conformance_fmi3; do
  bin=$(cargo test --release --no-run --test "$t" --message-format=json 2>/dev/null \
    | T="$t" python3 -c 'import json, os, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == os.environ["T"]:
        print(m["executable"])')
  if [ ! -x "$bin" ]; then
    echo "tests/run.sh: cargo named no test executable for $t" >&2
    exit 1
  fi
  step "valgrind $t"
  valgrind --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite --show-possibly-lost=no -q \
    "$bin" --test-threads=1
done

# ---- the release FMUs: linux64 (glibc 2.17), win64, darwin64 (docs/platforms.md) -----------
# The cross toolchains come from the registries too (tests/cross/setup.sh); the builds use a
# target directory of their own and leave target/release and target/fmu as they are.
cross="${CARGO_TARGET_DIR:-$root/target}/cross"
release_fmus="${CARGO_TARGET_DIR:-$root/target}/release-fmu"
step "cross: the detection of what is missing, against fake roots"
bash tests/cross/test_needs.sh
step "cross: toolchains (Debian packages, zig and cargo-zigbuild from PyPI)"
bash tests/cross/setup.sh
step "cross: the FMU binary for linux64, win64, darwin64, aarch64-linux, and the probe builds"
bash tests/cross/build.sh --probe
step "cross: export the release FMUs (fsmc export --platforms all)"
"${CARGO_TARGET_DIR:-$root/target}/release/fsmc" export --platforms all \
  --library-dir "$cross/binaries" --out-dir "$release_fmus"
step "cross: win64 under Wine, aarch64 under qemu, linux64 glibc floor, darwin64 Mach-O"
bash tests/cross/run.sh "$release_fmus"
# ---- end of the release FMUs -----------------------------------------------------------------

step "pytest (fmpy)"
FSMC_RELEASE_FMUS="$release_fmus" "$venv/bin/python" -m pytest tests/python -q

# The C ABI: header, C programs under valgrind, ABI proof.
# include/fsmc.h is checked against a fresh cbindgen run by `cargo test` (tests/header.rs).
step "C ABI: header, C programs under valgrind, ABI proof"
bash tests/c/run.sh
# The same C API as a static library for Cortex-M4F, in C firmware on QEMU's mps2-an386,
# against linux64 (installs its Debian packages itself: tests/embedded/setup.sh).
step "embedded: the fsmc_* library on an emulated Cortex-M4F against linux64"
bash tests/embedded/run.sh
# --locked: the checked-in lock files are the ones used (a stale one fails here, instead of
# being rewritten). A target directory of its own: tests/abi has its own Cargo.lock, and two lock files in one
# target directory make rustc see two builds of the same crate (nalgebra) in one graph.
# Debug profile: the proof is the compilation, and a debug build of the dependencies is quicker.
step "C ABI proof against fmi-sys, FMI 2.0 and 3.0 (tests/abi)"
CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}/abi" cargo test --locked --manifest-path tests/abi/Cargo.toml
# rust-fmi hosts FSMC.fmu + Plant.fmu, and their FMI 3.0 exports (fmi3/, fmi3/scalar/) alone and
# with the 2.0 plant (its fmi-sys needs libclang too); target/abi shares bindgen.
step "rust-fmi hosts the FMUs, FMI 2.0 and 3.0 (tests/rust_fmi_host)"
FSMC_CLI="${CARGO_TARGET_DIR:-$root/target}/release/fsmc" CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}/abi" cargo test --locked --manifest-path tests/rust_fmi_host/Cargo.toml

# The closing line: every "N passed" the runners printed, added up (set -e stopped the run
# already at the first failure).
total=$(grep -oE '(^|[ ;.:,])[0-9]+ passed' "$log" | grep -oE '[0-9]+' | awk '{ s += $1 } END { print s + 0 }')
end_phase
printf '\nDurations:\n'
printf '%s\n' "${phases[@]}"
printf '%6d s  in all\n' "$SECONDS"
printf '\ntests/run.sh: %s passed, 0 failed\n' "$total"
