"""Runs the Python tests against the AddressSanitizer + UBSan build of libhoct.so.

    run_sanitized.py LIBASAN LIBHOCT -- python3 -m pytest ...

The interpreter is not built with the sanitizers, so ASan's runtime must come first
(LD_PRELOAD), and libhoct.so is preloaded too, so that ASan knows the library from the start
and its reports name hoct's functions and lines (loaded later by dlopen, its frames are
misattributed). Memory errors and undefined behaviour abort the process (abort_on_error, the
build's -fno-sanitize-recover). Leak checking stays on, but the interpreter leaves much of
its own memory at exit: the reports go to a log, and the run fails only on a leak that was
allocated through hoct (a frame in src/ or libhoct), which would be the module's or the
library's. Every report is printed."""
import glob
import os
import re
import subprocess
import sys
import tempfile


def main():
    libasan, libhoct = sys.argv[1], sys.argv[2]
    cmd = sys.argv[sys.argv.index("--") + 1:]
    logdir = tempfile.mkdtemp(prefix="hoct-asan-")
    env = dict(os.environ)
    env["LD_PRELOAD"] = libasan + " " + libhoct
    env["HOCT_LIBRARY"] = libhoct
    env["ASAN_OPTIONS"] = "detect_leaks=1:abort_on_error=1:log_path=%s/asan" % logdir
    env["LSAN_OPTIONS"] = "exitcode=0"  # leaks are judged below
    env["HOCT_SANITIZED"] = "1"
    rc = subprocess.call(cmd, env=env)
    ours = []
    for log in sorted(glob.glob(os.path.join(logdir, "asan.*"))):
        text = open(log, errors="replace").read()
        for block in re.split(r"\n(?=(?:Direct|Indirect) leak of )", text):
            if not re.match(r"(Direct|Indirect) leak of ", block):
                if "ERROR: AddressSanitizer" in block or "runtime error" in block:
                    ours.append(block)  # a memory error: always ours to look at
                continue
            if re.search(r"/src/\w+/\w+\.c:\d+|libhoct\.so|/python/hoct/", block):
                ours.append(block)
        os.unlink(log)
    os.rmdir(logdir)
    for block in ours:
        sys.stderr.write(block.rstrip() + "\n\n")
    if ours:
        sys.stderr.write("run_sanitized: %d report(s) involve hoct\n" % len(ours))
        return 1
    return rc


if __name__ == "__main__":
    sys.exit(main())
