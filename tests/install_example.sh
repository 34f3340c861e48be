#!/bin/sh
# Installs the build into a temporary prefix and builds examples/ against the installed copy,
# once through find_package(hoct) (shared and static) and through pkg-config (shared, and
# libhoct.a with only what hoct.pc names besides), then runs each build: the installed headers,
# libraries and package files are complete and carry the dependencies. Also: the installed
# hoct runs, and its man page is in share/man/man1.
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
# The static builds hold the library: no libhoct.so, and every dependency came from the
# package files (find_dependency in hoctConfig.cmake; Requires.private and Libs.private).
libdir=$(dirname "$(dirname "$pc")")
if ldd "$tmp/ex/roundtrip_static" | grep -q libhoct.so; then
  echo "roundtrip_static links libhoct.so"; exit 1
fi
PKG_CONFIG_PATH=$(dirname "$pc") cc $flags -std=c11 -o pc_static "$src/examples/roundtrip.c" \
  $(PKG_CONFIG_PATH=$(dirname "$pc") pkg-config --cflags hoct) \
  $(PKG_CONFIG_PATH=$(dirname "$pc") pkg-config --libs --static hoct | sed "s|-lhoct|$libdir/libhoct.a|")
if ldd ./pc_static | grep -q libhoct.so; then echo "pc_static links libhoct.so"; exit 1; fi
./pc_static -u 0 -o pc_static.hoct --mesh pc_static.ply
test -s pc_static.hoct && test -s pc_static.ply
# the program and its manual page
"$tmp/prefix/bin/hoct" --version | grep -q '^hoct ' || { echo "the installed hoct does not run"; exit 1; }
cmp "$tmp/prefix/share/man/man1/hoct.1" "$src/docs/hoct.1" ||
  { echo "share/man/man1/hoct.1 is not installed"; exit 1; }
echo "installed hoct: find_package (shared, static) and pkg-config (shared, static) builds ran; hoct and hoct.1 installed"
