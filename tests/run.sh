#!/usr/bin/env bash
# The project's test command: builds, exports the FMUs, runs the Rust tests and the Python
# tests against real FMI hosts. Installs what it needs on a fresh machine.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

step() { printf '\n==> %s\n' "$*"; }

# Tools from Debian's packages (binutils for nm/readelf).
missing=()
command -v nm >/dev/null || missing+=(binutils)
command -v cc >/dev/null || missing+=(gcc)
if [ ${#missing[@]} -gt 0 ]; then
  step "installing ${missing[*]}"
  if [ "$(id -u)" = 0 ]; then apt-get update -qq && apt-get install -y -qq "${missing[@]}"; else sudo apt-get update -qq && sudo apt-get install -y -qq "${missing[@]}"; fi
fi

# Python environment with the FMI hosts used by the tests.
venv="$root/.venv"
if ! "$venv/bin/python" -c "import fmpy, pytest, numpy" 2>/dev/null; then
  step "creating $venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --upgrade pip
  "$venv/bin/pip" install -q -r tests/python/requirements.txt
fi

step "cargo build --release"
cargo build --release --all-targets

step "export the FMUs"
cargo run --release --quiet -- export

step "cargo test --release"
cargo test --release

step "pytest (fmpy)"
"$venv/bin/python" -m pytest tests/python -q
