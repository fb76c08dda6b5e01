#!/usr/bin/env bash
# Builds FSMC_C.fmu from fsmc.c and modelDescription.xml:
#   bash build.sh [OUT_DIR]      (default: ./build)
# OUT_DIR/FSMC_C/ is the unzipped FMU (binaries/linux64/FSMC_C.so), OUT_DIR/FSMC_C.fmu the zip.
# Flags: -O2 as a C FMU is usually built; -ffp-contract=off because Rust never fuses a*b+c
# (the trajectory must be bit-identical to FSMC.fmu's); -fvisibility=hidden so that only the
# fmi2* functions are exported, as in the Rust cdylib.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out=$(mkdir -p "${1:-$here/build}" && cd "${1:-$here/build}" && pwd)
for tool in cc zip; do
  command -v "$tool" >/dev/null || { echo "build.sh: $tool is not installed" >&2; exit 1; }
done
fmu="$out/FSMC_C"
rm -rf "$fmu" "$out/FSMC_C.fmu"
mkdir -p "$fmu/binaries/linux64" "$fmu/resources"
CFLAGS=(-std=c11 -O2 -g -fPIC -fvisibility=hidden -ffp-contract=off -Wall -Wextra -Werror -pedantic)
cc "${CFLAGS[@]}" -shared "$here/fsmc.c" -o "$fmu/binaries/linux64/FSMC_C.so" -lm
cp "$here/modelDescription.xml" "$fmu/"
# The exported symbols must be the fmi2* functions and nothing else.
if nm -D --defined-only "$fmu/binaries/linux64/FSMC_C.so" | awk '$2 == "T" {print $3}' | grep -v '^fmi2' ; then
  echo "build.sh: symbols other than fmi2* are exported" >&2; exit 1
fi
(cd "$fmu" && zip -q -r "$out/FSMC_C.fmu" modelDescription.xml binaries resources)
echo "$out/FSMC_C.fmu"
