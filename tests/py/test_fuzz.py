#!/usr/bin/env python3
"""Damaged files are refused, never crash (data-schema/README.md, content checksum): seeded bit flips and truncations of a
small file of each kind that a tool reads (a compacted state, an analysis, a pore network),
fed to every reader of that kind: only exit 3 (bad input) or 4 (I/O), no signal, no hang
(60 s each), nothing written; and the validator calls every mutant invalid.
usage: test_fuzz.py BIN_DIR [mutants per kind, default 40]"""
import os
import random
import shutil
import subprocess
import sys
import tempfile

from checks import check, summary

here = os.path.dirname(os.path.abspath(__file__))
validator = os.path.join(here, "..", "..", "data-schema", "validate.py")
bindir = os.path.abspath(sys.argv[1])
per_kind = int(sys.argv[2]) if len(sys.argv) > 2 else 40
d = tempfile.mkdtemp(prefix="erodem_fuzz_")


def tool(name, *args, **kw):
    return subprocess.run([os.path.join(bindir, name)] + list(args), capture_output=True,
                          timeout=kw.get("timeout", 600), cwd=d)


# the originals: a small compacted sample with contacts, its analysis, its pore network
assert tool("generate", "-o", "g.h5", "--fc", "0.3", "--coarse", "4", "--seed", "3").returncode == 0
assert tool("compact", "g.h5", "-o", "c.h5", "--phi", "30", "--threads", "1").returncode == 0
assert tool("analyze-micro", "c.h5", "-o", "a.h5").returncode == 0
assert tool("build-porenet", "-i", "c.h5", "-o", "n.h5", "--skeleton-only").returncode == 0

# readers of each kind; "M" is the mutant, outputs go to names that must never appear
readers = {
    "c.h5": [["analyze-micro", "M", "-o", "out1.h5"],
             ["shear", "-i", "M", "-o", "out2.h5", "--final-strain", "0.001"],
             ["compact", "M", "-o", "out3.h5", "--phi", "30"],
             ["build-porenet", "-i", "M", "-o", "out4.h5"],
             ["extract-random", "-i", "M", "-o", "out5.h5", "--mu-e", "0.01"],
             ["transport-fines", "-i", "M", "-o", "out6.h5", "--fates", "out7.h5"]],
    "a.h5": [["rev-stats", "--set", "M", "a.h5", "-o", "out8.csv"]],
    "n.h5": [["transport-fines", "-i", "c.h5", "--network", "M", "-o", "out6.h5", "--fates", "out7.h5"]],
}
rng = random.Random(2026)
bad_exit, hangs, written, accepted_by_validator, n_runs = [], [], [], [], 0
for orig, cmds in readers.items():
    data = open(os.path.join(d, orig), "rb").read()
    for k in range(per_kind):
        m = bytearray(data)
        if k % 5 == 4:  # a truncation
            m = m[:rng.randrange(len(m))]
            what = "truncated at %d" % len(m)
        else:  # one flipped bit
            i = rng.randrange(len(m))
            m[i] ^= 1 << rng.randrange(8)
            what = "bit flip at byte %d" % i
        mp = os.path.join(d, "M")
        open(mp, "wb").write(bytes(m))
        v = subprocess.run([sys.executable, validator, mp], capture_output=True, timeout=120)
        if v.returncode == 0:
            accepted_by_validator.append((orig, what))
        for cmd in cmds:
            n_runs += 1
            try:
                r = tool(*cmd, timeout=60)
            except subprocess.TimeoutExpired:
                hangs.append((orig, what, cmd[0]))
                continue
            if r.returncode not in (3, 4):
                bad_exit.append((orig, what, cmd[0], r.returncode, r.stderr[-200:]))
            for f in os.listdir(d):
                if f.startswith("out"):
                    written.append((orig, what, cmd[0], f))
                    os.remove(os.path.join(d, f))

print("%d reader runs on %d mutants" % (n_runs, per_kind * len(readers)))
check(not bad_exit, "every reader exits 3 or 4 on every mutant (no crash, no acceptance): %s" % bad_exit[:5])
check(not hangs, "no reader hangs: %s" % hangs[:5])
check(not written, "nothing written on a mutant: %s" % written[:5])
check(not accepted_by_validator, "the validator calls every mutant invalid: %s" % accepted_by_validator[:5])
shutil.rmtree(d)
sys.exit(summary())
