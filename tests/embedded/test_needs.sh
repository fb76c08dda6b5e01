#!/usr/bin/env bash
# tests/embedded/needs.sh against fake roots: each check must fail exactly when its thing is missing.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/needs.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0
expect() { # name expected actual
  if [ "$2" = "$3" ]; then
    echo "ok: $1"
    passed=$((passed + 1))
  else
    echo "FAILED: $1: expected [$2], got [$3]"
    failed=$((failed + 1))
  fi
}
missing() { embedded_missing_packages "$1" | tr '\n' ' ' | sed 's/ $//'; }
exe() { # root path [script]
  mkdir -p "$(dirname "$1$2")"
  printf '#!/bin/sh\n%s\n' "${3:-}" >"$1$2"
  chmod +x "$1$2"
}
full() { # root [rustc version]
  local r=$1 v=${2:-1.96.0} t
  exe "$r" /usr/bin/rustc "echo 'rustc $v (dfsg)'"
  exe "$r" /usr/bin/cargo
  mkdir -p "$r/usr/src/rustc-$v/library/core" "$r/usr/lib/rustlib/src/rust/library/core"
  touch "$r/usr/src/rustc-$v/library/core/Cargo.toml" "$r/usr/lib/rustlib/src/rust/library/core/Cargo.toml"
  exe "$r" /usr/bin/arm-none-eabi-gcc
  for t in size nm objdump; do exe "$r" "/usr/bin/arm-none-eabi-$t"; done
  mkdir -p "$r$EMBEDDED_NEWLIB_DIR"
  touch "$r$EMBEDDED_NEWLIB_DIR/libm.a" "$r$EMBEDDED_NEWLIB_DIR/libc.a"
  exe "$r" /usr/bin/qemu-system-arm
}

root() { mktemp -d -p "$work"; }

r=$(root); full "$r"; expect "everything present" "" "$(missing "$r")"
r=$(root)
expect "empty machine" "rustc-web cargo-web rust-web-src gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm" "$(missing "$r")"
r=$(root); full "$r" 1.63.0; expect "bookworm's plain rustc 1.63 (with its own source) is too old" "rustc-web" "$(missing "$r")"
r=$(root); full "$r"; rm "$r/usr/src/rustc-1.96.0/library/core/Cargo.toml"; expect "no library source" "rust-web-src" "$(missing "$r")"
r=$(root); full "$r"; mv "$r/usr/src/rustc-1.96.0" "$r/usr/src/rustc-1.95.0"; expect "library source of another version" "rust-web-src" "$(missing "$r")"
r=$(root); full "$r"; rm "$r/usr/bin/cargo"; expect "no cargo" "cargo-web" "$(missing "$r")"
r=$(root); full "$r"; rm "$r/usr/bin/arm-none-eabi-gcc"; expect "no cross compiler" "gcc-arm-none-eabi" "$(missing "$r")"
r=$(root); full "$r"; rm "$r/usr/bin/arm-none-eabi-nm"; expect "no arm nm" "binutils-arm-none-eabi" "$(missing "$r")"
r=$(root); full "$r"; rm "$r$EMBEDDED_NEWLIB_DIR/libm.a"; expect "no newlib libm for the M4F multilib" "libnewlib-arm-none-eabi" "$(missing "$r")"
r=$(root); full "$r"; rm "$r/usr/bin/qemu-system-arm"; expect "no qemu-system-arm" "qemu-system-arm" "$(missing "$r")"
r=$(root); full "$r"; chmod -x "$r/usr/bin/qemu-system-arm"; expect "qemu-system-arm not executable" "qemu-system-arm" "$(missing "$r")"
r=$(root); full "$r"; exe "$r" /usr/bin/rustc "exit 1"; expect "a rustc that does not run" "rustc-web rust-web-src" "$(missing "$r")"
echo "needs: $passed passed, $failed failed"
[ "$failed" = 0 ]
