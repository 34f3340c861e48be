#!/bin/sh
# A progress line in surface, decode and cut when stderr is a terminal (issue 15), run under
# util-linux's script(1) for a terminal: each names its steps, clears the line before the
# report and before an error message; without a terminal nothing of it is written.
# Usage: sh cli_progress.sh PATH/TO/hoct
NAME=progress
. "$(dirname "$0")/lib_cli.sh"
command -v script >/dev/null 2>&1 || { echo "skip: script (util-linux) is not installed"; exit 77; }
script -qc true /dev/null >/dev/null 2>&1 || { echo "skip: script cannot open a terminal here"; exit 77; }

expect 0 "$HOCT" phantom sphere -o "$T/s.nrrd" --dims 40,40,40
expect 0 "$HOCT" build "$T/s.nrrd" -u 1 -o "$T/s.hoct"
# tty NAME CMD: runs CMD on a terminal, its output (stdout and stderr) in $T/NAME.tty
tty() { n=$1; shift; script -qc "$*" /dev/null >"$T/$n.tty" 2>&1 </dev/null; }
# steps NAME STEP...: the terminal output draws each step, then clears the line
steps() {
  n=$1; shift
  for s in "$@"; do
    grep -q "$(printf '\r')$s  *\[[#.]*\]" "$T/$n.tty" || fail "$n: no progress step '$s': $(tr '\r\033' '|^' <"$T/$n.tty" | head -c 400)"
  done
  grep -q "$(printf '\r\033')\[K" "$T/$n.tty" || fail "$n: the progress line is never cleared"
}
tty surface "$HOCT" surface "$T/s.hoct" --iso 1000 -o "$T/m.ply"
steps surface load surface mesh write
grep -q "$(printf '\033')\[Kinput  *$T/s.hoct" "$T/surface.tty" || fail "surface: the report does not start on a cleared line"
tty surfvol "$HOCT" surface "$T/s.nrrd" --iso 1000 -o "$T/m.ply" --adaptive
steps surfvol load "adaptive surface" mesh write
tty decode "$HOCT" decode "$T/s.hoct" -o "$T/d.nrrd"
steps decode load decode write
tty cut "$HOCT" cut "$T/s.hoct" --box 0,0,0,9,9,9 --bricks "$T/br" -o "$T/c.json"
steps cut load select bricks "write bricks"
# an error after the line was drawn starts on a cleared line
tty fail "$HOCT" decode "$T/s.hoct" -o "$T/no/such/dir/d.nrrd"
grep -q "$(printf '\033')\[Khoct: .*no/such/dir" "$T/fail.tty" || fail "the error is not on a line of its own: $(tr '\r\033' '|^' <"$T/fail.tty")"
# no terminal: not a byte of it
for cmd in "surface $T/s.hoct --iso 1000 -o $T/m.ply" "decode $T/s.hoct -o $T/d.nrrd" "cut $T/s.hoct -o $T/c.json"; do
  expect 0 "$HOCT" $cmd
  [ -s "$W/err" ] && fail "$cmd: stderr without a terminal: $(head -c 200 "$W/err")"
done

[ "$fails" -eq 0 ] || exit 1
echo "progress: all checks passed"
