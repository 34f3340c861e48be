#!/bin/sh
# Installs the build into a temporary prefix and builds examples/ against the installed copy,
# once through find_package(hoct) (shared and static) and once through pkg-config, then runs
# each build: the installed headers, libraries and package files are complete.
#   install_example.sh BUILD_DIR SOURCE_DIR [EXTRA_C_FLAGS]
set -eu
build=$1 src=$2 flags=${3:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
cmake -S "$src/examples" -B "$tmp/ex" -DCMAKE_PREFIX_PATH="$tmp/prefix" \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" >/dev/null
cmake --build "$tmp/ex" >/dev/null
cd "$tmp"
"$tmp/ex/roundtrip" -u 2 -o shared.hoct --mesh shared.ply
"$tmp/ex/roundtrip_static" -u 0 -o static.hoct
test -s shared.hoct && test -s static.hoct && test -s shared.ply
# The shared build must load the installed libhoct.so, not one from the build tree.
ldd "$tmp/ex/roundtrip" | grep -q "$tmp/prefix/lib.*/libhoct.so" ||
  { echo "roundtrip does not use the installed libhoct.so"; ldd "$tmp/ex/roundtrip"; exit 1; }
pc=$(find "$tmp/prefix" -name hoct.pc)
PKG_CONFIG_PATH=$(dirname "$pc") cc $flags -std=c11 -o pc_roundtrip "$src/examples/roundtrip.c" \
  $(PKG_CONFIG_PATH=$(dirname "$pc") pkg-config --cflags --libs --static hoct) -lm
LD_LIBRARY_PATH=$(dirname "$(dirname "$pc")") ./pc_roundtrip -u 1 -o pc.hoct
echo "installed hoct: find_package (shared, static) and pkg-config builds ran"
