#!/bin/sh
# Every --json output of hoct parses as JSON and carries its main fields.
# Usage: sh cli_json.sh PATH/TO/hoct   (env: HOCT_PYTHON)
NAME=json
. "$(dirname "$0")/lib_cli.sh"
# check EXPR CMD...: CMD exits 0 and its stdout is JSON (j) for which EXPR holds
check() {
  expr=$1; shift
  "$@" >"$T/out" 2>"$T/err" || { fail "'$*' exited $?: $(head -c 300 "$T/err")"; return; }
  json "$expr"
}

if ! "$HOCT" phantom torus -o "$T/torus.nrrd" --dims 24,24,12 --type int16 2>"$T/err"; then
  grep -q 'not built yet' "$T/err" && { echo "cli_json: skipped, $(cat "$T/err")"; exit 77; }
  fail "phantom: $(cat "$T/err")"
fi
# strings that need escaping survive
cp "$T/torus.nrrd" "$T/we\"ird name.nrrd"
check "j['kind'] == 'volume' and j['dims'] == [24, 24, 12] and j['type'] == 'int16'" \
  "$HOCT" info "$T/torus.nrrd" --json
check "j['file'].endswith('we\"ird name.nrrd') and len(j['histogram']['counts']) == 16" \
  "$HOCT" info "$T/we\"ird name.nrrd" --json
check "sum(j['histogram']['counts']) == j['samples'] and j['min'] <= j['percentiles']['p50'] <= j['max']" \
  "$HOCT" info "$T/torus.nrrd" --json
check "j['max_abs_diff'] == 0 and j['identical']" "$HOCT" compare "$T/torus.nrrd" "$T/torus.nrrd" --json

if "$HOCT" build "$T/torus.nrrd" -u 2 -o "$T/torus.hoct" >/dev/null 2>"$T/err"; then
  check "j['max_error'] <= 2 and j['ratio'] > 0 and 'build' in j['seconds']" \
    "$HOCT" build "$T/torus.nrrd" -u 2 -o "$T/torus.hoct" --json
  check "j['kind'] == 'hoct' and j['u'] == 2" "$HOCT" info "$T/torus.hoct" --json
  check "j['dims'] == [24, 24, 12]" "$HOCT" decode "$T/torus.hoct" -o "$T/d.nrrd" --json
  check "len(j['rows']) == 4 and [r['u'] for r in j['rows']] == [0, 1, 4, 16] and j['mri_skipped']" \
    "$HOCT" demo -o "$T/demo" --size 17 --mri none --json
  # build --json to stdout when the .hoct goes to a file; with -o - the report moves to stderr
  "$HOCT" build "$T/torus.nrrd" -u 0 -o - --json >"$T/stream.hoct" 2>"$T/err" ||
    fail "build -o -: $(cat "$T/err")"
  "$PY" -c 'import json,sys; json.load(sys.stdin)' <"$T/err" || fail "build -o - --json: report on stderr does not parse"
  head -c 8 "$T/stream.hoct" | od -c | grep -q 'H   O   C   T' || fail "build -o - did not write a .hoct to stdout"
elif grep -q 'not built yet' "$T/err"; then
  echo "cli_json: encoder not built yet; .hoct checks skipped"
else
  fail "build: $(cat "$T/err")"
fi

if [ "$fails" -ne 0 ]; then
  echo "cli_json: $fails check(s) failed" >&2
  exit 1
fi
echo "cli_json: all checks passed"
