#!/usr/bin/env python3
"""kill -9 and concurrent-writer trials against the hoct CLI (issue 14).

usage: python3 scripts/crash_trials.py BUILD/hoct [TRIALS] [WORKDIR]

For build, surface and cut: an old output is in place, the command that replaces it runs and
is killed with SIGKILL after a random delay of up to 1.5 times its measured run time. Each
output is then the old one, the new one (the same bytes as an uninterrupted run's), or other
(missing or anything else), and the temporaries left beside it (.NAME.hoct-tmp-*) are
counted; then an uninterrupted run must remove them. Then TRIALS rounds of 4 concurrent `hoct surface` runs
adding different isovalues to one .hoct: a surface missing afterwards is lost.
Prints one table line per command and the concurrent-writer figure."""
import hashlib
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time


def digest(path):
    if os.path.isdir(path):
        h = hashlib.md5()
        for name in sorted(os.listdir(path)):
            h.update(name.encode())
            h.update(digest(os.path.join(path, name)).encode())
        return h.hexdigest()
    if not os.path.exists(path):
        return None
    with open(path, "rb") as f:
        return hashlib.md5(f.read()).hexdigest()


def leftovers(folder):
    return [n for n in os.listdir(folder) if ".hoct-tmp-" in n or ".hoct-old-" in n]


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def restore(snap, work):
    """puts back the files of snap (a dict name -> saved copy or None)"""
    for name, saved in snap.items():
        p = os.path.join(work, name)
        if os.path.isdir(p):
            shutil.rmtree(p)
        elif os.path.exists(p):
            os.remove(p)
        if saved is None:
            continue
        if os.path.isdir(saved):
            shutil.copytree(saved, p)
        else:
            shutil.copy2(saved, p)
    for n in leftovers(work):
        p = os.path.join(work, n)
        shutil.rmtree(p) if os.path.isdir(p) else os.remove(p)


def trials(label, cmd, outputs, work, snap, n):
    """cmd replaces outputs (names in work); snap restores the old state"""
    restore(snap, work)
    old = {o: digest(os.path.join(work, o)) for o in outputs}
    t0 = time.time()
    run(cmd)
    span = time.time() - t0
    new = {o: digest(os.path.join(work, o)) for o in outputs}
    for o in outputs:
        if new[o] == old[o]:
            sys.exit(f"{label}: the uninterrupted run did not change {o}")
    counts = {o: {"old": 0, "new": 0, "other": 0} for o in outputs}
    left = cleaned = 0
    rng = random.Random(14)
    for _ in range(n):
        restore(snap, work)
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0, span * 1.5))
        p.send_signal(signal.SIGKILL)
        p.wait()
        for o in outputs:
            d = digest(os.path.join(work, o))
            counts[o]["old" if d == old[o] else "new" if d == new[o] else "other"] += 1
        lo = leftovers(work)
        if lo:
            left += 1
            run(cmd)  # the next write to the same targets
            if leftovers(work):
                sys.exit(f"{label}: the next write left {leftovers(work)}")
            cleaned += 1
    for o in outputs:
        c = counts[o]
        print(f"{label:8s} {o:14s} trials {n:3d}  old {c['old']:3d}  new {c['new']:3d}  "
              f"other {c['other']:3d}  with leftovers {left:3d} (all removed by the next write: "
              f"{'yes' if cleaned == left else 'no'})  run {span:.2f} s")
    return sum(counts[o]["other"] for o in outputs)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    hoct = os.path.abspath(sys.argv[1])
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 30
    work = sys.argv[3] if len(sys.argv) > 3 else tempfile.mkdtemp(prefix="hoct-crash-")
    keep = os.path.join(work, "keep")
    os.makedirs(keep, exist_ok=True)
    run([hoct, "phantom", "marschner-lobb", "-o", f"{work}/ml.nrrd", "--dims", "160,160,160"])
    # build: an old .hoct (u = 8) replaced by u = 2
    run([hoct, "build", f"{work}/ml.nrrd", "-u", "8", "-o", f"{work}/ml.hoct"])
    shutil.copy2(f"{work}/ml.hoct", f"{keep}/ml-u8.hoct")
    bad = trials("build", [hoct, "build", f"{work}/ml.nrrd", "-u", "2", "-o", f"{work}/ml.hoct"],
                 ["ml.hoct"], work, {"ml.hoct": f"{keep}/ml-u8.hoct"}, n)
    # surface --store: adds a section to the .hoct and writes a mesh over an old one
    run([hoct, "build", f"{work}/ml.nrrd", "-u", "2", "-o", f"{work}/ml.hoct"])
    shutil.copy2(f"{work}/ml.hoct", f"{keep}/ml-u2.hoct")
    run([hoct, "surface", f"{work}/ml.hoct", "--iso", "100", "-o", f"{work}/m.ply", "--no-store"])
    shutil.copy2(f"{work}/m.ply", f"{keep}/m-100.ply")
    bad += trials("surface", [hoct, "surface", f"{work}/ml.hoct", "--iso", "128", "-o",
                              f"{work}/m.ply", "--store"], ["ml.hoct", "m.ply"], work,
                  {"ml.hoct": f"{keep}/ml-u2.hoct", "m.ply": f"{keep}/m-100.ply"}, n)
    # cut: a brick folder and its JSON, over old ones (another budget)
    shutil.copy2(f"{keep}/ml-u2.hoct", f"{work}/ml.hoct")
    run([hoct, "cut", f"{work}/ml.hoct", "--budget", "2MiB", "--bricks", f"{work}/br", "-o",
         f"{work}/cut.json"])
    shutil.copytree(f"{work}/br", f"{keep}/br-2")
    shutil.copy2(f"{work}/cut.json", f"{keep}/cut-2.json")
    bad += trials("cut", [hoct, "cut", f"{work}/ml.hoct", "--budget", "8MiB", "--bricks",
                          f"{work}/br", "-o", f"{work}/cut.json"], ["br", "cut.json"], work,
                  {"br": f"{keep}/br-2", "cut.json": f"{keep}/cut-2.json",
                   "ml.hoct": f"{keep}/ml-u2.hoct"}, n)
    # concurrent writers
    run([hoct, "phantom", "sphere", "-o", f"{work}/s.nrrd", "--dims", "96,96,96"])
    lost = 0
    isos = [900, 930, 960, 990]
    for _ in range(n):
        run([hoct, "build", f"{work}/s.nrrd", "-u", "1", "-o", f"{work}/s.hoct"])
        ps = [subprocess.Popen([hoct, "surface", f"{work}/s.hoct", "--iso", str(v), "-o",
                                "/dev/null", "--store"], stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL) for v in isos]
        if any(p.wait() for p in ps):
            sys.exit("a concurrent surface run failed")
        info = json.loads(subprocess.run([hoct, "info", f"{work}/s.hoct", "--json"], check=True,
                                         capture_output=True).stdout)
        lost += len(isos) - len(info["surfaces"])
    print(f"concurrent: {n} trials of {len(isos)} surface runs on one .hoct, {lost} surfaces lost")
    if len(sys.argv) <= 3:
        shutil.rmtree(work)
    sys.exit(1 if bad or lost else 0)


if __name__ == "__main__":
    main()
