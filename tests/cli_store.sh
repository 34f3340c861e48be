#!/bin/sh
# hoct surface on a .hoct reads its input only: a surface encoding is added to the file only
# with --store (issue 15), a stored one is reused, --store where nothing can be stored is a
# usage error, and an input that cannot be written still gives the mesh (with --store: the
# mesh, then exit 1 naming the input, the input unchanged). hoct info lists the stored
# isovalues and gives the same ratio before and after a surface is stored.
# Usage: sh cli_store.sh PATH/TO/hoct
NAME=store
. "$(dirname "$0")/lib_cli.sh"

expect 0 "$HOCT" phantom sphere -o "$T/s.nrrd" --dims 33,33,33
expect 0 "$HOCT" build "$T/s.nrrd" -u 1 -o "$T/s.hoct"
cp "$T/s.hoct" "$T/orig.hoct"
expect 0 "$HOCT" info "$T/s.hoct" --json
ratio0=$("$PY" -c 'import json,sys; j=json.load(open(sys.argv[1])); print(j["ratio"], j["volume_bytes"])' "$W/out")

# no --store: the input is byte for byte as before, and the JSON says nothing was stored
for extra in "" "--adaptive" "--no-store"; do
  expect 0 "$HOCT" surface "$T/s.hoct" --iso 1000 -o "$T/a.ply" --json $extra
  json "not j['stored'] and not j['reused_stored_encoding'] and j['triangles'] > 0"
  cmp -s "$T/s.hoct" "$T/orig.hoct" || fail "surface $extra without --store changed its input"
done
# --store: added once, then reused (the same mesh)
expect 0 "$HOCT" surface "$T/s.hoct" --iso 1000 -o "$T/b.ply" --store --json
json "j['stored'] and not j['reused_stored_encoding']"
cmp -s "$T/a.ply" "$T/b.ply" || fail "--store changed the mesh"
expect 0 "$HOCT" surface "$T/s.hoct" --iso 1000 -o "$T/c.ply" --json
json "j['reused_stored_encoding'] and not j['stored']"
cmp -s "$T/a.ply" "$T/c.ply" || fail "the reused encoding gives another mesh"
expect 0 "$HOCT" surface "$T/s.hoct" --iso 990.5 -o "$T/c.ply" --store --adaptive
grep -q "encoding stored into the input" "$W/out" || fail "the text report does not say it stored: $(cat "$W/out")"
expect 0 "$HOCT" info "$T/s.hoct"
grep -q '^surfaces *2 stored, isovalues 1000, 990.5:$' "$W/out" || fail "info does not list the stored isovalues: $(grep surfaces "$W/out")"
grep -q '^ratio .*stored surfaces not counted' "$W/out" || fail "info's ratio line does not say surfaces are apart: $(grep ratio "$W/out")"
expect 0 "$HOCT" info "$T/s.hoct" --json
ratio1=$("$PY" -c 'import json,sys; j=json.load(open(sys.argv[1])); print(j["ratio"], j["volume_bytes"])' "$W/out")
[ "$ratio0" = "$ratio1" ] || fail "the ratio and volume bytes changed with stored surfaces: $ratio0 -> $ratio1"

# --store where nothing is stored: usage errors, and nothing written
cp "$T/s.hoct" "$T/two.hoct"
expect 2 "$HOCT" surface "$T/s.nrrd" --iso 1000 -o "$T/u.ply" --store
grep -q "not a .hoct" "$W/err" || fail "--store on a volume: $(cat "$W/err")"
expect 2 "$HOCT" surface "$T/s.hoct" --iso 1000 -o "$T/u.ply" --store --unmerged
expect 2 "$HOCT" surface "$T/s.hoct" --iso 1000 -o "$T/u.ply" --store --box 0,0,0,9,9,9
[ -e "$T/u.ply" ] && fail "a refused --store wrote a mesh"
cmp -s "$T/s.hoct" "$T/two.hoct" || fail "a refused --store changed the input"

# an input that cannot be written (a read-only folder; as root, run as nobody)
mkdir "$T/ro" "$T/w"
cp "$T/orig.hoct" "$T/ro/s.hoct"
chmod 555 "$T/ro"
chmod 777 "$T/w"
chmod 755 "$T"
as_user() { "$@"; }
if [ "$(id -u)" = 0 ]; then
  if command -v setpriv >/dev/null 2>&1 && setpriv --reuid=65534 --regid=65534 --clear-groups true 2>/dev/null; then
    as_user() { setpriv --reuid=65534 --regid=65534 --clear-groups "$@"; }
  else
    as_user() { return 77; }
  fi
fi
if as_user test -x "$HOCT" && as_user test -r "$T/ro/s.hoct" && ! as_user sh -c ": >'$T/ro/x'" 2>/dev/null; then
  expect 0 as_user "$HOCT" surface "$T/ro/s.hoct" --iso 1000 -o "$T/w/r.ply"
  [ -s "$T/w/r.ply" ] || fail "a read-only input gave no mesh"
  expect 1 as_user "$HOCT" surface "$T/ro/s.hoct" --iso 1000 -o "$T/w/r2.ply" --store
  [ -s "$T/w/r2.ply" ] || fail "--store on a read-only input gave no mesh"
  grep -q "r2.ply is written, but --store could not add the surface" "$W/err" || fail "--store failure not explained: $(cat "$W/err")"
  grep -q "ro/s.hoct" "$W/err" || fail "--store failure does not name the input: $(cat "$W/err")"
  cmp -s "$T/ro/s.hoct" "$T/orig.hoct" || fail "a failed --store changed the input"
else
  echo "skip: cannot run as a user that may not write $T/ro (the read-only input case)"
fi
chmod 755 "$T/ro"

[ "$fails" -eq 0 ] || exit 1
echo "store: all checks passed"
