#!/usr/bin/env bash
# Exports the shipped FMUs with another revision (default: main) and with this tree, and
# compares what a host reads: modelDescription.xml, resources/design.toml and the GUIDs, byte
# for byte. A restructuring must leave them identical; a difference is printed (diff -u) and
# makes the exit status 1, so that every intended change is seen and explained.
#   bash tests/compare_exports.sh [REVISION]
# The revision is built from `git archive` in a temporary directory, into target/compare/ (a
# target directory of its own; the first build takes a few minutes), this tree with
# `cargo build --release`.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
rev=${1:-main}
work="${CARGO_TARGET_DIR:-$root/target}/compare"
# The sources outside this tree (cargo would take them for a member of this workspace).
base_src=$(mktemp -d)
trap 'rm -rf "$base_src"' EXIT
base_target="$work/base-target"
mkdir -p "$work"

echo "==> $rev: sources (git archive) and build"
git archive "$rev" | tar -x -C "$base_src"
(cd "$base_src" && CARGO_TARGET_DIR="$base_target" nice -n 10 cargo build --release --quiet)
echo "==> this tree: build"
nice -n 10 cargo build --release --quiet
here_target="${CARGO_TARGET_DIR:-$root/target}"

export_with() { # fsmc library out-dir
  rm -rf "$3"
  FSMC_LIBRARY="$2" "$1" export --out-dir "$3" >/dev/null
  for fmu in "$3"/*.fmu; do
    mkdir -p "${fmu%.fmu}"
    (cd "${fmu%.fmu}" && unzip -q "$fmu" modelDescription.xml 'resources/*')
  done
}
# Both exports read the design files of this tree's fmu/ (the base's own fmu/ may differ).
(cd "$root" && export_with "$base_target/release/fsmc" "$base_target/release/libfsmc.so" "$work/base-fmu")
(cd "$root" && export_with "$here_target/release/fsmc" "$here_target/release/libfsmc.so" "$work/new-fmu")

status=0
for dir in "$work"/base-fmu/*/; do
  id=$(basename "$dir")
  for file in modelDescription.xml resources/design.toml; do
    if cmp -s "$dir/$file" "$work/new-fmu/$id/$file"; then
      echo "same: $id/$file"
    else
      echo "DIFFERS: $id/$file"
      diff -u "$dir/$file" "$work/new-fmu/$id/$file" || true
      status=1
    fi
  done
  guid() { sed -n 's/.*guid="\([^"]*\)".*/\1/p' "$1" | head -1; }
  echo "    GUID $rev $(guid "$dir/modelDescription.xml"), this tree $(guid "$work/new-fmu/$id/modelDescription.xml")"
done
[ -d "$work/new-fmu" ] && [ "$(ls "$work"/base-fmu/*.fmu | wc -l)" = "$(ls "$work"/new-fmu/*.fmu | wc -l)" ] || {
  echo "the two exports wrote different sets of FMUs" >&2
  status=1
}
exit $status
