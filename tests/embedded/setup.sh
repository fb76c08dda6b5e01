#!/usr/bin/env bash
# Installs what the Cortex-M library (build-lib.sh) and its QEMU test (run.sh) need, from
# Debian's packages only (needs.sh lists each and the file that shows it is there). Quick when
# everything is there: nothing is downloaded.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/needs.sh"
mapfile -t missing < <(embedded_missing_packages)
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" = 0 ] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
  mapfile -t still < <(embedded_missing_packages)
  if [ ${#still[@]} -gt 0 ]; then
    echo "tests/embedded/setup.sh: still missing after apt-get install: ${still[*]}" >&2
    exit 1
  fi
fi
# The board the test runs on must exist in this QEMU (mps2-an386 arrived in QEMU 6.0).
if ! qemu-system-arm -machine help | grep -q '^mps2-an386 '; then
  echo "tests/embedded/setup.sh: qemu-system-arm has no machine mps2-an386 ($(qemu-system-arm --version | head -1))" >&2
  exit 1
fi
echo "embedded: Debian packages present"
