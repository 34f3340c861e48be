#!/bin/sh
# The hoct command line without the encoder: help, exit status 0/1/2, messages.
# Usage: sh cli_usage.sh PATH/TO/hoct
NAME=usage
. "$(dirname "$0")/lib_cli.sh"
# err_has TEXT: the last command's stderr contains TEXT
err_has() { grep -F -q -- "$1" "$T/err" || fail "stderr lacks '$1': $(head -c 300 "$T/err")"; }
one_line_error() {
  n=$(grep -c '^hoct' "$T/err")
  [ "$n" -ge 1 ] || fail "no 'hoct...' message: $(cat "$T/err")"
}

# help and version
expect 0 "$HOCT" --help
grep -q '^Usage: hoct' "$T/out" || fail "hoct --help: no usage line"
expect 0 "$HOCT" --version
grep -q '^hoct [0-9]' "$T/out" || fail "hoct --version: $(cat "$T/out")"
for c in info build decode compare phantom demo; do
  expect 0 "$HOCT" "$c" --help
  grep -q "^Usage: hoct $c" "$T/out" || fail "hoct $c --help: no usage line"
  grep -q '^Examples:' "$T/out" || fail "hoct $c --help: no examples"
  grep -q "^  hoct $c" "$T/out" || fail "hoct $c --help: no worked example"
  [ -s "$T/err" ] && fail "hoct $c --help wrote to stderr"
  expect 0 "$HOCT" help "$c"
  expect 0 "$HOCT" "$c" -h
done

# usage errors: exit 2
expect 2 "$HOCT"
expect 2 "$HOCT" frobnicate
err_has "unknown command 'frobnicate'"
expect 2 "$HOCT" --frobnicate
expect 2 "$HOCT" help frobnicate
for c in info build decode compare phantom demo; do
  expect 2 "$HOCT" "$c" --no-such-option
  err_has "no-such-option"
  err_has "hoct $c --help"
done
expect 2 "$HOCT" info
expect 2 "$HOCT" info a.nrrd b.nrrd
expect 2 "$HOCT" build
expect 2 "$HOCT" build in.nrrd -o out.hoct
err_has "-u"
expect 2 "$HOCT" build in.nrrd -u 1
err_has "-o"
expect 2 "$HOCT" decode
expect 2 "$HOCT" decode in.hoct
err_has "-o"
expect 2 "$HOCT" decode in.hoct -o out.png
err_has "out.png"
expect 2 "$HOCT" compare a.nrrd
expect 2 "$HOCT" demo extra
expect 2 "$HOCT" demo --size 1
expect 2 "$HOCT" demo -o /
expect 2 "$HOCT" demo -o .
expect 2 "$HOCT" demo -o "$T/.."
expect 2 "$HOCT" phantom
expect 2 "$HOCT" phantom blob -o "$T/p.nrrd"
err_has "blob"
expect 2 "$HOCT" phantom sphere -o "$T/p.nrrd" --dims 1,4,4
expect 2 "$HOCT" phantom shepp-logan -o "$T/p.nrrd" --type uint8
[ -e "$T/p.nrrd" ] && fail "a refused phantom left $T/p.nrrd"

# bad -u values: exit 2, the value named
for u in -1 -0.5 nan NaN inf -inf abc 1x "" 4,5 0x; do
  expect 2 "$HOCT" build in.nrrd -u "$u" -o "$T/out.hoct"
  err_has "'$u'"
  [ -e "$T/out.hoct" ] && fail "build -u '$u' left a file"
done
expect 2 "$HOCT" build in.nrrd --max-error=-3 -o "$T/out.hoct"
err_has "'-3'"
expect 2 "$HOCT" build in.nrrd -u 1 --q 2 -o "$T/out.hoct"
expect 2 "$HOCT" build in.nrrd -u 1 --q nan -o "$T/out.hoct"
expect 2 "$HOCT" build in.nrrd -u 1 --level 0 -o "$T/out.hoct"

# raw options
expect 2 "$HOCT" info x.raw --raw-dims 4,4
expect 2 "$HOCT" info x.raw --raw-dims 4,4,1 --raw-type uint8
expect 2 "$HOCT" info x.raw --raw-dims 4,4,4 --raw-type uint128
err_has "uint128"
expect 2 "$HOCT" info x.raw --raw-dims 4,4,4
err_has "--raw-type"
expect 2 "$HOCT" info x.raw --raw-type uint8
expect 2 "$HOCT" info x.raw --raw-dims 4,4,4 --raw-type uint8 --raw-spacing 1,0,1
expect 2 "$HOCT" info x.raw --raw-dims 4,4,4 --raw-type uint8 --raw-offset -4

# missing inputs: exit 1, one line naming the file
missing="$T/no-such-scan.nhdr"
for cmd in "info $missing" "build $missing -u 1 -o $T/o.hoct" "compare $missing $missing" \
           "info $T/no-such.hoct" "decode $T/no-such.hoct -o $T/o.nrrd"; do
  # shellcheck disable=SC2086
  expect 1 "$HOCT" $cmd
  err_has "no-such"
  one_line_error
done
[ -e "$T/o.hoct" ] && fail "failed build left $T/o.hoct"
[ -e "$T/o.nrrd" ] && fail "failed decode left $T/o.nrrd"
expect 1 "$HOCT" info "$missing" --raw-dims 4,4,4 --raw-type uint8
err_has "no-such-scan"

if [ "$fails" -ne 0 ]; then
  echo "cli_usage: $fails check(s) failed" >&2
  exit 1
fi
echo "cli_usage: all checks passed"
