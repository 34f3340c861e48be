#!/bin/sh
# Interruptions, leftovers and concurrent writers (issue 14, defects 8 and 9):
#  - SIGTERM during `hoct surface --store` (which writes a mesh and adds a section to the .hoct) at
#    several moments: either the command finished (exit 0, mesh and section there) or it was
#    interrupted (exit 143, no mesh, the .hoct byte for byte as before, no temporary left);
#    never a finished command reported as failed, never a new file from an interrupted one.
#  - Temporaries left by kill -9 (.NAME.hoct-tmp-XXXXXX, files and folders) are removed by the
#    next write to the same target; one that a live writer holds (its flock) is not; an old
#    folder left aside (.NAME.hoct-old-XXXXXX) with its target missing is put back.
#  - Concurrent `hoct surface --store` runs adding different isovalues to one .hoct lose none.
# Usage: sh cli_signals.sh PATH/TO/hoct
NAME=signals
. "$(dirname "$0")/lib_cli.sh"
command -v flock >/dev/null 2>&1 || { echo "skip: flock (util-linux) is not installed"; exit 77; }
strays() { ls -A "$1" | grep -E '\.hoct-(tmp|old)-' || true; }

expect 0 "$HOCT" phantom marschner-lobb -o "$T/ml.nrrd" --dims 160,160,160
expect 0 "$HOCT" build "$T/ml.nrrd" -u 2 -o "$T/ml.hoct"
cp "$T/ml.hoct" "$T/ml.orig"

# ---- SIGTERM at several moments --------------------------------------------------------
interrupted=0 finished=0
for delay in 0.05 0.2 0.4 0.7 1.0 1.5 2.5; do
  cp "$T/ml.orig" "$T/ml.hoct"
  rm -f "$T/m.ply"
  "$HOCT" surface "$T/ml.hoct" --iso 128 -o "$T/m.ply" --store >/dev/null 2>"$W/err" &
  pid=$!
  sleep "$delay"
  kill -TERM $pid 2>/dev/null
  wait $pid
  rc=$?
  if [ $rc -eq 0 ]; then
    finished=$((finished + 1))
    [ -s "$T/m.ply" ] || fail "delay $delay: finished but no mesh"
    "$HOCT" info "$T/ml.hoct" --json >"$W/out" 2>/dev/null || fail "delay $delay: .hoct unreadable"
    json "len(j['surfaces']) == 1"
  else
    interrupted=$((interrupted + 1))
    [ $rc -eq 143 ] || fail "delay $delay: exited $rc, want 0 or 143: $(cat "$W/err")"
    [ -e "$T/m.ply" ] && fail "delay $delay: interrupted, but the mesh was written"
    cmp -s "$T/ml.hoct" "$T/ml.orig" || fail "delay $delay: interrupted, but the .hoct changed"
  fi
  s=$(strays "$T"); [ -z "$s" ] || fail "delay $delay (exit $rc): temporaries left: $s"
done
[ $interrupted -gt 0 ] || fail "no run was interrupted (all $finished finished first)"
echo "SIGTERM: $interrupted interrupted, $finished finished"

# ---- leftovers of kill -9 ----------------------------------------------------------------
cp "$T/ml.orig" "$T/ml.hoct"
: >"$T/.ml.hoct.hoct-tmp-dead01"                  # a dead writer's: removed
: >"$T/.ml.hoct.hoct-tmp-live01"                  # a live writer's (flocked): kept
: >"$T/.ml.hoct.hoct-tmp-toolong"                 # not our name: kept
: >"$T/.other.hoct.hoct-tmp-dead02"               # another target's: kept
flock "$T/.ml.hoct.hoct-tmp-live01" sleep 30 &
holder=$!
sleep 0.3
expect 0 "$HOCT" build "$T/ml.nrrd" -u 2 -o "$T/ml.hoct"
[ -e "$T/.ml.hoct.hoct-tmp-dead01" ] && fail "a dead writer's temporary was not removed"
[ -e "$T/.ml.hoct.hoct-tmp-live01" ] || fail "a live writer's temporary was removed"
[ -e "$T/.ml.hoct.hoct-tmp-toolong" ] || fail "a file not named as ours was removed"
[ -e "$T/.other.hoct.hoct-tmp-dead02" ] || fail "another target's temporary was removed"
kill $holder 2>/dev/null; wait $holder 2>/dev/null
rm -f "$T/.ml.hoct.hoct-tmp-"* "$T/.other.hoct.hoct-tmp-dead02"
# a brick folder: a dead writer's temporary folder (with files in it) goes
mkdir -p "$T/.br.hoct-tmp-dead03/sub" && : >"$T/.br.hoct-tmp-dead03/brick_000000.nrrd"
: >"$T/.br.hoct-tmp-dead03/sub/x"
expect 0 "$HOCT" cut "$T/ml.hoct" --budget 1MiB --bricks "$T/br" -o "$T/cut.json"
[ -e "$T/.br.hoct-tmp-dead03" ] && fail "a dead writer's temporary folder was not removed"
[ -d "$T/br" ] || fail "no brick folder"
# killed between moving the old folder aside and the new one in: the old one comes back
# first (then the write replaces it as asked)
mv "$T/br" "$T/.br.hoct-old-dead04"
expect 0 "$HOCT" cut "$T/ml.hoct" --budget 1MiB --bricks "$T/br" -o "$T/cut.json"
[ -d "$T/br" ] || fail "no brick folder after the old one was put back"
s=$(strays "$T"); [ -z "$s" ] || fail "temporaries left after the brick writes: $s"

# ---- concurrent writers ------------------------------------------------------------------
expect 0 "$HOCT" phantom sphere -o "$T/s.nrrd" --dims 64,64,64
lost=0
for trial in 1 2 3; do
  expect 0 "$HOCT" build "$T/s.nrrd" -u 1 -o "$T/s.hoct"
  pids=""
  for iso in 900 920 940 960 980 1000; do
    "$HOCT" surface "$T/s.hoct" --iso $iso -o /dev/null --store >/dev/null 2>>"$W/cerr" &
    pids="$pids $!"
  done
  for p in $pids; do wait $p || fail "trial $trial: a concurrent surface failed: $(cat "$W/cerr")"; done
  "$HOCT" info "$T/s.hoct" --json >"$W/out" || fail "trial $trial: .hoct unreadable"
  n=$("$PY" -c 'import json,sys; print(len(json.load(open(sys.argv[1]))["surfaces"]))' "$W/out")
  [ "$n" = 6 ] || { fail "trial $trial: $n of 6 surfaces stored"; lost=$((lost + 6 - n)); }
done
echo "concurrent writers: 3 trials of 6, $lost lost"

[ "$fails" -eq 0 ] || exit 1
echo "signals: all checks passed"
