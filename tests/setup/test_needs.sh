#!/usr/bin/env bash
# Tests of tests/setup/needs.sh against fake roots: every check must fail exactly when the
# thing the later step needs is missing. Called by tests/run.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/needs.sh"

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0
expect() { # name expected-list actual-list
  if [ "$2" = "$3" ]; then
    echo "ok: $1"
    passed=$((passed + 1))
  else
    echo "FAILED: $1: expected [$2], got [$3]"
    failed=$((failed + 1))
  fi
}
missing() { needs_missing_packages "$1" | tr '\n' ' ' | sed 's/ $//'; }
tool() { # root name
  mkdir -p "$1/usr/bin"
  printf '#!/bin/sh\n' >"$1/usr/bin/$2"
  chmod +x "$1/usr/bin/$2"
}
# A python3 whose `import ensurepip, venv` succeeds (status 0) or fails (status 1); asked
# for its shared libpython it names /usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0, which
# all_tools creates.
python() { # root status
  mkdir -p "$1/usr/bin"
  printf '#!/bin/sh\ncase "$2" in *INSTSONAME*) echo /usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0; exit 0 ;; esac\nexit %s\n' "$2" >"$1/usr/bin/python3"
  chmod +x "$1/usr/bin/python3"
}
all_tools() {
  local t
  for t in nm readelf objdump cc valgrind unzip; do tool "$1" "$t"; done
  python "$1" 0
  mkdir -p "$1/usr/lib/x86_64-linux-gnu"
  touch "$1/usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0"
}

PATH=/usr/local/bin:/usr/bin:/bin
export PATH
unset LIBCLANG_PATH

# A machine like the project's image: every tool, and Debian's libclang-cpp14 but no libclang.
r="$work/cpp-only"
all_tools "$r"
mkdir -p "$r/usr/lib/llvm-14/lib" "$r/usr/lib/x86_64-linux-gnu"
touch "$r/usr/lib/llvm-14/lib/libclang-cpp.so.14" "$r/usr/lib/x86_64-linux-gnu/libclang-cpp.so.14"
expect "libclang-cpp.so.14 alone is not libclang" "libclang-dev" "$(missing "$r")"

# The files Debian's libclang1-14 and libclang-14-dev install are each enough for clang-sys.
for f in llvm-14/lib/libclang.so llvm-14/lib/libclang.so.1 x86_64-linux-gnu/libclang-14.so.1 \
  llvm-14/lib/libclang-14.so.14 llvm-16/lib/libclang-16.so; do
  r="$work/with-$(echo "$f" | tr / _)"
  all_tools "$r"
  mkdir -p "$r/usr/lib/$(dirname "$f")"
  touch "$r/usr/lib/$f"
  expect "/usr/lib/$f is a libclang" "" "$(missing "$r")"
done

# LIBCLANG_PATH is where clang-sys looks first.
r="$work/libclang-path"
all_tools "$r"
mkdir -p "$r/opt/llvm/lib"
touch "$r/opt/llvm/lib/libclang.so"
expect "no libclang without LIBCLANG_PATH" "libclang-dev" "$(missing "$r")"
expect "libclang in LIBCLANG_PATH" "" "$(LIBCLANG_PATH=/opt/llvm/lib missing "$r")"

# An empty root lacks everything; each tool alone is missed by name.
r="$work/empty"
mkdir -p "$r"
expect "an empty root" "binutils gcc valgrind unzip libclang-dev python3-venv libpython3-dev" "$(missing "$r")"
for t in nm readelf objdump cc valgrind unzip; do
  r="$work/without-$t"
  all_tools "$r"
  rm "$r/usr/bin/$t"
  mkdir -p "$r/usr/lib/llvm-14/lib"
  touch "$r/usr/lib/llvm-14/lib/libclang.so.1"
  case $t in nm | readelf | objdump) want=binutils ;; cc) want=gcc ;; *) want=$t ;; esac
  expect "without $t" "$want" "$(missing "$r")"
done

# python3 without the venv/ensurepip modules (Debian's python3 without python3-venv), and
# no python3 at all (python3-venv depends on python3).
for case in no-venv no-python; do
  r="$work/$case"
  all_tools "$r"
  mkdir -p "$r/usr/lib/llvm-14/lib"
  touch "$r/usr/lib/llvm-14/lib/libclang.so.1"
  if [ "$case" = no-venv ]; then
    python "$r" 1
    expect "$case" "python3-venv" "$(missing "$r")"
  else
    rm "$r/usr/bin/python3"
    expect "$case" "python3-venv libpython3-dev" "$(missing "$r")"
  fi
done

# A python3 linked statically (Debian's without libpython3-dev): no shared libpython.
r="$work/static-python"
all_tools "$r"
mkdir -p "$r/usr/lib/llvm-14/lib"
touch "$r/usr/lib/llvm-14/lib/libclang.so.1"
rm "$r/usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0"
expect "no shared libpython" "libpython3-dev" "$(missing "$r")"

# A directory named like a tool is not the tool; a file that is not executable is not either.
r="$work/not-executable"
all_tools "$r"
rm "$r/usr/bin/valgrind"
mkdir "$r/usr/bin/valgrind"
chmod -x "$r/usr/bin/unzip"
mkdir -p "$r/usr/lib/llvm-14/lib"
touch "$r/usr/lib/llvm-14/lib/libclang.so.1"
expect "a directory and a non-executable file are not tools" "valgrind unzip" "$(missing "$r")"

echo "setup: $passed passed, $failed failed"
[ "$failed" = 0 ]
