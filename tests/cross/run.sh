#!/usr/bin/env bash
# The cross-platform tests of the release FMUs (fsmc export --platforms all):
#   win64     the C hosts of tests/c built with mingw-w64 and run under Wine on the FMUs'
#             binaries/win64 DLLs: the closed loop against the linux64 master, the strict
#             host, the panic path, FMU states passed between linux64 and win64 both ways
#   linux64   the glibc floor (2.17) and the closed loop of the release build, the panic path
#             of the release build and of the default build (this machine's cargo)
#   aarch64   the aarch64 build under qemu-aarch64: closed loop, panic path, FMU states (the
#             C hosts of FMI 2.0); in the FMI 3.0 FMUs (binaries/aarch64-linux): the 3.0
#             folders, an aarch64 ELF, the 75 fmi3* exports, and fmi3_host's closed loop
#   darwin64  built, never run: Mach-O checks only (architectures, exports, minimum macOS,
#             linked libraries)
# Needs: the release FMUs in $1 (default target/release-fmu), the cross binaries and the probe
# builds of tests/cross/build.sh --probe, target/release/fsmc, the toolchains of
# tests/cross/setup.sh. Called by tests/run.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
target="${CARGO_TARGET_DIR:-$root/target}"
cross="$target/cross"
fmu=${1:-$target/release-fmu}
cli="$target/release/fsmc"
. tests/setup/needs.sh
. tests/cross/needs.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

passed=0
failed=0
check() { # name command...
  local name=$1
  shift
  if "$@"; then
    echo "ok: $name"
    passed=$((passed + 1))
  else
    echo "FAILED: $name"
    failed=$((failed + 1))
  fi
}

# ---- the hosts -------------------------------------------------------------------------------
# Any program of tests/c that loads FMU binaries through fmu_binary.h builds for each of:
#   native_host NAME ARGS...   cc, loads binaries/linux64
#   wine_host NAME ARGS...     x86_64-w64-mingw32-gcc, run by wine64, loads binaries/win64;
#                              absolute paths among ARGS are passed as Z:/... (Wine's drive
#                              for /)
#   qemu_host NAME ARGS...     aarch64-linux-gnu-gcc, run by qemu-aarch64, loads
#                              binaries/aarch64-linux (no FMI 2.0 folder: the tests add it to
#                              an unzipped FMU)
CFLAGS=(-std=c99 -Wall -Wextra -Werror -pedantic -O2 -I "$root/include")
host_binary() { # kind name -> path of the built host
  local kind=$1 name=$2 out="$work/hosts/$1/$2"
  mkdir -p "$work/hosts/$kind"
  case $kind in
    native)
      [ -x "$out" ] || cc "${CFLAGS[@]}" "tests/c/$name.c" -o "$out" -ldl -lm
      ;;
    win64)
      out="$out.exe"
      # mingw's own printf/strtod (C99, correctly rounded) rather than msvcrt's.
      [ -x "$out" ] || x86_64-w64-mingw32-gcc-posix "${CFLAGS[@]}" -D__USE_MINGW_ANSI_STDIO=1 \
        "tests/c/$name.c" -o "$out"
      ;;
    aarch64)
      [ -x "$out" ] || aarch64-linux-gnu-gcc "${CFLAGS[@]}" -DFMU_PLATFORM='"aarch64-linux"' \
        "tests/c/$name.c" -o "$out" -ldl -lm
      ;;
  esac
  printf '%s\n' "$out"
}
native_host() { # name args...
  local exe
  exe=$(host_binary native "$1")
  shift
  "$exe" "$@"
}

# Wine: a prefix of our own, once; the ProcessPrng shim beside the hosts (test-only: Wine 8.0
# lacks bcryptprimitives.dll's ProcessPrng, which Rust's std imports and Windows 10+ has).
export WINEPREFIX="$cross/wineprefix" WINEDEBUG=-all WINEDLLOVERRIDES="mscoree,mshtml="
wine=/usr/lib/wine/wine64
wine_ready=0
wine_host() { # name args...
  local exe arg args=()
  exe=$(host_binary win64 "$1")
  shift
  if [ $wine_ready = 0 ]; then
    [ -f "$WINEPREFIX/system.reg" ] || "$wine" wineboot --init >/dev/null 2>&1
    x86_64-w64-mingw32-gcc-posix -O1 -Wall -Wextra -Werror -shared \
      -o "$work/hosts/win64/bcryptprimitives.dll" tests/cross/wine/bcryptprimitives_shim.c \
      tests/cross/wine/bcryptprimitives_shim.def -ladvapi32
    wine_ready=1
  fi
  for arg in "$@"; do
    case $arg in
      /*) args+=("Z:$arg") ;;
      *) args+=("$arg") ;;
    esac
  done
  "$wine" "$exe" "${args[@]}"
}
qemu_host() { # name args...
  local exe
  exe=$(host_binary aarch64 "$1")
  shift
  qemu-aarch64 -L /usr/aarch64-linux-gnu "$exe" "$@"
}

# An unzipped FMU with `binary` in binaries/<folder>/<id>.<ext> (replacing or adding).
with_binary() { # unzipped-dir id folder extension binary -> new dir
  local dir="$work/fmus/$2-$3-$(basename "$(dirname "$5")")-$RANDOM"
  mkdir -p "$work/fmus"
  cp -r "$1" "$dir"
  mkdir -p "$dir/binaries/$3"
  cp "$5" "$dir/binaries/$3/$2.$4"
  printf '%s\n' "$dir"
}

# ---- the release FMUs ------------------------------------------------------------------------
for id in FSMC Plant FSMC_Heading RemusSteering; do
  [ -f "$fmu/$id.fmu" ] || {
    echo "tests/cross/run.sh: no $fmu/$id.fmu (fsmc export --platforms all --out-dir $fmu)" >&2
    exit 1
  }
  unzip -q "$fmu/$id.fmu" -d "$work/$id"
done
F="$work/FSMC"
P="$work/Plant"
H="$work/FSMC_Heading"
R="$work/RemusSteering"
"$cli" cosim "$fmu/FSMC.fmu" "$fmu/Plant.fmu" --stop 10 --step 0.001 --out "$work/master.csv" \
  --no-plot >/dev/null

exported_symbols_elf() { # .so: the names of the defined dynamic symbols
  nm -D --defined-only "$1" | awk '{ print $NF }' | sort
}
# The linux64 default build's symbols: the list every other binary must export exactly.
exported_symbols_elf "$target/release/libfsmc.so" >"$work/symbols.linux64-default"
only_fmi_and_fsmc() { # file of names
  ! grep -vE '^(fmi[23][A-Za-z0-9]+|fsmc_[a-z_]+)$' "$1"
}
fmi2_count() { grep -c '^fmi2' "$1"; }
fmi3_count() { grep -c '^fmi3' "$1"; }
check "the default linux64 build exports 34 fmi2*, 75 fmi3* and the fsmc_* functions, nothing else" \
  eval 'only_fmi_and_fsmc "$work/symbols.linux64-default" && [ "$(fmi2_count "$work/symbols.linux64-default")" = 34 ] && [ "$(fmi3_count "$work/symbols.linux64-default")" = 75 ]'

# The highest GLIBC_x.y any symbol of an ELF file needs.
glibc_floor() { # file
  readelf -W -V "$1" | grep -oE 'GLIBC_[0-9]+(\.[0-9]+)+' | sed 's/GLIBC_//' | sort -V | tail -n 1
}
version_le() { # a b: a <= b
  [ "$(printf '%s\n%s\n' "$1" "$2" | sort -V | head -n 1)" = "$1" ]
}
needed_libraries() { # file
  readelf -d "$1" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | sort
}
# glibc's own libraries (separate in old glibc, merged into libc.so.6 in 2.34), the dynamic
# loader and libgcc's unwinder: what every Linux has.
GLIBC_LIBRARIES='^(libc\.so\.6|libm\.so\.6|libdl\.so\.2|libpthread\.so\.0|librt\.so\.1|libgcc_s\.so\.1|ld-linux-(x86-64|aarch64)\.so\.[12])$'
only_system_libraries_elf() { # file
  ! needed_libraries "$1" | grep -vE "$GLIBC_LIBRARIES"
}

# ---- linux64 ---------------------------------------------------------------------------------
so="$F/binaries/linux64/FSMC.so"
floor=$(glibc_floor "$so")
default_floor=$(glibc_floor "$target/release/libfsmc.so")
echo "glibc floor: release linux64 $floor, default build (cargo build --release) $default_floor"
check "release linux64: needs glibc 2.17 at most (it needs $floor)" version_le "$floor" 2.17
check "release linux64: links only glibc, the loader, libgcc_s" only_system_libraries_elf "$so"
exported_symbols_elf "$so" >"$work/symbols.linux64"
check "release linux64: exports what the default build exports" \
  cmp -s "$work/symbols.linux64" "$work/symbols.linux64-default"
check "release linux64: fmi_host = master to 1e-12" native_host fmi_host "$F" "$P" "$work/master.csv"
check "release linux64: strict_host paper and heading" \
  eval 'native_host strict_host paper "$F" "$P" && native_host strict_host heading "$H" "$R"'
check "release linux64: shipped binary has no panic probe" native_host panic_host "$F" shipped
check "release linux64 probe build: a panic in fmi2DoStep is fmi2Error, the host lives on" \
  native_host panic_host "$(with_binary "$F" FSMC linux64 so "$cross/probe/linux64/libfsmc.so")" probe
check "default linux64 probe build: a panic in fmi2DoStep is fmi2Error, the host lives on" \
  native_host panic_host \
  "$(with_binary "$F" FSMC linux64 so "$cross/probe/linux64-default/libfsmc.so")" probe

# ---- win64 under Wine -----------------------------------------------------------------------
dll="$F/binaries/win64/FSMC.dll"
dll_imports() { x86_64-w64-mingw32-objdump -p "$1" | sed -n 's/^\s*DLL Name: //p' | sort -u; }
dll_exports() { # the names in the export table
  x86_64-w64-mingw32-objdump -p "$1" |
    awk '/\[Ordinal\/Name Pointer\] Table/ { on = 1; next } on && /^[ \t]*\[/ { print $NF; next } { on = 0 }' |
    sort
}
# Windows' own DLLs (api-ms-win-* are its API sets); bcryptprimitives has ProcessPrng.
WINDOWS_DLLS='^(kernel32|ntdll|msvcrt|userenv|ws2_32|advapi32|bcryptprimitives|api-ms-win-[a-z0-9-]+)\.dll$'
dll_imports "$dll" >"$work/imports.win64"
echo "win64 DLL imports: $(tr '\n' ' ' <"$work/imports.win64")"
check "win64: imports only Windows system DLLs" eval '! grep -viE "$WINDOWS_DLLS" "$work/imports.win64"'
dll_exports "$dll" >"$work/symbols.win64"
check "win64: exports what linux64 exports" cmp -s "$work/symbols.win64" "$work/symbols.linux64-default"
check "win64 under Wine: fmi_host = linux64 master to 1e-12" \
  wine_host fmi_host "$F" "$P" "$work/master.csv"
check "win64 under Wine: strict_host paper (only fmi2OK, no stop time, 0.1 ms to 0.1 s steps)" \
  wine_host strict_host paper "$F" "$P"
check "win64 under Wine: strict_host heading (FSMC_Heading + RemusSteering)" \
  wine_host strict_host heading "$H" "$R"
check "win64 under Wine: shipped DLL has no panic probe" wine_host panic_host "$F" shipped
check "win64 under Wine, probe build: a panic in fmi2DoStep is fmi2Error, the host lives on" \
  wine_host panic_host "$(with_binary "$F" FSMC win64 dll "$cross/probe/win64/fsmc.dll")" probe

# FMU states across binaries. With the paper's disturbance d = sin(2t + pi/2) the two C
# libraries' sin differ in the last bit now and then, so the continuation is compared to
# 1e-12; without it only IEEE arithmetic (and sqrt) runs, and the continuation must be
# bit-identical.
state_pair() { # label saver loader: saver saves, loader loads
  local label=$1 saver=$2 loader=$3 dir
  for mode in paper no-disturbance; do
    # A name Windows accepts too (no ">", no spaces).
    dir="$work/state-$(echo "$label" | tr -c 'A-Za-z0-9\n' '_')-$mode"
    mkdir -p "$dir"
    local extra=() bound=1e-12
    [ $mode = no-disturbance ] && extra=(no-disturbance) && bound=0
    check "$label: $mode: FMU states saved" "$saver" state_host save "$F" "$P" "$dir" "${extra[@]}"
    check "$label: $mode: restored and continued (max difference $bound)" \
      "$loader" state_host load "$F" "$P" "$dir" "$bound"
  done
}
state_pair "FMU state linux64 -> win64" native_host wine_host
state_pair "FMU state win64 -> linux64" wine_host native_host

# ---- aarch64 Linux under qemu ---------------------------------------------------------------
a64="$cross/binaries/aarch64-linux/libfsmc.so"
FA=$(with_binary "$F" FSMC aarch64-linux so "$a64")
PA=$(with_binary "$P" Plant aarch64-linux so "$a64")
floor=$(glibc_floor "$a64")
check "aarch64: an aarch64 ELF shared object" eval 'readelf -h "$a64" | grep -q "Machine:.*AArch64"'
check "aarch64: needs glibc 2.17 at most (it needs $floor)" version_le "$floor" 2.17
check "aarch64: links only glibc, the loader, libgcc_s" only_system_libraries_elf "$a64"
# readelf rather than nm: this machine's nm may not read a foreign architecture.
exported_symbols_aarch64() { # .so: the names of the defined global dynamic symbols
  readelf -W --dyn-syms "$1" | awk '$7 != "UND" && $5 == "GLOBAL" { print $8 }' | sed 's/@.*//' |
    sort -u
}
exported_symbols_aarch64 "$a64" >"$work/symbols.aarch64"
check "aarch64: exports what linux64 exports" cmp -s "$work/symbols.aarch64" "$work/symbols.linux64-default"
check "aarch64 under qemu: fmi_host = linux64 master to 1e-12" \
  qemu_host fmi_host "$FA" "$PA" "$work/master.csv"
check "aarch64 under qemu: strict_host paper" qemu_host strict_host paper "$FA" "$PA"
check "aarch64 under qemu, probe build: a panic in fmi2DoStep is fmi2Error, the host lives on" \
  qemu_host panic_host \
  "$(with_binary "$F" FSMC aarch64-linux so "$cross/probe/aarch64-linux/libfsmc.so")" probe
F_native=$F
F=$FA
P=$PA
state_pair "FMU state linux64 -> aarch64" native_host qemu_host
F=$F_native
P="$work/Plant"

# ---- the FMI 3.0 release FMUs: the five <arch>-<os> folders, aarch64-linux among them --------
# Arrays (fmi3/), scalars (fmi3/scalar/) of every shipped design, the clocked FSMC
# (fmi3/clocked/). Their aarch64-linux binary is the file run under qemu above (through its
# FMI 2.0 functions); here it is checked as a file, and fmi3_host runs its fmi3* functions.
FMI3_FOLDERS="aarch64-darwin:dylib aarch64-linux:so x86_64-darwin:dylib x86_64-linux:so x86_64-windows:dll"
fmi3_fmus=()
for id in FSMC Plant FSMC_Heading FSMC_Heading_Integral RemusSteering; do
  fmi3_fmus+=("fmi3/$id.fmu" "fmi3/scalar/$id.fmu")
done
fmi3_fmus+=(fmi3/clocked/FSMC.fmu)
for rel in "${fmi3_fmus[@]}"; do
  fmu3="$fmu/$rel"
  if [ ! -f "$fmu3" ]; then
    check "FMI 3.0 $rel: exported" false
    continue
  fi
  id=$(basename "$rel" .fmu)
  for entry in $FMI3_FOLDERS; do
    echo "binaries/${entry%%:*}/$id.${entry##*:}"
  done >"$work/fmi3-expected"
  unzip -Z1 "$fmu3" | grep '^binaries/.' | grep -v '/$' | sort >"$work/fmi3-binaries"
  check "FMI 3.0 $rel: one binary in each of the 5 folders ($(tr '\n' ' ' <"$work/fmi3-binaries"))" \
    cmp -s "$work/fmi3-binaries" "$work/fmi3-expected"
  so3="$work/fmi3-$id.so"
  rm -f "$so3"
  unzip -p "$fmu3" "binaries/aarch64-linux/$id.so" >"$so3" || true
  check "FMI 3.0 $rel: binaries/aarch64-linux/$id.so is an aarch64 ELF shared object" \
    eval 'readelf -h "$so3" | grep -q "Machine:.*AArch64" && readelf -h "$so3" | grep -q "Type:.*DYN"'
  exported_symbols_aarch64 "$so3" >"$work/symbols.fmi3-$id" 2>/dev/null || true
  check "FMI 3.0 $rel: its aarch64 binary exports the 75 fmi3* functions ($(fmi3_count "$work/symbols.fmi3-$id") fmi3*), as linux64 does" \
    eval '[ "$(fmi3_count "$work/symbols.fmi3-$id")" = 75 ] && cmp -s "$work/symbols.fmi3-$id" "$work/symbols.linux64-default"'
  check "FMI 3.0 $rel: its aarch64 binary is the one run under qemu above" cmp -s "$so3" "$a64"
done
# The FMI 3.0 closed loop (scalar form: x[1], x[2] as in 2.0) through the fmi3* functions:
# the x86_64-linux binary natively, the aarch64-linux one under qemu, each equal to the
# linux64 master's run of the FMI 2.0 FMUs to 1e-12.
unzip -q "$fmu/fmi3/scalar/FSMC.fmu" -d "$work/FSMC3"
unzip -q "$fmu/fmi3/scalar/Plant.fmu" -d "$work/Plant3"
check "FMI 3.0 release x86_64-linux: fmi3_host = linux64 master to 1e-12" \
  native_host fmi3_host "$work/FSMC3" "$work/Plant3" "$work/master.csv"
check "FMI 3.0 aarch64-linux under qemu: fmi3_host = linux64 master to 1e-12" \
  qemu_host fmi3_host "$work/FSMC3" "$work/Plant3" "$work/master.csv"

# ---- darwin64: built, never run -------------------------------------------------------------
dylib="$F/binaries/darwin64/FSMC.dylib"
lipo=$(cross_find_llvm_tool "" lipo)
objdump=$(cross_find_llvm_tool "" objdump)
llvm_nm=$(cross_find_llvm_tool "" nm)
archs=$("$lipo" -archs "$dylib")
check "darwin64: a universal binary of x86_64 and arm64 (it has: $archs)" \
  test "$(echo "$archs" | tr -s ' ' '\n' | grep . | sort | paste -sd ' ')" = "arm64 x86_64"
for arch in x86_64 arm64; do
  "$objdump" --macho --private-headers --arch="$arch" "$dylib" >"$work/headers.$arch"
  check "darwin64 $arch: a dylib (MH_DYLIB)" grep -qE '^\s*MH_MAGIC_64\s+\S+\s+\S+\s+\S+\s+DYLIB\b' "$work/headers.$arch"
  # LC_BUILD_VERSION: platform 1 (macOS), minos 11.0.
  minos=$(awk '/cmd LC_BUILD_VERSION/ { on = 1 } on && $1 == "minos" { print $2; exit }' "$work/headers.$arch")
  platform=$(awk '/cmd LC_BUILD_VERSION/ { on = 1 } on && $1 == "platform" { print $2; exit }' "$work/headers.$arch")
  check "darwin64 $arch: minimum macOS 11.0 (LC_BUILD_VERSION platform $platform minos $minos)" \
    test "$platform:$minos" = "1:11.0" -o "$platform:$minos" = "macos:11.0"
  awk '/cmd LC_LOAD_DYLIB|cmd LC_LOAD_WEAK_DYLIB|cmd LC_REEXPORT_DYLIB/ { on = 1; next } on && $1 == "name" { print $2; on = 0 }' \
    "$work/headers.$arch" | sort >"$work/dylibs.$arch"
  echo "darwin64 $arch links: $(tr '\n' ' ' <"$work/dylibs.$arch")"
  # libSystem, and libiconv (with its libcharset) that Rust's std links on Apple targets: all
  # three are part of macOS (/usr/lib, in the dyld shared cache).
  check "darwin64 $arch: links only macOS's own libSystem, libiconv, libcharset" \
    eval '[ -s "$work/dylibs.$arch" ] && ! grep -vxE "/usr/lib/(libSystem\.B|libiconv\.2|libcharset\.1)\.dylib" "$work/dylibs.$arch"'
  check "darwin64 $arch: links libSystem" grep -qx /usr/lib/libSystem.B.dylib "$work/dylibs.$arch"
  # The export trie is what dyld resolves dlsym against; Mach-O names carry a leading _.
  # Besides fmi2*, fmi3* and fsmc_*, zig's Mach-O linker exports three symbols of its own, and it
  # has no option to hide them (it ignores the exported-symbols list): the image's header
  # (__mh_dylib_header) and __dso_handle, both made by the linker for every image, and
  # compiler-rt's weak __isPlatformVersionAtLeast. Nothing else may be there.
  { cat "$work/symbols.linux64-default"; printf '%s\n' _mh_dylib_header __dso_handle \
    __isPlatformVersionAtLeast; } | sort >"$work/symbols.darwin64-expected"
  "$objdump" --macho --exports-trie --arch="$arch" "$dylib" |
    awk 'NR > 1 && $NF ~ /^_/ { print substr($NF, 2) }' | sort >"$work/symbols.darwin64-$arch"
  check "darwin64 $arch: exports the 34 fmi2*, 75 fmi3* and the fsmc_* functions, and the linker's 3 ($(wc -l <"$work/symbols.darwin64-$arch") symbols)" \
    cmp -s "$work/symbols.darwin64-$arch" "$work/symbols.darwin64-expected"
  # The symbol table agrees: every exported name is a defined global there, and no Rust
  # symbol (mangled _R... or _ZN...) is global (compiler-rt's are, unexported).
  "$llvm_nm" --extern-only --defined-only --arch="$arch" "$dylib" | awk '{ print $NF }' |
    sed 's/^_//' | sort >"$work/nm.darwin64-$arch"
  check "darwin64 $arch: llvm-nm: the exported names are defined globals, no Rust symbol is global" \
    eval '[ -z "$(comm -23 "$work/symbols.darwin64-expected" "$work/nm.darwin64-$arch")" ] && ! grep -qE "^(_R|_?_ZN)" "$work/nm.darwin64-$arch"'
done

echo "cross: $passed passed, $failed failed"
[ "$failed" = 0 ]
