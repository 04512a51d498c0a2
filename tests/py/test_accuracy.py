#!/usr/bin/env python3
"""`make accuracy` (pipeline/accuracy/accuracy.py) runs end to end on a tiny sample
(--quick): every sweep's table is written, its last row is the reference, every error is
a finite number, and the JSON holds the runs' wall times. usage: test_accuracy.py BIN_DIR"""
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

from checks import check, failed, summary

here = os.path.dirname(os.path.abspath(__file__))
script = os.path.join(here, "..", "..", "pipeline", "accuracy", "accuracy.py")
bindir = sys.argv[1]
d = tempfile.mkdtemp(prefix="erodem_acc_")


r = subprocess.run([sys.executable, script, "--bin", bindir, "--out", d, "--coarse", "8",
                    "--quick", "--jobs", "2"], capture_output=True, text=True)
check(r.returncode == 0, f"accuracy.py exits 0 ({r.stderr.strip()[-300:]})")
md = open(os.path.join(d, "accuracy.md")).read() if r.returncode == 0 else ""
tables = re.split(r"\n### ", md)[1:]
titles = [t.split("\n")[0] for t in tables]
for want in ("--servo-inertia", "--growth-rate", "--unbalanced-tol", "--dt-safety", "--strain-rate",
             "--density-scaling", "--delta-mu-e", "build-porenet --tol", "spread"):
    check(any(want in t for t in titles), f"a table for {want}")
for t in tables:
    rows = [l for l in t.split("\n") if l.startswith("| ") and not l.startswith("| value")]
    check(len(rows) >= 2 and rows[-1].rstrip(" |").endswith("ref"), f"{t.split(chr(10))[0]}: last row is the reference")
    for l in rows[:-1]:
        cells = [c.strip() for c in l.strip("|").split("|")]
        errs = cells[-1:]  # the last column is always an error
        check(all(math.isfinite(float(c)) and float(c) >= 0 for c in errs), f"finite error in '{l[:40]}'")
runs = json.load(open(os.path.join(d, "accuracy.json"))) if r.returncode == 0 else {}
check(all(row[1]["wall_time_s"] > 0 for v in runs.values() for row in v), "every run has a wall time")
if not failed:
    shutil.rmtree(d)
sys.exit(summary())
