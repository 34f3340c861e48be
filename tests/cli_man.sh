#!/bin/sh
# docs/hoct.1, the manual page (installed to share/man/man1): groff renders it without a
# warning (-ww, all warnings on) where groff is installed, and its text names every command
# that 'hoct --help' lists and every long option that 'hoct COMMAND --help' lists (read from
# the rendered page, or from the source with troff's \- made plain where groff is absent).
# Usage: sh cli_man.sh PATH/TO/hoct
NAME=man
. "$(dirname "$0")/lib_cli.sh"
MAN="$(dirname "$0")/../docs/hoct.1"
[ -f "$MAN" ] || { echo "FAIL: $MAN is missing" >&2; exit 1; }

if command -v groff >/dev/null 2>&1; then
  groff -man -Tutf8 -ww -z "$MAN" 2>"$W/warn" || fail "groff exits $? on $MAN"
  [ -s "$W/warn" ] && fail "groff warns on $MAN: $(head -c 600 "$W/warn")"
  # plain text: no overstriking, no SGR, long lines and no hyphenation (no name split)
  GROFF_NO_SGR=1 groff -man -Tascii -rLL=2000n -rHY=0 "$MAN" 2>/dev/null | sed 's/.\x08//g' >"$T/man.txt"
else
  echo "note: no groff; checking the source of $MAN"
  sed 's/\\-/-/g; s/\\f[BIRP]//g' "$MAN" >"$T/man.txt"
fi
# man wraps and hyphenates lines: join them, so that a name is found wherever it falls
tr '\n' ' ' <"$T/man.txt" | tr -s ' ' >"$T/man.flat"
[ -s "$T/man.flat" ] || fail "nothing rendered from $MAN"

expect 0 "$HOCT" --help
cmds=$(sed -n '/^Commands:/,/^$/p' "$W/out" | awk 'NF > 1 && $1 != "Commands:" {print $1}')
[ -n "$cmds" ] || fail "no commands read from 'hoct --help'"
for c in $cmds; do
  grep -q -F "hoct $c " "$T/man.flat" || fail "the man page has no section for 'hoct $c'"
  "$HOCT" "$c" --help >"$W/help" 2>&1 || fail "hoct $c --help exits $?"
  for o in $(grep -o -E -- '--[a-z][a-z0-9-]*' "$W/help" | sort -u); do
    grep -q -E -- "$o([^a-z0-9-]|$)" "$T/man.flat" || fail "the man page does not mention '$o' (hoct $c --help)"
  done
done

if [ "$fails" -ne 0 ]; then
  echo "cli_man: $fails check(s) failed" >&2
  exit 1
fi
echo "cli_man: the man page renders cleanly and names $(echo $cmds | wc -w) commands and their options"
