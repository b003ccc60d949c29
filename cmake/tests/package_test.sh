#!/usr/bin/env bash
# ctest package.deb: packages the build tree with cpack (what ci/package does, without building:
# cmake/CmkfCPack.cmake), checks the .deb's name, control fields and contents, extracts it into a
# scratch root with `dpkg -x` (what `apt install` unpacks, without touching the system), and runs
# the extracted program and a shipped model from outside the source tree, then builds and runs
# the consumer project and the plug-in example against the extracted tree with find_package(cmkf).
set -euo pipefail
build=$1 src=$2 work=$3 version=$4
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$work"; mkdir -p "$work"
arch=$(dpkg --print-architecture)
deb=$work/cpack/cmkf_${version}_${arch}.deb

t=$SECONDS
cpack --config "$build/CPackConfig.cmake" -G DEB -B "$work/cpack" > "$work/cpack.log" 2>&1 ||
  { cat "$work/cpack.log"; fail "cpack"; }
[ -f "$deb" ] || { ls "$work/cpack"; fail "no $(basename "$deb")"; }
echo "package: $(basename "$deb"), $(du -k "$deb" | cut -f1) KiB, cpack $((SECONDS - t)) s"

# Control fields: name, version, architecture, and the dependencies a consumer needs.
[ "$(dpkg-deb -f "$deb" Package)" = cmkf ] || fail "Package: $(dpkg-deb -f "$deb" Package)"
[ "$(dpkg-deb -f "$deb" Version)" = "$version" ] || fail "Version: $(dpkg-deb -f "$deb" Version)"
[ "$(dpkg-deb -f "$deb" Architecture)" = "$arch" ] || fail "Architecture"
[ -n "$(dpkg-deb -f "$deb" Maintainer)" ] || fail "no Maintainer"
depends=$(dpkg-deb -f "$deb" Depends)
has_dep() { echo "$depends" | tr ',|' '\n\n' | sed 's/(.*//; s/ //g' | grep -qx "$1"; }
for p in libeigen3-dev libfmt-dev nlohmann-json3-dev libtomlplusplus-dev libsuitesparse-dev \
         librandom123-dev libboost-dev; do
  has_dep "$p" || fail "Depends lacks $p: $depends"
done
if grep -q "^CMKF_WITH_MPI:BOOL=ON" "$build/CMakeCache.txt"; then
  has_dep libopenmpi-dev || fail "MPI build, Depends lacks libopenmpi-dev: $depends"
fi

# Contents: program, libraries, headers, CMake package, every shipped model, the docs.
dpkg-deb -c "$deb" | awk '{print $NF}' | sed 's|^\./|/|' > "$work/contents"
need() { grep -qE "^$1\$" "$work/contents" || fail "package lacks $1"; }
need /usr/bin/cmkf
need '/usr/lib(/[^/]+)?/libcmkf\.a'
need /usr/include/cmkf/cmkf.hpp
need /usr/include/cmkf/montecarlo/campaign.hpp
for f in cmkfConfig cmkfConfigVersion cmkfTargets FindSPQR; do
  need "/usr/lib(/[^/]+)?/cmake/cmkf/$f\\.cmake"
done
for m in "$src"/models/*.toml; do need "/usr/share/cmkf/models/$(basename "$m")"; done
need /usr/share/doc/cmkf/README.md
for d in "$src"/docs/*.md; do need "/usr/share/doc/cmkf/$(basename "$d")"; done

# The unpacked tree: nothing in the CMake package points into the build or source tree.
root=$work/root
dpkg -x "$deb" "$root"
cmakedir=$(dirname "$(find "$root/usr/lib" -path '*/cmake/cmkf/cmkfConfig.cmake')")
if grep -lE "$build|$src" "$cmakedir"/*.cmake; then fail "absolute build/source path above"; fi

# The program: statically linked against the suite's libraries, so only system libraries are
# needed; every one it links directly comes from a package that Depends names (dpkg-shlibdeps).
cmkf=$root/usr/bin/cmkf
if ldd "$cmkf" | grep -q "not found"; then ldd "$cmkf"; fail "unresolved libraries"; fi
if readelf -S "$cmkf" | grep -q "\.symtab"; then fail "usr/bin/cmkf is not stripped"; fi
if command -v dpkg-shlibdeps > /dev/null; then
  for so in $(objdump -p "$cmkf" | awk '/NEEDED/ {print $2}'); do
    path=$(ldd "$cmkf" | awk -v so="$so" '$1 == so {print $3}')
    pkg=$({ dpkg -S "$path" || dpkg -S "$(readlink -f "$path")"; } 2>/dev/null | head -1 |
          cut -d: -f1) || true
    [ -n "$pkg" ] || { echo "note: $path belongs to no package"; continue; }
    has_dep "$pkg" || fail "$so is in $pkg, which Depends lacks: $depends"
  done
fi
cd "$work"  # away from the source tree: the program needs nothing of it
"$cmkf" --version | tee "$work/version.txt"
grep -q "^cmkf $version " "$work/version.txt" || fail "--version does not say $version"
"$cmkf" show-scenario > "$work/scenario.toml" || fail "show-scenario"
[ -s "$work/scenario.toml" ] || fail "show-scenario printed nothing"
"$cmkf" campaign --quiet --threads 2 --scenario "$root/usr/share/cmkf/models/seed-planar.toml" \
  --runs 4 --set duration=60.0 --no-report --out "$work/campaign" > "$work/campaign.log" 2>&1 ||
  [ $? -eq 1 ] || { cat "$work/campaign.log"; fail "campaign on the installed model"; }
for f in campaign.json evidence.json; do [ -s "$work/campaign/$f" ] || fail "campaign: no $f"; done
echo "installed program: --version, show-scenario, campaign on share/cmkf/models: ok"

# Projects built with find_package(cmkf) against the unpacked /usr (as cmkf/tests/consumer/run.sh
# does against an install prefix); cmkf_DIR must be the unpacked package, not another install.
build_against() {  # build_against SOURCE_DIR BUILD_DIR
  cmake -S "$1" -B "$2" -DCMAKE_PREFIX_PATH="$root/usr" -DCMAKE_BUILD_TYPE=Release \
    > "$2.log" 2>&1 || { cat "$2.log"; fail "configure $1"; }
  grep -q "^cmkf_DIR:PATH=$cmakedir\$" "$2/CMakeCache.txt" || fail "$1: cmkf found elsewhere"
  cmake --build "$2" -j 2 >> "$2.log" 2>&1 || { cat "$2.log"; fail "build $1"; }
}
# With no CMAKE_PREFIX_PATH, CMake's default search of the system prefixes, re-rooted at the
# unpacked tree, finds the package: after `apt install` it is found with no path at all.
cmake -S "$src/cmkf/tests/consumer" -B "$work/consumer-default" -DCMAKE_FIND_ROOT_PATH="$root" \
  -DCMAKE_FIND_ROOT_PATH_MODE_PACKAGE=BOTH > "$work/consumer-default.log" 2>&1 ||
  { cat "$work/consumer-default.log"; fail "configure with the default search"; }
grep -q "^cmkf_DIR:PATH=$cmakedir\$" "$work/consumer-default/CMakeCache.txt" ||
  fail "the default search does not find the package"
t=$SECONDS
build_against "$src/cmkf/tests/consumer" "$work/consumer"
"$work/consumer/consumer" || fail "consumer"
echo "consumer: built and ran against the package, $((SECONDS - t)) s"
t=$SECONDS
ex=$src/examples/user-filter
build_against "$ex" "$work/user-filter"
"$work/user-filter/verify_my_filter" "$ex/tracking.toml" "$work/user-filter-out" --runs 40 \
  > "$work/user-filter.log" 2>&1 || { cat "$work/user-filter.log"; fail "user filter"; }
echo "user-filter example: built against the package and passed, $((SECONDS - t)) s"
