# Shared by the tests/cli_*.sh scripts: source it after setting NAME, with the hoct binary as
# the script's first argument. Gives HOCT, PY (Debian's python3, with vtk and numpy), DATA
# (the shared scans), T (a temporary folder removed on exit), W (where expect and json keep
# their files: T, or a folder of its own when APART=1 is set before sourcing, for a script
# that checks what T holds), fail, expect and json.
HOCT=${1:?usage: sh cli_$NAME.sh PATH/TO/hoct}
[ -x "$HOCT" ] || { echo "FAIL: $HOCT is not an executable" >&2; exit 1; }
PY=${HOCT_PYTHON:-/usr/bin/python3}
[ -x "$PY" ] || PY=/usr/bin/python3
DATA=${HOCT_DATA_DIR:-../shared/data}
T=$(mktemp -d "${TMPDIR:-/tmp}/hoct-cli-$NAME-XXXXXX") || exit 1
W=$T
if [ "${APART:-0}" = 1 ]; then
  W=$(mktemp -d "${TMPDIR:-/tmp}/hoct-cli-$NAME-w-XXXXXX") || { rm -rf "$T"; exit 1; }
fi
trap 'rm -rf "$T" "$W"' EXIT
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
# expect STATUS CMD...: runs CMD, keeps stdout in $W/out and stderr in $W/err
expect() {
  want=$1; shift
  "$@" >"$W/out" 2>"$W/err"
  got=$?
  [ "$got" = "$want" ] || fail "'$*' exited $got, want $want: $(head -c 400 "$W/err")"
}
# json EXPR: a Python expression over the last command's stdout parsed as JSON (j) holds
json() {
  "$PY" -c 'import json,sys; j=json.load(open(sys.argv[1])); sys.exit(0 if eval(sys.argv[2]) else 1)' \
    "$W/out" "$1" 2>"$W/pyerr" || fail "JSON check '$1' failed: $(tail -n 1 "$W/pyerr") $(head -c 400 "$W/out")"
}
