# What the test command needs from Debian's packages, and which of them a machine lacks.
# Sourced by tests/run.sh and by tests/setup/test_needs.sh; defines functions only.
#
# Each check looks for exactly what the later step uses, under a root directory (default /),
# so that the test can run the same checks against a fake root:
#   nm, readelf, objdump (binutils)  the exported-symbol and ELF tests
#   cc (gcc)                         the C hosts and the C API tests
#   valgrind, unzip                  the C-level checks and the C host's FMU extraction
#   libclang (libclang-dev)          bindgen in fmi-sys, built for the crates under tests/
#   python3 with venv (python3-venv) the virtual environment of the Python test hosts
#   python3's shared libpython         pythonfmu plant FMUs inside the Rust master (their binary
#     (libpython3-dev)                 does not link it; tests/design_command.rs preloads it)
#
# libclang: clang-sys (bindgen's loader) accepts libclang.so, libclang.so.N, libclang-N.so and
# libclang-N.so.M, and nothing else: libclang-cpp.so.N (Debian's libclang-cpp14, present on
# many machines) is a different library that bindgen cannot use.

# Prints the path of an executable `name` on PATH under root, or fails.
needs_find_command() { # root name
  local root=$1 name=$2 dir
  local IFS=:
  for dir in $PATH; do
    [ -n "$dir" ] || continue
    if [ -x "$root$dir/$name" ] && [ ! -d "$root$dir/$name" ]; then
      printf '%s\n' "$root$dir/$name"
      return 0
    fi
  done
  return 1
}

# Prints the path of a libclang that clang-sys would load, or fails.
needs_find_libclang() { # root
  local root=$1 dir file base
  local dirs=()
  [ -n "${LIBCLANG_PATH:-}" ] && dirs+=("$root$LIBCLANG_PATH")
  dirs+=("$root"/usr/lib/llvm-*/lib "$root"/usr/lib/x86_64-linux-gnu "$root"/usr/lib
    "$root"/usr/local/lib)
  for dir in "${dirs[@]}"; do
    [ -d "$dir" ] || continue
    for file in "$dir"/libclang*.so*; do
      [ -e "$file" ] || continue
      base=${file##*/}
      case "$base" in
        libclang.so | libclang.so.[0-9]* | libclang-[0-9]*.so | libclang-[0-9]*.so.[0-9]*)
          printf '%s\n' "$file"
          return 0
          ;;
      esac
    done
  done
  return 1
}

# Succeeds when the python3 on PATH under root can create a virtual environment with pip
# (`python3 -m venv` needs the venv and ensurepip modules; Debian ships ensurepip in
# python3-venv, apart from python3 itself).
needs_python_venv() { # root
  local py
  py=$(needs_find_command "$1" python3) || return 1
  "$py" -c 'import ensurepip, venv' >/dev/null 2>&1
}

# Succeeds when the shared libpython of the python3 on PATH under root exists (Debian's
# python3 is linked statically; libpython3-dev brings libpython3.N.so.1.0 beside it).
needs_shared_libpython() { # root
  local py lib
  py=$(needs_find_command "$1" python3) || return 1
  lib=$("$py" -c 'import os, sysconfig; print(os.path.join(sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("INSTSONAME")))' 2>/dev/null) || return 1
  [ -n "$lib" ] && [ -f "$1$lib" ]
}

# Prints, one per line, the Debian packages the test command needs that root lacks.
needs_missing_packages() { # [root]
  local root=${1:-}
  root=${root%/}
  local tool
  for tool in nm readelf objdump; do
    if ! needs_find_command "$root" "$tool" >/dev/null; then
      echo binutils
      break
    fi
  done
  needs_find_command "$root" cc >/dev/null || echo gcc
  needs_find_command "$root" valgrind >/dev/null || echo valgrind
  needs_find_command "$root" unzip >/dev/null || echo unzip
  needs_find_libclang "$root" >/dev/null || echo libclang-dev
  needs_python_venv "$root" || echo python3-venv
  needs_shared_libpython "$root" || echo libpython3-dev
  return 0
}
