#!/bin/sh
# Sizes, input types and usage lines on the command line (issue 15): --budget accepts bytes,
# decimal (KB, MB, GB) and binary (KiB, MiB, GiB, K, M, G) units in any case, and an unknown
# unit is a usage error listing them; an input of no type hoct reads is a usage error (exit 2,
# naming the file), a missing file still a failure (exit 1); decode's usage line shows --json.
# Usage: sh cli_units.sh PATH/TO/hoct
NAME=units
. "$(dirname "$0")/lib_cli.sh"

expect 0 "$HOCT" phantom sphere -o "$T/s.nrrd" --dims 40,40,40
expect 0 "$HOCT" build "$T/s.nrrd" -u 0 -o "$T/s.hoct"
for pair in 8MB:8000000 8mb:8000000 8Mb:8000000 8MiB:8388608 8mib:8388608 8M:8388608 \
            512KiB:524288 512kb:512000 1.5GiB:1610612736 1GB:1000000000 2000000:2000000 \
            2000000B:2000000 "8 MB:8000000"; do
  spec=${pair%%:*} bytes=${pair#*:}
  expect 0 "$HOCT" cut "$T/s.hoct" --budget "$spec" --json
  json "j['budget_bytes'] == $bytes"
done
for bad in 8XB 8MBs 8iB -1 0 0x100 inf nan MB ""; do
  expect 2 "$HOCT" cut "$T/s.hoct" --budget "$bad"
  grep -q "KB, MB, GB, TB (powers of 1000) or KiB, MiB, GiB, TiB, K, M, G, T (powers of 1024)" "$W/err" ||
    fail "--budget '$bad': the accepted units are not listed: $(cat "$W/err")"
done
expect 2 "$HOCT" render "$T/s.hoct" --iso 1000 --budget 8XB -o "$T/x.png"
grep -q "KB, MB, GB" "$W/err" || fail "render --budget 8XB: $(cat "$W/err")"

# an input of no known type: a usage error naming it; a missing file: a failure
printf "not a volume" >"$T/x.xyz"   # 12 bytes
for cmd in "info" "build -u 1 -o $T/x.hoct" "surface --iso 1 -o $T/x.ply" "compare $T/s.nrrd"; do
  expect 2 "$HOCT" $cmd "$T/x.xyz"
  grep -q "x.xyz: unknown file type" "$W/err" || fail "$cmd x.xyz: $(cat "$W/err")"
done
expect 1 "$HOCT" info "$T/missing.nrrd"
expect 0 "$HOCT" info "$T/x.xyz" --raw-dims 2,2,3 --raw-type uint8   # as raw it reads

expect 0 "$HOCT" decode --help
head -n 1 "$W/out" | grep -q -- "--json" || fail "decode's usage line lacks --json: $(head -n 1 "$W/out")"

[ "$fails" -eq 0 ] || exit 1
echo "units: all checks passed"
