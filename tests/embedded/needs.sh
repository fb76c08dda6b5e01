# What the embedded (Cortex-M) build and test need from Debian, and which of it a machine lacks.
# Sourced by tests/embedded/setup.sh and test_needs.sh; defines functions only. Every check looks, under a root
# directory (default /), for exactly the file the later step uses, so test_needs.sh can run the
# same checks against fake roots:
#   /usr/bin/rustc >= 1.85, /usr/bin/cargo    rustc-web, cargo-web (Debian's Rust 1.96; the
#                                             rustup toolchain first in PATH is not used)
#   <sysroot>/lib/rustlib/src/rust/library/core/Cargo.toml
#                                             rust-web-src: the source -Zbuild-std=core compiles
#                                             (the same version as /usr/bin/rustc)
#   arm-none-eabi-gcc                         gcc-arm-none-eabi: compiles and links the C firmware
#   arm-none-eabi-size, -nm, -objdump         binutils-arm-none-eabi: code size, symbol checks
#   libm.a + libc.a of the thumb/v7e-m+fp/hard multilib
#                                             libnewlib-arm-none-eabi: sin/ceil/fmin for the C plant
#   qemu-system-arm                           qemu-system-arm (machine mps2-an386 since QEMU 6.0)

embedded_exe() { # root path: an executable regular file
  [ -x "$1$2" ] && [ ! -d "$1$2" ]
}

# "1.96.0" from `rustc 1.96.0 (...)`, or fails.
embedded_rustc_version() { # root
  local out
  embedded_exe "$1" /usr/bin/rustc || return 1
  out=$("$1/usr/bin/rustc" --version 2>/dev/null) || return 1
  out=${out#rustc }
  out=${out%% *}
  case "$out" in [0-9]*.[0-9]*.[0-9]*) printf '%s\n' "$out" ;; *) return 1 ;; esac
}

embedded_rustc_new_enough() { # root: edition 2024 needs 1.85
  local v major minor
  v=$(embedded_rustc_version "$1") || return 1
  major=${v%%.*}
  minor=${v#*.}
  minor=${minor%%.*}
  [ "$major" -gt 1 ] || { [ "$major" = 1 ] && [ "$minor" -ge 85 ]; }
}

# Debian's rust-web-src puts the library source at /usr/src/rustc-<version>, which
# <sysroot>/lib/rustlib/src/rust points to; the version must be rustc's own.
embedded_rust_src() { # root
  local v
  v=$(embedded_rustc_version "$1") || return 1
  [ -f "$1/usr/src/rustc-$v/library/core/Cargo.toml" ] &&
    [ -f "$1/usr/lib/rustlib/src/rust/library/core/Cargo.toml" ]
}

# The newlib multilib for -mcpu=cortex-m4 -mfloat-abi=hard -mfpu=fpv4-sp-d16.
EMBEDDED_NEWLIB_DIR=/usr/lib/arm-none-eabi/newlib/thumb/v7e-m+fp/hard

# Prints, one per line, the Debian packages root lacks.
embedded_missing_packages() { # [root]
  local root=${1:-}
  root=${root%/}
  embedded_rustc_new_enough "$root" || echo rustc-web
  embedded_exe "$root" /usr/bin/cargo || echo cargo-web
  embedded_rust_src "$root" || echo rust-web-src
  embedded_exe "$root" /usr/bin/arm-none-eabi-gcc || echo gcc-arm-none-eabi
  local t
  for t in size nm objdump; do
    if ! embedded_exe "$root" "/usr/bin/arm-none-eabi-$t"; then
      echo binutils-arm-none-eabi
      break
    fi
  done
  { [ -f "$root$EMBEDDED_NEWLIB_DIR/libm.a" ] && [ -f "$root$EMBEDDED_NEWLIB_DIR/libc.a" ]; } ||
    echo libnewlib-arm-none-eabi
  embedded_exe "$root" /usr/bin/qemu-system-arm || echo qemu-system-arm
  return 0
}
