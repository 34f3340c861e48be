#!/bin/sh
# Paper Fig. 6 with hoct's CPU renderer: cthead (lossless), the skull surface at 1500 inside the
# translucent head (ct-skin), hybrid, 512 x 512 from the front, through the full-resolution cut
# and the 8, 4 and 2 MiB cuts around the teeth: the images, each one's PSNR and SSIM against
# the full-resolution image, its texture bytes, polygons and frame time.
# Usage: [HOCT_BUILD=build-folder] sh scripts/fig6.sh [OUT_DIR (default docs/images)] [THREADS]
# Writes OUT_DIR/fig6_full.png, fig6_8MiB.png, fig6_4MiB.png, fig6_2MiB.png and fig6.md.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/docs/images}
threads=${2:-$(nproc)}
build=${HOCT_BUILD:-$root/build-bench}  # an existing build folder may be given
[ -f "$build/CMakeCache.txt" ] || cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j2 --target bench_render >/dev/null
mkdir -p "$out"
"$build/bench/bench_render" --fig6 "$out" --runs 3 --threads "$threads"
echo "wrote $out/fig6_*.png and $out/fig6.md"
