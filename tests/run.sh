#!/usr/bin/env bash
# The project's test command: builds, exports the FMUs, runs the Rust tests and the Python
# tests against real FMI hosts. Installs what it needs on a fresh machine.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

step() { printf '\n==> %s\n' "$*"; }

# Everything printed also goes to a log, so that the last line can sum up the whole run.
log=$(mktemp)
exec > >(tee "$log") 2>&1

# Tools from Debian's packages: binutils (nm, readelf), gcc (C tests), valgrind (C-level
# checks), unzip (C host test), libclang-dev (bindgen in fmi-sys, for the dev-only crates
# under tests/; the main build does not need it).
missing=()
command -v nm >/dev/null || missing+=(binutils)
command -v cc >/dev/null || missing+=(gcc)
command -v valgrind >/dev/null || missing+=(valgrind)
command -v unzip >/dev/null || missing+=(unzip)
ls /usr/lib/llvm-*/lib/libclang*.so* >/dev/null 2>&1 || ls /usr/lib/*/libclang*.so* >/dev/null 2>&1 || missing+=(libclang-dev)
if [ ${#missing[@]} -gt 0 ]; then
  step "installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" = 0 ] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}"
fi

# Python environment with the FMI hosts used by the tests (tests/python/requirements.txt).
venv="$root/.venv"
if [ ! -x "$venv/bin/python" ]; then
  step "creating $venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --upgrade pip
fi
if ! "$venv/bin/python" -c "import fmpy, pytest, numpy, libcosimpy, fmu_manipulation_toolbox" 2>/dev/null; then
  step "installing tests/python/requirements.txt"
  "$venv/bin/pip" install -q -r tests/python/requirements.txt
fi

step "cargo build --release"
cargo build --release --all-targets

step "export the FMUs"
cargo run --release --quiet -- export

step "cargo test --release"
cargo test --release

# ---- BEGIN conformance (issue 3) ------------------------------------------------------------
# The C-level checks under valgrind: the state-machine table (every function in every state,
# NULL arguments) and the FMU-state tests (foreign/freed pointers, corrupted buffers).
if command -v valgrind >/dev/null; then
  for t in conformance_states conformance_fmu_state; do
    bin=$(cargo test --release --no-run --test "$t" --message-format=json 2>/dev/null \
      | T="$t" python3 -c 'import json, os, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == os.environ["T"]:
        print(m["executable"])')
    step "valgrind $t"
    valgrind --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite --show-possibly-lost=no -q \
      "$bin" --test-threads=1
  done
else
  echo "valgrind is not available: C-level checks not run under it" >&2
fi
# ---- END conformance (issue 3) --------------------------------------------------------------

step "pytest (fmpy)"
"$venv/bin/python" -m pytest tests/python -q

# ---- C ABI (issue 4): header, C programs under valgrind, ABI proof -------------------------
# include/fsmc.h is checked against a fresh cbindgen run by `cargo test` (tests/header.rs).
step "C ABI: header, C programs under valgrind, ABI proof"
bash tests/c/run.sh
# A target directory of its own: tests/abi has its own Cargo.lock, and two lock files in one
# target directory make rustc see two builds of the same crate (nalgebra) in one graph.
# Debug profile: the proof is the compilation, and a debug build of the dependencies is quicker.
CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}/abi" cargo test --manifest-path tests/abi/Cargo.toml
# rust-fmi hosts FSMC.fmu + Plant.fmu (its fmi-sys needs libclang too); target/abi shares bindgen.
FSMC_CLI="${CARGO_TARGET_DIR:-$root/target}/release/fsmc" CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}/abi" cargo test --manifest-path tests/rust_fmi_host/Cargo.toml
# ---- end of C ABI -----------------------------------------------------------------------------

# The closing line: every "N passed" the runners printed, added up (set -e stopped the run
# already at the first failure).
total=$(grep -oE '(^|[ ;.:,])[0-9]+ passed' "$log" | grep -oE '[0-9]+' | awk '{ s += $1 } END { print s + 0 }')
printf '\ntests/run.sh: %s passed, 0 failed\n' "$total"
