#!/usr/bin/env python3
"""fuzz/corpus_cap.py CONTROL_FILE N OUT: the corpus cap. Reads a libFuzzer merge control file
(-merge=1 -merge_control_file=CONTROL_FILE: the inputs, then per input its COV lines, the
edges it covers) and copies at most N inputs to OUT, chosen greedily: each time the input
that adds the most edges not yet covered (ties: the smaller file), until N are taken or
nothing new is left. Prints how many of all the edges the chosen ones keep (at least: libFuzzer
14 records each edge only at the first input, smallest first, that covers it, so the count
is a lower bound). libFuzzer's own
-merge=1 keeps every input with a new feature, which for the deeper targets is hundreds of
files; this keeps the checked-in corpus within ~200 files in all."""
import hashlib, os, shutil, sys

ctl, n, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
lines = open(ctl).read().split("\n")
nfiles = int(lines[0])
files = lines[2:2 + nfiles]
cov = {}
for line in lines[2 + nfiles:]:
    p = line.split()
    if len(p) >= 2 and p[0] == "COV":
        cov.setdefault(int(p[1]), set()).update(int(x) for x in p[2:])
everything = set().union(*cov.values()) if cov else set()
have, chosen = set(), []
while len(chosen) < n:
    best = max(cov, key=lambda i: (len(cov[i] - have), -os.path.getsize(files[i])), default=None)
    if best is None or not cov[best] - have:
        break
    have |= cov.pop(best)
    chosen.append(files[best])
os.makedirs(out, exist_ok=True)
for f in chosen:
    data = open(f, "rb").read()
    with open(os.path.join(out, hashlib.sha1(data).hexdigest()), "wb") as g:
        g.write(data)
print(f"{len(chosen)} files keep {len(have)} of {len(everything)} edges")
