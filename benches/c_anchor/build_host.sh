#!/usr/bin/env bash
# Builds the benchmark host: bash build_host.sh [OUT_DIR] (default ./build) -> OUT_DIR/bench_host
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out=$(mkdir -p "${1:-$here/build}" && cd "${1:-$here/build}" && pwd)
cc -std=c11 -O2 -g -Wall -Wextra -Werror -pedantic "$here/bench_host.c" -o "$out/bench_host" -ldl -lm
echo "$out/bench_host"
