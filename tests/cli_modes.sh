#!/bin/sh
# The modes of what hoct writes: a new file gets 0666 less the umask, as open(O_CREAT) gives
# (volumes, .hoct, meshes, cuts and bricks are often patient data: under umask 077 nothing may
# come out readable by others); a file that is rewritten keeps its mode, and, as root, its
# owner and group.
# Usage: sh cli_modes.sh PATH/TO/hoct
NAME=modes
. "$(dirname "$0")/lib_cli.sh"
mode() { stat -c %a "$1"; }
# want MODE FILE...: each file exists with that mode
want() {
  m=$1; shift
  for f in "$@"; do
    if [ ! -f "$f" ]; then fail "$f was not written"
    elif [ "$(mode "$f")" != "$m" ]; then fail "$f has mode $(mode "$f"), want $m"; fi
  done
}

# everything a session writes, under umask U, into folder D
session() {
  u=$1; d=$2
  mkdir -p "$d"
  (
    umask "$u"
    "$HOCT" phantom sphere --dims 17,17,17 -o "$d/s.nrrd" &&
      "$HOCT" build "$d/s.nrrd" -u 1 -o "$d/s.hoct" &&
      "$HOCT" decode "$d/s.hoct" -o "$d/back.nhdr" &&
      "$HOCT" surface "$d/s.hoct" --iso 500 -o "$d/s.ply" &&
      "$HOCT" surface "$d/s.hoct" --iso 500 -o "$d/s.stl" &&
      "$HOCT" cut "$d/s.hoct" --box 2,2,2,8,8,8 -o "$d/cut.json" --bricks "$d/bricks"
  ) >"$T/out" 2>"$T/err" || fail "the session under umask $u failed: $(head -c 400 "$T/err")"
}

session 077 "$T/private"
want 600 "$T/private/s.nrrd" "$T/private/s.hoct" "$T/private/back.nhdr" \
  "$T/private/s.ply" "$T/private/s.stl" "$T/private/cut.json"
[ -f "$T/private/back.raw" ] && want 600 "$T/private/back.raw"
ls "$T/private/bricks" | grep -q . || fail "no bricks written"
for f in "$T/private/bricks"/*; do [ -f "$f" ] && want 600 "$f"; done

session 022 "$T/shared"
want 644 "$T/shared/s.nrrd" "$T/shared/s.hoct" "$T/shared/back.nhdr" "$T/shared/s.ply" \
  "$T/shared/cut.json"

# a rewritten file keeps its mode, whatever the umask
chmod 640 "$T/private/s.hoct"
(umask 022; "$HOCT" build "$T/private/s.nrrd" -u 0 -o "$T/private/s.hoct") >/dev/null 2>"$T/err" ||
  fail "rebuild failed: $(cat "$T/err")"
want 640 "$T/private/s.hoct"
chmod 600 "$T/shared/s.hoct"
(umask 022; "$HOCT" build "$T/shared/s.nrrd" -u 0 -o "$T/shared/s.hoct") >/dev/null 2>&1
want 600 "$T/shared/s.hoct"
chmod 604 "$T/shared/s.nrrd"
(umask 077; "$HOCT" phantom sphere --dims 9,9,9 -o "$T/shared/s.nrrd") >/dev/null 2>&1
want 604 "$T/shared/s.nrrd"

# as root, a rewritten file keeps its owner and group
if [ "$(id -u)" = 0 ]; then
  chown 65534:65534 "$T/shared/s.hoct"
  "$HOCT" build "$T/shared/s.nrrd" -u 0 -o "$T/shared/s.hoct" >/dev/null 2>&1
  [ "$(stat -c %u:%g "$T/shared/s.hoct")" = 65534:65534 ] ||
    fail "rewritten as root, the owner became $(stat -c %u:%g "$T/shared/s.hoct")"
  want 600 "$T/shared/s.hoct"
fi

[ "$fails" -eq 0 ] || exit 1
echo "cli_modes: all checks passed"
