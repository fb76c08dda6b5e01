#!/usr/bin/env bash
# Cross-builds the FMU binary (this crate's cdylib) for the platforms of the release FMUs.
#
#   bash tests/cross/build.sh [--probe] [PLATFORM...]
#
# PLATFORM is linux64, win64, darwin64 or aarch64-linux (default: all four). Each binary goes
# to $CROSS/binaries/<platform>/<file>, where `fsmc export --platforms ...` finds it
# ($CROSS = ${CARGO_TARGET_DIR:-target}/cross):
#   linux64        libfsmc.so     x86_64 Linux, glibc 2.17 or newer (cargo-zigbuild)
#   win64          fsmc.dll       x86_64 Windows (mingw-w64 gcc as linker)
#   darwin64       libfsmc.dylib  universal x86_64 + arm64 macOS 11 or newer (cargo-zigbuild,
#                                 llvm-lipo)
#   aarch64-linux  libfsmc.so     aarch64 Linux, glibc 2.17 or newer; FMI 2.0 has no folder
#                                 for it, so only the FMI 3.0 FMUs carry it (docs/platforms.md)
# --probe also builds, for each platform that a test can run here, a test build with
# `--features panic-probe` to $CROSS/probe/<platform>/ (never packed into an FMU), including
# linux64-default: this machine's own toolchain, as `cargo build --release` builds the
# default FMUs.
#
# Debian's rustc-web rebuilds the standard library for each target from rust-web-src
# (-Zbuild-std; RUSTC_BOOTSTRAP=1 allows that flag on a stable compiler), so no target needs a
# download from outside the package registries. Toolchains: bash tests/cross/setup.sh.
# The main build (target/release) is not touched: every build here uses $CROSS as its
# target directory. Each build prints its duration.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
cross="${CARGO_TARGET_DIR:-$root/target}/cross"
venv="$cross/venv"
. tests/setup/needs.sh
. tests/cross/needs.sh

probe=0
platforms=()
for arg in "$@"; do
  case $arg in
    --probe) probe=1 ;;
    linux64 | win64 | darwin64 | aarch64-linux) platforms+=("$arg") ;;
    *)
      echo "tests/cross/build.sh: unknown argument \"$arg\" (platforms: linux64 win64 darwin64 aarch64-linux; --probe)" >&2
      exit 2
      ;;
  esac
done
[ ${#platforms[@]} -gt 0 ] || platforms=(linux64 win64 darwin64 aarch64-linux)

mapfile -t missing < <(cross_missing_packages)
if [ ${#missing[@]} -gt 0 ] || [ ! -x "$venv/bin/cargo-zigbuild" ]; then
  echo "tests/cross/build.sh: missing ${missing[*]:-} ${venv}/bin/cargo-zigbuild: run bash tests/cross/setup.sh" >&2
  exit 1
fi

# Debian's rustc and cargo (1.96) before rustup's; cargo-zigbuild and zig from the venv.
build_path="$venv/bin:/usr/bin:$PATH"
rustc_web=(env PATH="$build_path" RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1
  CARGO_TARGET_DIR="$cross" CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER=x86_64-w64-mingw32-gcc-posix)
build_std=(--release --lib -Zbuild-std=std,panic_unwind)

durations=()
timed() { # label command...
  local label=$1 start=$SECONDS
  shift
  printf '\n--> %s\n' "$label"
  nice -n 10 "$@"
  durations+=("$(printf '%6d s  %s' $((SECONDS - start)) "$label")")
  printf '    (%s: %d s)\n' "$label" $((SECONDS - start))
}
# Copies a build's output to $cross/<kind>/<platform>/<file>.
collect() { # from kind platform
  mkdir -p "$cross/$2/$3"
  cp "$1" "$cross/$2/$3/"
  echo "    -> $cross/$2/$3/$(basename "$1")"
}
features() { # probe?
  [ "$1" = 1 ] && echo "--features=panic-probe" || true
}

# cargo build with rustc-web, or cargo zigbuild (a target may carry a glibc suffix: .2.17).
# Both set `built` to the library the build wrote.
built=""
build_cargo() { # kind target file
  local kind=$1 target=$2 file=$3 is_probe=0
  [ "$kind" = probe ] && is_probe=1
  # shellcheck disable=SC2046
  timed "$kind $target" "${rustc_web[@]}" /usr/bin/cargo build -p fsmc-fmu "${build_std[@]}" \
    $(features $is_probe) --target "$target"
  built="$cross/$target/release/$file"
}
build_zig() { # kind target file [env...]
  local kind=$1 target=$2 file=$3 is_probe=0
  shift 3
  [ "$kind" = probe ] && is_probe=1
  # shellcheck disable=SC2046
  timed "$kind $target" "${rustc_web[@]}" "$@" "$venv/bin/cargo-zigbuild" zigbuild \
    -p fsmc-fmu "${build_std[@]}" $(features $is_probe) --target "$target"
  built="$cross/${target%.2.*}/release/$file"
}

for platform in "${platforms[@]}"; do
  kinds=(binaries)
  [ $probe = 1 ] && [ "$platform" != darwin64 ] && kinds+=(probe)
  for kind in "${kinds[@]}"; do
    case $platform in
      win64)
        build_cargo "$kind" x86_64-pc-windows-gnu fsmc.dll
        collect "$built" "$kind" win64
        ;;
      linux64)
        build_zig "$kind" x86_64-unknown-linux-gnu.2.17 libfsmc.so
        collect "$built" "$kind" linux64
        ;;
      aarch64-linux)
        build_zig "$kind" aarch64-unknown-linux-gnu.2.17 libfsmc.so
        collect "$built" "$kind" aarch64-linux
        ;;
      darwin64)
        # Zig's Mach-O linker ignores the exported-symbols list rustc passes, so every
        # global symbol would be exported: hidden visibility for everything that is not
        # #[no_mangle] extern "C" leaves only fmi2* and fsmc_* (tests/cross/run.sh checks).
        # The minimum macOS is 11.0 (the first with arm64); strip needs Apple's tools.
        slices=()
        for arch in x86_64 aarch64; do
          triple=$arch-apple-darwin
          var=CARGO_TARGET_$(echo "$triple" | tr 'a-z-' 'A-Z_')_RUSTFLAGS
          build_zig "$kind" "$triple" libfsmc.dylib \
            MACOSX_DEPLOYMENT_TARGET=11.0 CARGO_PROFILE_RELEASE_STRIP=false \
            "$var=-Zdefault-visibility=hidden"
          slices+=("$built")
        done
        lipo=$(cross_find_llvm_tool "" lipo)
        mkdir -p "$cross/binaries/darwin64"
        "$lipo" -create "${slices[@]}" -output "$cross/binaries/darwin64/libfsmc.dylib"
        echo "    -> $cross/binaries/darwin64/libfsmc.dylib (universal: ${slices[*]})"
        ;;
    esac
  done
done

# The default FMUs' binary, built like `cargo build --release` but with the probe, in a
# target directory of its own.
if [ $probe = 1 ] && printf '%s\n' "${platforms[@]}" | grep -qx linux64; then
  host=$(rustc -vV | sed -n 's/^host: //p')
  timed "probe $host (this machine's cargo, as the default FMUs)" \
    env CARGO_TARGET_DIR="$cross/default" cargo build --release -p fsmc-fmu --features=panic-probe \
    --target "$host"
  collect "$cross/default/$host/release/libfsmc.so" probe linux64-default
fi

printf '\nCross build durations:\n'
printf '%s\n' "${durations[@]}"
