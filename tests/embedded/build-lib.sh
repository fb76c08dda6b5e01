#!/usr/bin/env bash
# Builds the fsmc_* C API as a static library for Cortex-M4F/M7 (thumbv7em-none-eabihf):
#   target/thumbv7em-none-eabihf/embedded/libfsmc_capi.a   (header: include/fsmc.h)
# with Debian's rustc-web and the target's `core` built from rust-web-src (-Zbuild-std=core;
# RUSTC_BOOTSTRAP=1 enables that flag on a stable compiler). Install those with
# tests/embedded/setup.sh. Extra arguments go to cargo (e.g. --features fault-probe).
# CARGO_TARGET_DIR and RUSTFLAGS are honoured (a Cortex-M7 build: RUSTFLAGS="-C target-cpu=cortex-m7").
set -euo pipefail
cd "$(dirname "$0")/../.."
export RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1
exec /usr/bin/cargo rustc -p fsmc-capi --no-default-features --features embedded \
    --profile embedded --target thumbv7em-none-eabihf -Zbuild-std=core --crate-type staticlib "$@"
