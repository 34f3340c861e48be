#!/bin/sh
# hoct cut --box without --budget honours the focus (issue 15): with the default 256 brick a
# 96^3 volume fits one brick, and the paper's rule used to take the root (Imp 1, since it
# meets the box) at full resolution, the same cut as without a box. Now a node that fits is
# split where a child is less important and may be coarser: the cut with the box differs,
# is at full resolution in the box and coarser away from it, and holds fewer texels.
# Usage: sh cli_cut_focus.sh PATH/TO/hoct
NAME=cut_focus
. "$(dirname "$0")/lib_cli.sh"

expect 0 "$HOCT" phantom sphere -o "$T/s.nrrd" --dims 96,96,96
expect 0 "$HOCT" build "$T/s.nrrd" -u 0 -o "$T/s.hoct"
expect 0 "$HOCT" cut "$T/s.hoct" -o "$T/none.json"
expect 0 "$HOCT" cut "$T/s.hoct" --box 10,10,10,40,40,40 -o "$T/box.json"
expect 0 "$HOCT" cut "$T/s.hoct" --box 10,10,10,40,40,40 --brick 64 -o "$T/box64.json"
"$PY" - "$T/none.json" "$T/box.json" "$T/box64.json" <<'PY' || fail "the cut does not honour the box"
import json, sys
none, box, box64 = (json.load(open(p)) for p in sys.argv[1:4])
fb = box["focus"]["box_index"]
def meets(n):
    b = n["box"]
    return all(b[a] <= fb[a + 3] and fb[a] <= b[a + 3] for a in range(3))
def key(c):
    return sorted((n["level"], n["i"], n["j"], n["k"], n["p"]) for n in c["cut"])
assert key(none) != key(box), "the same cut with and without the box"
for c in (box, box64):
    inside = [n for n in c["cut"] if meets(n)]
    outside = [n for n in c["cut"] if not meets(n)]
    assert inside and outside, (len(inside), len(outside))
    # u_focus = u_build = 0: full resolution wherever the box is
    assert all(n["stride"] == 1 and n["error"] == 0 for n in inside), inside
    assert max(n["stride"] for n in outside) > 1, "nothing coarser outside the box"
    assert all(n["error"] <= n["tolerated"] for n in c["cut"])
    # the volume is covered once: the node boxes' cells add up to the volume's
    cells = sum((n["box"][3] - n["box"][0]) * (n["box"][4] - n["box"][1]) * (n["box"][5] - n["box"][2]) for n in c["cut"])
    assert cells == 95 ** 3, cells
assert box["texels"] < none["texels"], (box["texels"], none["texels"])
print("cut with the box: %d nodes, %d texels; without: %d nodes, %d texels" % (
    box["nodes"], box["texels"], none["nodes"], none["texels"]))
PY

[ "$fails" -eq 0 ] || exit 1
echo "cut_focus: all checks passed"
