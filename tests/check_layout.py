#!/usr/bin/env python3
"""The library's architecture, checked on its object files.

Reads the symbols each object of libhoct defines and uses (nm) and asserts:
  1. stage order: a file calls only into its own stage or an earlier one
     (util -> io, gen, file -> tree -> focus -> surface, cut -> mesh -> render);
  2. no circles: no two files of the library call each other, directly or through others;
  3. one door: a file includes another stage's internal header only if it is that stage's
     door (DOORS; util/ is a toolbox any stage may include);
  4. one naming rule: every global the library defines is a public hoct_* name declared in
     include/ (and exported), or an internal name with its stage's prefix (hidden);
  5. the shared library exports exactly the public API, and so does the static one (its
     internal symbols are local);
  6. the library allocates only through util/alloc.h: no file but util/alloc.c calls malloc,
     calloc, realloc, strdup or their kin (CODING.md, "Memory").
Usage: check_layout.py BUILD_DIR SOURCE_DIR [LIBHOCT_SO [LIBHOCT_A]]
"""
import os, re, subprocess, sys

ORDER = ["util", "io", "gen", "file", "tree", "focus", "surface", "cut", "mesh", "render"]
RANK = {"util": 0, "io": 1, "gen": 1, "file": 1, "tree": 2, "focus": 3, "surface": 4,
        "cut": 4, "mesh": 5, "render": 6, "generated": 4}
# Internal prefixes per stage (the naming rule in CODING.md).
PREFIX = {"util": "util_", "io": "io_", "gen": "gen_", "file": "file_", "tree": "tree_",
          "focus": "focus_", "surface": "surf_", "cut": "cut_", "mesh": "mesh_",
          "render": "render_", "generated": "surf_"}


DOORS = {"file/container.h", "tree/interp.h", "focus/focus_internal.h",
         "surface/surface_internal.h", "render/render_internal.h"}


def nm(path, *flags):
    out = subprocess.run(["nm", *flags, path], capture_output=True, text=True, check=True).stdout
    return [l.split() for l in out.splitlines() if l.strip()]


def main():
    build, src = sys.argv[1], sys.argv[2]
    so = sys.argv[3] if len(sys.argv) > 3 else None
    ar = sys.argv[4] if len(sys.argv) > 4 else None
    objdir = os.path.join(build, "CMakeFiles", "hoct_objects.dir")
    objs = []
    for root, _, files in os.walk(objdir):
        for f in files:
            if f.endswith(".o"):
                objs.append(os.path.join(root, f))
    if not objs:
        print(f"no object files under {objdir}")
        return 1
    defs, uses, stage, name = {}, {}, {}, {}
    for o in sorted(objs):
        rel = os.path.relpath(o, objdir)
        parts = rel.split(os.sep)
        st = parts[1] if parts[0] == "src" else "surface"
        key = "/".join(parts[1:] if parts[0] == "src" else parts)[:-2]
        if parts[0] == "src" and not os.path.exists(os.path.join(src, "src", key)):
            continue  # a stale object of a source that was removed or moved
        stage[key], name[key] = st, key
        d, u = set(), set()
        for f in nm(o):
            if len(f) == 3 and f[1] in "TDBRVWC":
                # a C++ file's weak symbols are inline code and templates of the headers it
                # uses (GDCM, the standard library), not names of ours
                if rel.endswith(".cc.o") and f[1] in "VW":
                    continue
                if not f[2].startswith("__"):  # the compiler's own (sanitizers' __odr_asan.*)
                    d.add(f[2])
            elif len(f) == 2 and f[0] == "U":
                u.add(f[1])
        defs[key], uses[key] = d, u
    owner = {}
    for k, d in defs.items():
        for s in d:
            owner[s] = k
    edges = {k: set() for k in defs}
    for k, u in uses.items():
        for s in u:
            if s in owner and owner[s] != k:
                edges[k].add(owner[s])
    bad = 0
    for k in sorted(edges):
        for t in sorted(edges[k]):
            if RANK[stage[t]] > RANK[stage[k]] or (RANK[stage[t]] == RANK[stage[k]] and
                                                    stage[t] != stage[k]):
                print(f"stage order: {k} ({stage[k]}) calls {t} ({stage[t]})")
                bad += 1
    # circles: Tarjan's strongly connected components
    index, low, onstack, stack, sccs, counter = {}, {}, set(), [], [], [0]
    sys.setrecursionlimit(10000)

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        onstack.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in onstack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                onstack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                sccs.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    for c in sccs:
        print("circle: " + " <-> ".join(c))
        bad += 1
    # doors
    for root, _, files in os.walk(os.path.join(src, "src")):
        for f in sorted(files):
            if not f.endswith((".c", ".h")):
                continue
            p = os.path.join(root, f)
            st = os.path.relpath(p, os.path.join(src, "src")).split(os.sep)[0]
            for h in re.findall(r'#include "([a-z]+/[a-z_]+\.h)"', open(p).read()):
                hs = h.split("/")[0]
                if hs not in ("hoct", "util", st) and h not in DOORS:
                    print(f"door: {os.path.relpath(p, src)} includes {h}, not a door of {hs}/")
                    bad += 1
    # naming
    public = set()
    for root, _, files in os.walk(os.path.join(src, "include")):
        for f in files:
            if f.endswith(".h"):
                text = open(os.path.join(root, f)).read()
                public |= set(re.findall(r"\b(hoct_[a-z0-9_]+)\s*\(", text))
                public |= set(re.findall(r"extern\s+[^;]*?\b(hoct_[a-z0-9_]+)\s*(?:\[|;)", text))
    for k, d in sorted(defs.items()):
        for s in sorted(d):
            if s in public:
                continue
            if not s.startswith(PREFIX[stage[k]]):
                print(f"naming: {k} defines {s}: neither public nor {PREFIX[stage[k]]}*")
                bad += 1
    # allocations
    direct = {"malloc", "calloc", "realloc", "reallocarray", "strdup", "strndup", "posix_memalign",
              "aligned_alloc", "memalign", "valloc"}
    for k in sorted(uses):
        if k != "util/alloc.c":
            for s in sorted(uses[k] & direct):
                print(f"allocation: {k} calls {s}: use util/alloc.h")
                bad += 1
    if so:
        exported = {f[2] for f in nm(so, "-D", "--defined-only") if len(f) == 3 and f[1] in "TDBR"}
        for s in sorted(exported - public):
            print(f"exported: {s} is not in the public headers")
            bad += 1
        for s in sorted((public & set(owner)) - exported):
            print(f"not exported: {s} is public but hidden")
            bad += 1
    if ar:
        glob = {f[2] for f in nm(ar, "-g", "--defined-only") if len(f) == 3 and f[1] in "TDBRVW"
                and not f[2].startswith("__")}
        for s in sorted(glob - public):
            print(f"static library: {s} is global but not in the public headers")
            bad += 1
        for s in sorted((public & set(owner)) - glob):
            print(f"static library: {s} is public but not global")
            bad += 1
    files = len(defs)
    nedges = sum(len(e) for e in edges.values())
    print(f"{files} files, {nedges} calls between files, {bad} problems")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
