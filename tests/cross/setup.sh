#!/usr/bin/env bash
# Installs what the cross builds (tests/cross/build.sh) and their tests (tests/cross/run.sh)
# need, from the package registries only: Debian packages (tests/cross/needs.sh lists each
# and the file that shows it is there) and PyPI wheels in a venv of their own
# (tests/cross/requirements.txt). Quick when everything is there: nothing is downloaded.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
cross="${CARGO_TARGET_DIR:-$root/target}/cross"
venv="$cross/venv"
. tests/setup/needs.sh
. tests/cross/needs.sh

mapfile -t missing < <(cross_missing_packages)
# The venv below needs python3's venv module (tests/setup/needs.sh).
needs_python_venv "" || missing+=(python3-venv)
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" = 0 ] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
  mapfile -t still < <(cross_missing_packages)
  needs_python_venv "" || still+=(python3-venv)
  if [ ${#still[@]} -gt 0 ]; then
    echo "tests/cross/setup.sh: still missing after apt-get install: ${still[*]}" >&2
    exit 1
  fi
fi

# Edition 2024 needs Rust 1.85; -Zbuild-std needs the std source of exactly this compiler.
version=$(/usr/bin/rustc --version)
case $version in
  "rustc 1."[0-9][0-9].* | "rustc 1."[0-9][0-9][0-9].*) minor=${version#rustc 1.}; minor=${minor%%.*} ;;
  *) minor=0 ;;
esac
if [ "$minor" -lt 85 ]; then
  echo "tests/cross/setup.sh: /usr/bin/rustc is \"$version\"; the cross builds need Debian's rustc-web (1.85 or newer)" >&2
  exit 1
fi
# A venv whose pip does not run (left half-made by an interrupted run, or moved: its scripts
# name the old path) is made anew.
if ! "$venv/bin/pip" --version >/dev/null 2>&1; then
  echo "creating $venv"
  python3 -m venv --clear "$venv"
fi
"$venv/bin/pip" install -q --disable-pip-version-check -r tests/cross/requirements.txt
echo "cross toolchains: $version, zig $("$venv/bin/python" -m ziglang version)," \
  "$("$venv/bin/cargo-zigbuild" --version | head -n 1)"
