#!/bin/sh
# JSON reports stay valid JSON whatever bytes a path holds: a file name that is not UTF-8
# (byte 0xff, a Latin-1 name, a cut sequence) is escaped, a valid UTF-8 one is kept as is.
# Usage: sh cli_json_bytes.sh PATH/TO/hoct
NAME=json_bytes
. "$(dirname "$0")/lib_cli.sh"
# valid: strict UTF-8 (json.load(sys.stdin) alone may read with surrogateescape)
valid() { "$PY" -c 'import json,sys; json.loads(sys.stdin.buffer.read().decode("utf-8"))' <"$W/out" 2>"$W/pyerr" ||
  fail "$1: not valid JSON: $(tail -n 1 "$W/pyerr")"; }
for name in "$(printf 'a\377b')" "$(printf 'caf\351')" "$(printf 'x\342\202')" \
            "$(printf '\355\240\200')" "$(printf 'caf\303\251')"; do
  f="$T/$name.nrrd"
  expect 0 "$HOCT" phantom sphere --dims 9,9,9 -o "$f"
  expect 0 "$HOCT" info "$f" --json; valid "info $name"
  expect 0 "$HOCT" build "$f" -u 0 -o "$T/$name.hoct" --json; valid "build $name"
  expect 0 "$HOCT" info "$T/$name.hoct" --json; valid "info $name.hoct"
done
# the UTF-8 name comes back as written; 0xff as its escape
expect 0 "$HOCT" info "$T/$(printf 'caf\303\251').nrrd" --json
"$PY" -c 'import json,sys; j=json.load(sys.stdin); sys.exit(0 if "caf\u00e9.nrrd" in json.dumps(j, ensure_ascii=False) else 1)' <"$W/out" ||
  fail "a UTF-8 name was changed: $(cat "$W/out")"
expect 0 "$HOCT" info "$T/$(printf 'a\377b').nrrd" --json
grep -q 'a\\u00ffb' "$W/out" || fail "byte 0xff is not written as \\u00ff: $(cat "$W/out")"

[ "$fails" -eq 0 ] || exit 1
echo "cli_json_bytes: all checks passed"
