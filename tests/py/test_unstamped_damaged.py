#!/usr/bin/env python3
"""Files without erodem's checksum (another program's, or ours from before 2026-12-16) are read
once in a child process before the real read (lib/io/h5.cpp probe_unstamped): libhdf5 1.10.8
crashes (SIGSEGV in H5HG_read) on tests/data/fuzz/crash-d406bd18.h5 and loops for ever on
timeout-3bae3b.h5 (libFuzzer findings of make fuzz, user block cleared). Every reader must
refuse both with exit 3 and a "damaged file" message, write nothing, and still accept an
undamaged unstamped file.
usage: test_unstamped_damaged.py BIN_DIR"""
import os
import shutil
import subprocess
import sys
import tempfile

from checks import check, summary

here = os.path.dirname(os.path.abspath(__file__))
data = os.path.join(here, "..", "data", "fuzz")
bindir = os.path.abspath(sys.argv[1])
d = tempfile.mkdtemp(prefix="erodem_unstamped_")


def tool(name, *args):
    return subprocess.run([os.path.join(bindir, name)] + list(args), capture_output=True,
                          text=True, timeout=300, cwd=d)


readers = [["analyze-micro", "M", "-o", "out1.h5"],
           ["build-porenet", "-i", "M", "-o", "out2.h5"],
           ["transport-fines", "-i", "M", "-o", "out3.h5", "--fates", "out4.h5"]]
for name in sorted(os.listdir(data)):
    shutil.copy(os.path.join(data, name), os.path.join(d, "M"))
    # the hang costs the probe's 20 s: one reader is enough for it
    for cmd in readers if name.startswith("crash") else readers[:1]:
        r = tool(*cmd)
        check(r.returncode == 3 and "damaged file" in r.stderr,
              f"{cmd[0]} refuses {name}: exit {r.returncode}, {r.stderr.strip()[-120:]}")
        out = [f for f in os.listdir(d) if f.startswith("out")]
        check(not out, f"{cmd[0]} wrote nothing for {name} {out}")

# an undamaged file without the checksum (its user block cleared) reads as before
assert tool("generate", "-o", "g.h5", "--fc", "0.3", "--coarse", "4", "--seed", "3").returncode == 0
with open(os.path.join(d, "g.h5"), "r+b") as fh:
    fh.write(b"\0" * 512)
r = tool("build-porenet", "-i", "g.h5", "-o", "n.h5")
check(r.returncode == 0, f"an undamaged unstamped file is read: exit {r.returncode} {r.stderr[-200:]}")
shutil.rmtree(d)
sys.exit(summary())
