#!/usr/bin/python3
"""pipeline/validate/summary.md is what the committed pieces fc<F>.md give.

    /usr/bin/python3 tests/py/test_validate_summary.py [BIN_DIR]

Runs `pipeline/validate/combine.py --check` on the repository (must pass), then on copies:
one piece's own (q/p)_max edited must fail the check (exit 1: the check can fail), a piece
whose table has other columns or no row of its own fine content must be refused (exit 2).
Prints "N passed, M failed"; exits 1 on any failure.
"""
import os
import shutil
import subprocess
import sys
import tempfile

REPO = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import check, summary

COMBINE = os.path.join(REPO, "pipeline", "validate", "combine.py")


def run(*args):
    return subprocess.run([sys.executable, COMBINE, *args], capture_output=True, text=True)


r = run("--check")
check(r.returncode == 0, "summary.md is up to date with the pieces: " + (r.stdout + r.stderr).strip())

with tempfile.TemporaryDirectory() as d:
    src = os.path.join(REPO, "pipeline", "validate")
    for f in os.listdir(src):
        if f.endswith(".md"):
            shutil.copy(os.path.join(src, f), d)
    check(run("--check", "--dir", d).returncode == 0, "a copy of the pieces passes")
    p = os.path.join(d, "fc0.25.md")
    text = open(p).read()
    edited = text.replace("| 1.8735 |", "| 1.8736 |", 1)
    check(edited != text, "the fc 0.25 dense (q/p)_max is in its piece")
    open(p, "w").write(edited)
    r = run("--check", "--dir", d)
    check(r.returncode == 1 and "is not what the pieces give" in r.stderr,
          "an edited piece fails the check (exit 1)")
    open(p, "w").write(text.replace("| fc | density | particles |", "| fc | density | N |", 1))
    r = run("--dir", d)
    check(r.returncode == 2 and "fc0.25.md" in r.stderr, "a piece with other columns is refused naming it")
    lines = [l for l in text.splitlines() if not l.startswith("| 0.25 |")]
    open(p, "w").write("\n".join(lines) + "\n")
    r = run("--dir", d)
    check(r.returncode == 2 and "no row of its own fine content" in r.stderr,
          "a piece without its own rows is refused")

sys.exit(summary())
