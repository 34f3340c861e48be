"""hoct.cdef, the declarations cffi lays the structs out from, must be the headers' own:
every declaration in it (typedefs, structs, enums, prototypes, #defines) must appear token
for token in include/hoct/*.h (HOCT_API and comments aside). A signature or struct changed in
a header makes this fail, where cffi's ABI mode would otherwise read memory wrongly."""
import glob
import os
import re

import hoct
from conftest import REPO

CDEF = os.path.join(REPO, "python", "hoct", "hoct.cdef")
HEADERS = sorted(glob.glob(os.path.join(REPO, "include", "hoct", "*.h")))


def statements(text):
    """Top-level C declarations, normalised: comments, preprocessor lines, extern "C" and
    HOCT_API dropped, whitespace collapsed, none around punctuation."""
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    text = re.sub(r"//[^\n]*", " ", text)
    text = re.sub(r'#ifdef __cplusplus\s*(extern "C" \{|\})\s*#endif', " ", text)
    text = "\n".join(l for l in text.split("\n") if not l.lstrip().startswith("#"))
    text = text.replace("HOCT_API", " ")
    out, cur, depth = [], [], 0
    for ch in text:
        cur.append(ch)
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        elif ch == ";" and depth == 0:
            s = re.sub(r"\s+", " ", "".join(cur)).strip()
            s = re.sub(r"\s*([{}()\[\];,*=])\s*", r"\1", s)
            out.append(s)
            cur = []
    return out


def defines(text):
    return set(re.findall(r"^\s*#define\s+(\w+)\s+(\S+)", text, flags=re.M))


def test_cdef_is_a_copy_of_the_headers():
    assert HEADERS, "no headers under %s" % REPO
    header_text = "\n".join(open(h, encoding="utf-8").read() for h in HEADERS)
    have = set(statements(header_text))
    cdef = open(CDEF, encoding="utf-8").read()
    decls = statements(cdef)
    assert len(decls) > 40
    missing = [d for d in decls if d not in have]
    assert not missing, "hoct.cdef declarations not found in include/hoct/*.h:\n  " + \
        "\n  ".join(missing)
    lost = defines(cdef) - defines(header_text)
    assert not lost, "hoct.cdef #defines not in the headers: %s" % sorted(lost)


def test_the_imported_package_uses_this_cdef():
    """The package under test (the build tree's copy) reads the source's declarations."""
    used = os.path.join(os.path.dirname(hoct.__file__), "hoct.cdef")
    assert open(used, "rb").read() == open(CDEF, "rb").read(), "rebuild: %s is stale" % used


def test_the_check_sees_a_change():
    """The comparison is not vacuous: one changed type, name or field is caught."""
    header_text = "\n".join(open(h, encoding="utf-8").read() for h in HEADERS)
    have = set(statements(header_text))
    for changed in ("int64_t hoct_cut_texel_position(const hoct_cut_node *n, int border, "
                    "const int64_t dims[3], int a, int ti);",
                    "typedef struct hoct_focus { int has_box; int world; double box[6]; "
                    "int has_range; double lo, hi; double falloff; } hoct_focus;"):
        assert statements(changed)[0] not in have


def test_the_loaded_library_is_this_version():
    assert hoct.version() == "%d.%d.%d" % tuple(
        int(re.search(r"#define HOCT_VERSION_%s (\d+)" % part,
                      open(os.path.join(REPO, "include", "hoct", "common.h")).read()).group(1))
        for part in ("MAJOR", "MINOR", "PATCH"))
