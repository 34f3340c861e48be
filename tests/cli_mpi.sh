#!/bin/sh
# hoct-mpi build under mpirun: 1 to 4 processes (oversubscribed on this machine) write the
# same bytes as hoct build (and hoct build --memory), on phantoms of three types with several
# slabs of chunks (more processes than slabs too), a gzip input, few values present, float32
# at u > 0, and a shared scan; a truncated input makes every process exit non-zero with the
# failing process's message, and leaves no output and no scratch file; an existing output
# is kept. Skipped with a message where hoct-mpi or mpirun is absent, except under
# HOCT_REQUIRE_DATA=1 (CI installs Open MPI).
# Usage: sh cli_mpi.sh PATH/TO/hoct
NAME=mpi
. "$(dirname "$0")/lib_cli.sh"

MPI=$(dirname "$HOCT")/hoct-mpi
if [ ! -x "$MPI" ] || ! command -v mpirun >/dev/null 2>&1; then
  if [ "${HOCT_REQUIRE_DATA:-0}" = 1 ]; then
    echo "FAIL: hoct-mpi or mpirun is missing and HOCT_REQUIRE_DATA=1" >&2
    exit 1
  fi
  echo "skip: hoct-mpi or mpirun is absent (Debian: libopenmpi-dev openmpi-bin)"
  exit 0
fi
# root (CI) needs Open MPI's consent; no network: the loopback and shared memory only
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none
export OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_MCA_plm_rsh_agent=false
# Under AddressSanitizer, Open MPI's own allocations (its components, dlopen'ed) show as
# leaks at exit: the MPI processes run without the leak check; the library code they share
# with hoct build --memory is leak-checked by test_bounded.
case "${ASAN_OPTIONS:-}" in
  *detect_leaks=1*) export ASAN_OPTIONS="$(echo "$ASAN_OPTIONS" | sed 's/detect_leaks=1/detect_leaks=0/')" ;;
esac
run() { timeout 300 mpirun --oversubscribe -np "$@"; }

# same: FILE U NPS [options]: hoct-mpi on each of NPS processes equals hoct build
same() {
  f=$1; u=$2; nps=$3; shift 3
  expect 0 "$HOCT" build "$f" -u "$u" -o "$T/one.hoct" "$@"
  for np in $nps; do
    expect 0 run "$np" "$MPI" build "$f" -u "$u" -o "$T/mpi.hoct" "$@"
    cmp -s "$T/one.hoct" "$T/mpi.hoct" || fail "$(basename "$f") u=$u $* on $np processes: not the same bytes"
  done
}

expect 0 "$HOCT" phantom random -o "$T/r.nhdr" --dims 150,131,200 --type uint16
expect 0 "$HOCT" phantom shepp-logan -o "$T/s.nrrd" --dims 130,97,140 --type int16 --gzip
expect 0 "$HOCT" phantom shepp-logan -o "$T/f.nrrd" --dims 100,97,130 --type float32
expect 0 "$HOCT" phantom marschner-lobb -o "$T/m.nrrd" --dims 129,70,129 --type uint8
same "$T/r.nhdr" 4 "1 2 3 4"
same "$T/r.nhdr" 0 "2"
same "$T/r.nhdr" 16 "3" --q 5
same "$T/s.nrrd" 0 "2 4"
same "$T/s.nrrd" 4 "3"
same "$T/f.nrrd" 0.5 "2"
same "$T/m.nrrd" 1 "2 4" --threads 2
expect 0 "$HOCT" build "$T/s.nrrd" -u 4 -o "$T/one.hoct"
expect 0 "$HOCT" build "$T/s.nrrd" -u 4 -o "$T/bnd.hoct" --memory 64MiB
cmp -s "$T/one.hoct" "$T/bnd.hoct" || fail "hoct build --memory: not the same bytes"
if [ -e "$DATA/stent/stent.nhdr" ]; then
  same "$DATA/stent/stent.nhdr" 0 "3"
elif [ "${HOCT_REQUIRE_DATA:-0}" = 1 ]; then
  fail "shared scan $DATA/stent/stent.nhdr is missing and HOCT_REQUIRE_DATA=1"
else
  echo "skip: shared scan $DATA/stent/stent.nhdr is absent"
fi

# a truncated input: every process fails, with the failing one's message; nothing is left
head -c 4000000 "$T/r.raw" >"$T/t.raw"
sed 's/r\.raw/t.raw/' "$T/r.nhdr" >"$T/t.nhdr"
mkdir "$T/o"
run 3 "$MPI" build "$T/t.nhdr" -u 4 -o "$T/o/t.hoct" >"$T/out" 2>"$T/err"
[ $? != 0 ] || fail "a truncated input: mpirun exited 0"
grep -q "t.nhdr\|t.raw" "$T/err" && grep -q "truncated" "$T/err" || fail "a truncated input: no message naming it: $(head -c 400 "$T/err")"
[ -z "$(ls -A "$T/o")" ] || fail "a truncated input left files: $(ls -A "$T/o")"
echo keep >"$T/o/keep.hoct"
run 2 "$MPI" build "$T/t.nhdr" -u 4 -o "$T/o/keep.hoct" >"$T/out" 2>"$T/err"
[ "$(cat "$T/o/keep.hoct")" = keep ] || fail "a failed build changed the existing output"
[ "$(ls -A "$T/o")" = keep.hoct ] || fail "a failed build left files: $(ls -A "$T/o")"
# usage
run 1 "$MPI" build "$T/r.nhdr" -o "$T/x.hoct" >"$T/out" 2>"$T/err"
[ $? = 2 ] || fail "hoct-mpi build without -u: want exit 2"

[ "$fails" = 0 ] || { echo "cli_mpi: $fails check(s) failed" >&2; exit 1; }
echo "cli_mpi: all checks passed"
