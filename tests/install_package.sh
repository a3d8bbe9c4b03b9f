#!/usr/bin/env bash
# ctest install_package: installs the build tree into a temporary prefix, then builds
# examples/play_to_pc2 against the INSTALLED package three ways (CMake find_package with
# motex::motex, with motex::motex_static, and a pkg-config command line) and checks that each
# writes the same PC2 bytes as the installed `motex synth` with the same seed and frame count.
# Also checks the installed layout, the SONAME and that libmotex.so exports only motex::api.
#   install_package.sh BUILD_DIR SOURCE_DIR CXX_COMPILER LIBDIR (CMAKE_INSTALL_LIBDIR)
set -euo pipefail
build=$1 src=$2 cxx=$3 libdir=$4
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
p=$t/prefix
fail() { echo "install_package: FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$p" >"$t/install.log" || { cat "$t/install.log"; fail "cmake --install"; }
for f in bin/motex bin/motexd include/motex/motex.h include/motex/version.h "$libdir/libmotex.so" "$libdir/libmotex.a" \
         "$libdir/cmake/motex/motexConfig.cmake" "$libdir/cmake/motex/motexConfigVersion.cmake" \
         "$libdir/cmake/motex/motexTargets.cmake" "$libdir/pkgconfig/motex.pc"; do
    [[ -e $p/$f ]] || fail "not installed: $f"
done
soname=$(readelf -d "$p/$libdir/libmotex.so" | sed -n 's/.*(SONAME).*\[\(.*\)\]/\1/p')
[[ $soname =~ ^libmotex\.so\.[0-9]+(\.[0-9]+)?$ ]] || fail "SONAME is '$soname'"
[[ -e $p/$libdir/$soname ]] || fail "no $soname next to libmotex.so"
# The ABI is the public API: no engine (motex:: but not motex::api::) symbol is exported.
leaked=$(nm -DC --defined-only "$p/$libdir/libmotex.so" | grep ' motex::' | grep -v ' motex::api::' || true)
[[ -z $leaked ]] || fail "engine symbols exported by libmotex.so: $(echo "$leaked" | head -5)"
api=$(nm -DC --defined-only "$p/$libdir/libmotex.so" | grep -c ' motex::api::' || true)
echo "installed into $p: SONAME $soname, $api motex::api symbols exported, none of the engine"

# A demo texture and the reference PC2 from the installed CLI.
"$p/bin/motex" demo flag -o "$t/flag" >/dev/null 2>&1
"$p/bin/motex" build "$t/flag" -o "$t/flag.mtex" >/dev/null 2>"$t/build.log" || { cat "$t/build.log"; fail "motex build"; }
seed=11 frames=500
# --space world: libmotex's positions are the texture's (world space, as motexd streams them);
# `motex synth` writes the mesh's local space by default, the same bytes for this demo (no node
# transform), not for a glTF source with one (README "Blender").
"$p/bin/motex" synth "$t/flag.mtex" --seed $seed --frames $frames --space world -o "$t/expected.pc2"

check() {   # check NAME PROGRAM: runs it and compares its PC2 with motex synth's
    "$2" "$t/flag.mtex" $seed $frames "$t/$1.pc2" >/dev/null
    cmp "$t/expected.pc2" "$t/$1.pc2" || fail "$1: PC2 differs from motex synth's"
    echo "$1: $(stat -c %s "$t/$1.pc2") bytes, equal to motex synth --seed $seed --frames $frames"
}

# 1. CMake, shared (the default), as a separate project.
cmake -S "$src/examples/play_to_pc2" -B "$t/ex" -DCMAKE_PREFIX_PATH="$p" -DCMAKE_CXX_COMPILER="$cxx" \
    -DCMAKE_BUILD_TYPE=Release >"$t/ex.log" 2>&1 || { cat "$t/ex.log"; fail "configure the example"; }
cmake --build "$t/ex" >>"$t/ex.log" 2>&1 || { cat "$t/ex.log"; fail "build the example"; }
# ldd's output is read whole first: under pipefail, `ldd | grep -q` fails when grep exits
# before ldd has written everything (SIGPIPE), which made this check flaky.
deps=$(ldd "$t/ex/play_to_pc2")
grep -q "$soname" <<<"$deps" || fail "the example does not load $soname: $deps"
check find_package "$t/ex/play_to_pc2"

# 2. CMake, the static archive.
cmake -S "$src/examples/play_to_pc2" -B "$t/exs" -DCMAKE_PREFIX_PATH="$p" -DCMAKE_CXX_COMPILER="$cxx" \
    -DCMAKE_BUILD_TYPE=Release -DPLAY_TO_PC2_STATIC=ON >"$t/exs.log" 2>&1 || { cat "$t/exs.log"; fail "configure static"; }
cmake --build "$t/exs" >>"$t/exs.log" 2>&1 || { cat "$t/exs.log"; fail "build the example (static)"; }
deps=$(ldd "$t/exs/play_to_pc2")
! grep -q libmotex <<<"$deps" || fail "the static example loads libmotex.so: $deps"
check find_package_static "$t/exs/play_to_pc2"

# 3. pkg-config, one command line (README "Use the library").
export PKG_CONFIG_PATH=$p/$libdir/pkgconfig
# shellcheck disable=SC2046
"$cxx" -std=c++17 -O2 "$src/examples/play_to_pc2/main.cpp" -o "$t/pc" $(pkg-config --cflags --libs motex) \
    || fail "pkg-config build"
LD_LIBRARY_PATH=$p/$libdir check pkg_config "$t/pc"
echo "install_package: ok"
