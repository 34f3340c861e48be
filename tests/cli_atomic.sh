#!/bin/sh
# Failed builds, decodes and demos leave no file under the target name and leave an existing
# one byte-identical; a successful demo replaces its folder as a whole.
# Usage: sh cli_atomic.sh PATH/TO/hoct
NAME=atomic
APART=1 # bookkeeping outside T: the checks below list what T holds
. "$(dirname "$0")/lib_cli.sh"
# same FILE: FILE still holds what it held at the start
same() { cmp -s "$1" "$1.orig" || fail "$1 changed"; }
# no_strays: the folder holds only what it held (no temporary files left behind)
snapshot() { ls -A "$T" >"$W/list"; }
no_strays() {
  ls -A "$T" | diff "$W/list" - >"$W/diff" ||
    fail "after $1 the folder changed: $(tr '\n' ' ' <"$W/diff")"
}

printf 'precious hoct\n' >"$T/keep.hoct"; cp "$T/keep.hoct" "$T/keep.hoct.orig"
printf 'precious nrrd\n' >"$T/keep.nrrd"; cp "$T/keep.nrrd" "$T/keep.nrrd.orig"
mkdir "$T/demo"; printf 'old demo\n' >"$T/demo/marker"; cp "$T/demo/marker" "$W/marker.orig"
same_marker() { cmp -s "$T/demo/marker" "$W/marker.orig" || fail "$T/demo/marker changed"; }
printf 'not a volume at all' >"$T/garbage.nii.gz"
printf 'HOCT\r\n\032\nthis is not really a hoct file, only its magic' >"$T/garbage.hoct"
head -c 100 /dev/zero >"$T/short.raw"
snapshot

# failures before anything is written
expect 1 "$HOCT" build "$T/missing.nrrd" -u 1 -o "$T/keep.hoct"; same "$T/keep.hoct"
expect 1 "$HOCT" build "$T/missing.nrrd" -u 1 -o "$T/new.hoct"
expect 1 "$HOCT" build "$T/short.raw" --raw-dims 10,10,10 --raw-type uint16 -u 0 -o "$T/keep.hoct"
same "$T/keep.hoct"
expect 1 "$HOCT" build "$T/garbage.nii.gz" -u 0 -o "$T/new.hoct"
expect 1 "$HOCT" decode "$T/garbage.hoct" -o "$T/keep.nrrd"; same "$T/keep.nrrd"
expect 1 "$HOCT" decode "$T/garbage.hoct" -o "$T/new.nrrd"
expect 1 "$HOCT" decode "$T/missing.hoct" -o "$T/new.nhdr"
expect 1 "$HOCT" demo -o "$T/demo" --size 9 --mri "$T/garbage.nii.gz"
same_marker
[ "$(ls -A "$T/demo")" = marker ] || fail "failed demo changed $T/demo: $(ls -A "$T/demo")"
expect 1 "$HOCT" demo -o "$T/newdemo" --size 9 --mri "$T/garbage.nii.gz"
expect 1 "$HOCT" demo -o "$T/newdemo" --size 9 --mri "$T/missing.nii.gz"
grep -q 'missing.nii.gz' "$W/err" || fail "demo with a missing --mri does not name it: $(cat "$W/err")"
no_strays "the early failures"

# Does the pipeline work yet (phantom writer, reader, encoder)?
"$HOCT" phantom sphere -o "$T/probe.nrrd" --dims 9,9,9 >/dev/null 2>"$W/err" &&
  "$HOCT" build "$T/probe.nrrd" -u 0 -o "$T/probe.hoct" >/dev/null 2>>"$W/err"
probe=$?
rm -f "$T/probe.nrrd" "$T/probe.hoct" "$T/probe.raw"
if [ $probe -ne 0 ]; then
  if grep -q 'not built yet' "$W/err"; then
    echo "cli_atomic: the encoder or the NRRD writer is not built yet; late-failure checks skipped"
    [ "$fails" -eq 0 ] || exit 1
    exit 77
  fi
  fail "a 9^3 sphere does not build: $(cat "$W/err")"
else
  # late failures: the output cannot grow past 2 KiB (RLIMIT_FSIZE; SIGXFSZ ignored so that
  # write() fails with EFBIG instead of killing hoct)
  expect 0 "$HOCT" phantom random -o "$T/big.nrrd" --dims 40,40,40 --type uint16 --smooth 0
  snapshot
  limited() { (trap '' XFSZ; ulimit -f 4; "$@"); }
  expect 1 limited "$HOCT" build "$T/big.nrrd" -u 0 -o "$T/keep.hoct"; same "$T/keep.hoct"
  expect 1 limited "$HOCT" build "$T/big.nrrd" -u 0 -o "$T/new.hoct"
  no_strays "a build that could not write"
  expect 0 "$HOCT" build "$T/big.nrrd" -u 0 -o "$T/big.hoct"
  snapshot
  expect 1 limited "$HOCT" decode "$T/big.hoct" -o "$T/keep.nrrd"; same "$T/keep.nrrd"
  expect 1 limited "$HOCT" decode "$T/big.hoct" -o "$T/new.nrrd"
  expect 1 limited "$HOCT" decode "$T/big.hoct" -o "$T/new.nhdr"
  no_strays "a decode that could not write"
  # a damaged .hoct: truncated, and one byte flipped in the middle
  size=$(wc -c <"$T/big.hoct")
  head -c $((size / 2)) "$T/big.hoct" >"$T/cut.hoct"
  expect 1 "$HOCT" decode "$T/cut.hoct" -o "$T/keep.nrrd"; same "$T/keep.nrrd"
  grep -q 'cut.hoct' "$W/err" || fail "the truncated-file message does not name it: $(cat "$W/err")"
  expect 1 "$HOCT" info "$T/cut.hoct"
  rm -f "$T/cut.hoct"
  snapshot
  expect 1 limited "$HOCT" demo -o "$T/demo" --size 40 --mri none
  same_marker
  no_strays "a demo that could not write"
  # an interrupted demo (SIGTERM while it builds) leaves the old folder and no temporary one
  snapshot
  "$HOCT" demo -o "$T/demo" --size 160 --mri none >/dev/null 2>"$W/err" &
  pid=$!
  sleep 0.5
  kill -TERM $pid 2>/dev/null
  wait $pid
  rc=$?
  if [ $rc -eq 0 ]; then
    echo "note: the demo finished before SIGTERM arrived"
    rm -rf "$T/demo"; mkdir "$T/demo"; cp "$W/marker.orig" "$T/demo/marker"
  else
    [ $rc -eq 143 ] || fail "interrupted demo exited $rc, want 143 (SIGTERM): $(cat "$W/err")"
    grep -q 'interrupted' "$W/err" || fail "interrupted demo says: $(cat "$W/err")"
    same_marker
    no_strays "an interrupted demo"
  fi
  # an output that would overwrite the input is refused
  cp "$T/big.nrrd" "$T/same.nrrd"; cp "$T/same.nrrd" "$T/same.nrrd.orig"
  expect 2 "$HOCT" build "$T/same.nrrd" -u 0 -o "$T/same.nrrd"; same "$T/same.nrrd"
  cp "$T/big.hoct" "$T/same.nhdr"; cp "$T/same.nhdr" "$T/same.nhdr.orig"
  expect 2 "$HOCT" decode "$T/same.nhdr" -o "$T/same.nhdr"; same "$T/same.nhdr"
  # success replaces: the .hoct and the demo folder
  expect 0 "$HOCT" build "$T/big.nrrd" -u 4 -o "$T/keep.hoct"
  cmp -s "$T/keep.hoct" "$T/keep.hoct.orig" && fail "a successful build did not replace keep.hoct"
  expect 0 "$HOCT" demo -o "$T/demo" --size 17 --mri none
  [ -e "$T/demo/marker" ] && fail "a successful demo kept the old folder's marker"
  n=$(ls "$T/demo" | grep -c '\.hoct$')
  [ "$n" = 4 ] || fail "demo wrote $n .hoct files, want 4: $(ls "$T/demo")"
  ls -A "$T" | grep -q '^\.demo\.' && fail "demo left a temporary sibling: $(ls -A "$T")"
fi

if [ "$fails" -ne 0 ]; then
  echo "cli_atomic: $fails check(s) failed" >&2
  exit 1
fi
echo "cli_atomic: all checks passed"
