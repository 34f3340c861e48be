#!/bin/sh
# Outputs that are not plain files: a character device or a FIFO is written to, never replaced
# by a regular file (-o /dev/null, -o /dev/stdout); through a symbolic link, the file it
# points to is replaced atomically in its own folder and the link stays a link.
# Usage: sh cli_special.sh PATH/TO/hoct
NAME=special
. "$(dirname "$0")/lib_cli.sh"
"$HOCT" phantom sphere --dims 17,17,17 -o "$T/s.nrrd" >/dev/null 2>"$T/err" ||
  { fail "phantom: $(cat "$T/err")"; exit 1; }
"$HOCT" build "$T/s.nrrd" -u 0 -o "$T/u0.hoct" >/dev/null 2>&1 || fail "build u0"
"$HOCT" build "$T/s.nrrd" -u 3 -o "$T/u3.hoct" >/dev/null 2>&1 || fail "build u3"
cp "$T/u0.hoct" "$T/surf.hoct" # surface --store stores its surface in the .hoct

# chardev PATH: every writer leaves the character device PATH in place and exits 0
chardev() {
  dev=$1
  expect 0 "$HOCT" build "$T/s.nrrd" -u 1 -o "$dev"
  expect 0 "$HOCT" surface "$T/surf.hoct" --iso 500 -o "$dev" --store
  expect 0 "$HOCT" phantom sphere --dims 9,9,9 -o "$dev"
  [ -c "$dev" ] || { fail "$dev is no longer a character device: $(ls -l "$dev")"; return 1; }
  return 0
}

# As root a hoct that replaces devices would break the machine: a copy of /dev/null is tried
# first, and /dev/null and /dev/stdout only once that copy survived.
safe=1
if [ "$(id -u)" = 0 ]; then
  safe=0
  if mknod "$T/null" c 1 3 2>/dev/null; then chardev "$T/null" && safe=1
  else echo "cli_special: cannot make a device as root; /dev/null and /dev/stdout not tried"; fi
fi
if [ $safe = 1 ]; then
  chardev /dev/null
  [ -c /dev/null ] || fail "/dev/null is not a character device any more"
fi

# a FIFO is written through: the reader gets the file
mkfifo "$T/pipe"
cat "$T/pipe" >"$T/from_pipe.hoct" &
reader=$!
expect 0 "$HOCT" build "$T/s.nrrd" -u 0 -o "$T/pipe"
# a reader left without a writer would wait for ever
if [ "$got" = 0 ] && [ -p "$T/pipe" ]; then wait $reader
else [ -p "$T/pipe" ] || fail "the FIFO was replaced"; kill $reader; fi
cmp -s "$T/from_pipe.hoct" "$T/u0.hoct" || fail "the FIFO's reader did not get the .hoct"

# /dev/stdout (and a link of one's own to it): the bytes come out on standard output, the
# report on stderr
ln -s /proc/self/fd/1 "$T/mystdout"
for o in /dev/stdout "$T/mystdout"; do
  [ $safe = 1 ] || [ "$o" != /dev/stdout ] || continue
  "$HOCT" build "$T/s.nrrd" -u 0 -o "$o" >"$T/stdout.hoct" 2>"$T/err" ||
    fail "-o $o: $(cat "$T/err")"
  cmp -s "$T/stdout.hoct" "$T/u0.hoct" || fail "-o $o did not write the .hoct to stdout"
  [ -L "$o" ] || fail "$o is no longer a symbolic link"
done

# symbolic links: the target is replaced, the link stays
mkdir "$T/real" "$T/sub"
cp "$T/u3.hoct" "$T/real/target.hoct"
chmod 640 "$T/real/target.hoct"
ln -s real/target.hoct "$T/link.hoct"
ln -s ../real/target.hoct "$T/sub/rel.hoct"
expect 0 "$HOCT" build "$T/s.nrrd" -u 0 -o "$T/link.hoct"
[ -L "$T/link.hoct" ] || fail "link.hoct is no longer a symbolic link"
cmp -s "$T/real/target.hoct" "$T/u0.hoct" || fail "the link's target was not updated"
[ "$(stat -c %a "$T/real/target.hoct")" = 640 ] || fail "the link's target lost its mode"
expect 0 "$HOCT" build "$T/s.nrrd" -u 3 -o "$T/sub/rel.hoct"
[ -L "$T/sub/rel.hoct" ] || fail "sub/rel.hoct is no longer a symbolic link"
cmp -s "$T/real/target.hoct" "$T/u3.hoct" || fail "the relative link's target was not updated"
[ "$(ls -A "$T/real")" = target.hoct ] || fail "stray files in real/: $(ls -A "$T/real")"
[ "$(ls -A "$T/sub")" = rel.hoct ] || fail "stray files in sub/: $(ls -A "$T/sub")"
# a detached NRRD through links: header and data both land in the targets
touch "$T/real/back.nhdr" "$T/real/back.raw"
ln -s real/back.nhdr "$T/back.nhdr"
ln -s real/back.raw "$T/back.raw"
expect 0 "$HOCT" decode "$T/u0.hoct" -o "$T/back.nhdr"
[ -L "$T/back.nhdr" ] && [ -L "$T/back.raw" ] || fail "the detached NRRD's links were replaced"
expect 0 "$HOCT" compare "$T/s.nrrd" "$T/back.nhdr"
# a link to nothing, a folder: refused, naming the path
ln -s real/missing.hoct "$T/dangling.hoct"
expect 1 "$HOCT" build "$T/s.nrrd" -u 0 -o "$T/dangling.hoct"
grep -q 'dangling.hoct' "$W/err" || fail "a dangling link's message lacks the path: $(cat "$W/err")"
[ -L "$T/dangling.hoct" ] || fail "the dangling link was replaced"
mkdir "$T/dir.hoct"
expect 1 "$HOCT" build "$T/s.nrrd" -u 0 -o "$T/dir.hoct"
[ -d "$T/dir.hoct" ] || fail "the folder was replaced"

[ "$fails" -eq 0 ] || exit 1
echo "cli_special: all checks passed"
