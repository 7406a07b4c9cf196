#!/usr/bin/env bash
# Installs the controller's C library as a package: the header, the static library as
# libdsr_controller.a, a pkg-config file (lib/pkgconfig/dsr_controller.pc) and a CMake
# package (lib/cmake/dsr_controller/: find_package(dsr_controller 1.0) gives the
# imported target dsr_controller::dsr_controller). Both are relocatable (paths relative
# to the installed files) and carry the link flags the library needs, so no consumer
# hard-codes them (docs/C-API.md, "Integration kit").
#
#   controller-ffi/pkg/install.sh --prefix DIR [--lib PATH] [--target TRIPLE]
#
# --lib: the built libcontroller_ffi.a (default: target/release/ of the workspace).
# --target: the Rust target it was built for (default: the host). On a hosted target the
# system libraries Rust's std needs (its panic runtime) are asked from rustc itself
# (`--print native-static-libs` of an empty std staticlib: what the library links besides
# itself); a bare-metal library (`*-none-*`) needs none.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
prefix="" lib="$root/target/release/libcontroller_ffi.a" target=host
while [ $# -gt 0 ]; do
  case $1 in
    --prefix) prefix=$2; shift 2 ;;
    --lib) lib=$2; shift 2 ;;
    --target) target=$2; shift 2 ;;
    *) echo "usage: $0 --prefix DIR [--lib PATH] [--target TRIPLE]" >&2; exit 2 ;;
  esac
done
[ -n "$prefix" ] || { echo "$0: --prefix DIR is required" >&2; exit 2; }
[ -f "$lib" ] || { echo "$0: no library at $lib (cargo build --release -p controller-ffi)" >&2; exit 1; }
header="$root/controller-ffi/include/dsr_controller.h"
ver() { awk -v k="DSR_VERSION_$1" '$1 == "#define" && $2 == k { sub(/u$/, "", $3); print $3 }' "$header"; }
version="$(ver MAJOR).$(ver MINOR).$(ver PATCH)"
[[ $version =~ ^[0-9]+\.[0-9]+\.[0-9]+$ ]] || { echo "$0: no version in $header" >&2; exit 1; }

case $target in
  host)
    probe=$(mktemp -d)
    trap 'rm -rf "$probe"' EXIT
    : > "$probe/probe.rs"
    libs=$("${RUSTC:-rustc}" --crate-type staticlib --crate-name probe --print native-static-libs \
      "$probe/probe.rs" -o "$probe/libprobe.a" 2>&1 | sed -n 's/.*native-static-libs: //p')
    [ -n "$libs" ] || { echo "$0: rustc printed no native-static-libs" >&2; exit 1; }
    pointer=$(( $(getconf LONG_BIT) / 8 ))
    ;;
  *-none*|*-none-*)
    libs=""
    case $target in aarch64-*|x86_64-*|riscv64*) pointer=8 ;; *) pointer=4 ;; esac
    ;;
  *) echo "$0: --target $target: a hosted cross target needs its own native libraries; not supported" >&2; exit 2 ;;
esac
cmake_libs=$(for l in $libs; do printf '%s;' "${l#-l}"; done)
cmake_libs=${cmake_libs%;}

mkdir -p "$prefix/include" "$prefix/lib/pkgconfig" "$prefix/lib/cmake/dsr_controller"
prefix=$(cd "$prefix" && pwd)
install -m 644 "$header" "$prefix/include/dsr_controller.h"
# Only the C API is global in the installed library (docs/C-API.md, "Symbols"): the Rust
# archive also defines thousands of global symbols (core, std, compiler-builtins: memcpy,
# __aeabi_*, ...) that could clash with the application's or its C library's. One
# relocatable object (partial link of every member), every defined symbol but dsr_* made
# local, archived again. LLVM's objcopy and ar: GNU ar and nm load the system's LLVMgold
# plugin, which cannot read the bitcode sections of this rustc's objects.
objcopy=$(command -v llvm-objcopy-22 || command -v llvm-objcopy)
ar=$(command -v llvm-ar-22 || command -v llvm-ar)
nm=$(command -v llvm-nm-22 || command -v llvm-nm)
case $target in
  host) partial=(ld -r) ;;
  sparc-*) partial=(sparc64-linux-gnu-ld -m elf32_sparc -r) ;;
  *) partial=("$(command -v ld.lld-22 || command -v ld.lld)" -r) ;;
esac
work=$(mktemp -d)
trap 'rm -rf "$work" ${probe:+"$probe"}' EXIT
"${partial[@]}" --whole-archive "$lib" -o "$work/dsr_controller.o"
"$nm" -g --defined-only "$work/dsr_controller.o" | awk '$3 ~ /^dsr_/ { print $3 }' > "$work/keep"
[ -s "$work/keep" ] || { echo "$0: no dsr_ symbol in $lib" >&2; exit 1; }
localized=$("$nm" -g --defined-only "$work/dsr_controller.o" | awk 'NF == 3 && $3 !~ /^dsr_/' | wc -l)
"$objcopy" --keep-global-symbols="$work/keep" "$work/dsr_controller.o"
"$ar" rcs "$work/libdsr_controller.a" "$work/dsr_controller.o"
others=$("$nm" -g --defined-only "$work/libdsr_controller.a" | awk 'NF == 3 && $3 !~ /^dsr_/' | wc -l)
[ "$others" -eq 0 ] || { echo "$0: $others global symbols besides dsr_* remain" >&2; exit 1; }
# Written whole: temp file, then rename.
install -m 644 "$work/libdsr_controller.a" "$prefix/lib/.libdsr_controller.a.tmp"
mv -f "$prefix/lib/.libdsr_controller.a.tmp" "$prefix/lib/libdsr_controller.a"
subst() { # subst TEMPLATE OUT
  sed -e "s|@VERSION@|$version|g" -e "s|@VERSION_MAJOR@|${version%%.*}|g" \
    -e "s|@NATIVE_LIBS@|$libs|g" -e "s|@CMAKE_LIBS@|$cmake_libs|g" \
    -e "s|@TARGET@|$target|g" -e "s|@POINTER_BYTES@|$pointer|g" "$1" > "$2.tmp"
  mv -f "$2.tmp" "$2"
}
subst "$here/dsr_controller.pc.in" "$prefix/lib/pkgconfig/dsr_controller.pc"
subst "$here/dsr_controllerConfig.cmake.in" "$prefix/lib/cmake/dsr_controller/dsr_controllerConfig.cmake"
subst "$here/dsr_controllerConfigVersion.cmake.in" "$prefix/lib/cmake/dsr_controller/dsr_controllerConfigVersion.cmake"
echo "dsr_controller $version ($target) installed in $prefix: $(wc -l < "$work/keep") global symbols, all dsr_* ($localized others made local); link flags: -ldsr_controller${libs:+ $libs}"
