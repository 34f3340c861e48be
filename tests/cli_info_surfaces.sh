#!/bin/sh
# hoct info of a .hoct lists the surfaces stored in it (isovalue, mode, merged, bytes) in text
# and JSON, counts their bytes as a section of their own (not as header), and gives the ratio
# of the volume encoding alone, the same before and after surfaces are added.
# Usage: sh cli_info_surfaces.sh PATH/TO/hoct
NAME=info_surfaces
. "$(dirname "$0")/lib_cli.sh"

expect 0 "$HOCT" phantom sphere -o "$T/s.nrrd" --dims 33,33,33
expect 0 "$HOCT" build "$T/s.nrrd" -u 2 -o "$T/s.hoct"
expect 0 "$HOCT" info "$T/s.hoct" --json
json "j['surfaces'] == [] and 'surfaces' not in j['section_bytes'] and j['volume_bytes'] == j['compressed_bytes']"
cp "$W/out" "$T/before.json"
expect 0 "$HOCT" info "$T/s.hoct"
grep -q '^surfaces *0 stored$' "$W/out" || fail "no 'surfaces 0 stored' line: $(cat "$W/out")"

expect 0 "$HOCT" surface "$T/s.hoct" --iso 100 -o "$T/a.ply" --store
expect 0 "$HOCT" surface "$T/s.hoct" --iso 150.5 --adaptive -o "$T/b.ply" --store
expect 0 "$HOCT" info "$T/s.hoct" --json
json "[(s['iso'], s['mode'], s['merged']) for s in j['surfaces']] == [(100, 'full', True), (150.5, 'adaptive', True)]"
json "all(s['bytes'] > 0 and s['body_bytes'] > 0 for s in j['surfaces'])"
json "j['section_bytes']['surfaces'] == sum(s['bytes'] for s in j['surfaces'])"
json "sum(j['section_bytes'].values()) == j['compressed_bytes']"
json "j['volume_bytes'] == j['compressed_bytes'] - j['section_bytes']['surfaces'] - 32 * len(j['surfaces'])"
# the header and table grow by one 32-byte entry per section, nothing more
"$PY" - "$T/before.json" "$W/out" <<'PY' || fail "sections before and after adding surfaces do not agree"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
sa, sb = a["section_bytes"], b["section_bytes"]
assert sb["header+table"] == sa["header+table"] + 32 * 2, (sa, sb)
for k in ("meta", "structure", "errors", "corners"):
    assert sa[k] == sb[k], k
assert sum(sb.values()) == b["compressed_bytes"], sb
PY
expect 0 "$HOCT" info "$T/s.hoct"
grep -q "^surfaces *2 stored, isovalues 100, 150.5:$" "$W/out" || fail "no 'surfaces 2 stored, isovalues 100, 150.5:' line"
grep -q 'isovalue 100, full resolution, merged, ' "$W/out" || fail "isovalue 100 not listed: $(cat "$W/out")"
grep -q 'isovalue 150.5, adaptive, merged, ' "$W/out" || fail "isovalue 150.5 not listed"
grep -q 'surfaces [0-9]' "$W/out" || fail "no surfaces entry on the sections line"

[ "$fails" -eq 0 ] || exit 1
echo "info_surfaces: all checks passed"
