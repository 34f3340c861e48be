# Shared by the tests/cli_*.sh scripts: source it after setting NAME, with the hoct binary as
# the script's first argument. Gives HOCT, PY (Debian's python3, with vtk and numpy), DATA
# (the shared scans), T (a temporary folder removed on exit), fail, expect and json.
HOCT=${1:?usage: sh cli_$NAME.sh PATH/TO/hoct}
[ -x "$HOCT" ] || { echo "FAIL: $HOCT is not an executable" >&2; exit 1; }
PY=${HOCT_PYTHON:-/usr/bin/python3}
[ -x "$PY" ] || PY=/usr/bin/python3
DATA=${HOCT_DATA_DIR:-../shared/data}
T=$(mktemp -d "${TMPDIR:-/tmp}/hoct-cli-$NAME-XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
# expect STATUS CMD...: runs CMD, keeps stdout in $T/out and stderr in $T/err
expect() {
  want=$1; shift
  "$@" >"$T/out" 2>"$T/err"
  got=$?
  [ "$got" = "$want" ] || fail "'$*' exited $got, want $want: $(head -c 400 "$T/err")"
}
# json EXPR: a Python expression over the last command's stdout parsed as JSON (j) holds
json() {
  "$PY" -c 'import json,sys; j=json.load(open(sys.argv[1])); sys.exit(0 if eval(sys.argv[2]) else 1)' \
    "$T/out" "$1" 2>"$T/pyerr" || fail "JSON check '$1' failed: $(tail -n 1 "$T/pyerr") $(head -c 400 "$T/out")"
}
