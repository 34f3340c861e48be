#!/bin/sh
# Sets up (Debian packages), builds, and runs `hoct demo` on its embedded default.
set -eu
cd "$(dirname "$0")/.."
sh scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$(nproc 2>/dev/null || echo 2)"
exec ./build/hoct demo "$@"
