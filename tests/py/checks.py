"""What the Python tests share: check() prints a PASS/FAIL line and counts it;
summary() prints "N passed, M failed" and returns the exit code (1 on any failure);
unstamp() and the unit checks are shared by the files' h5py tests."""
import os
import shutil
import subprocess
import sys

passed, failed = [], []
SKIPPED = 77  # exit code of a test that cannot run here: CTest shows it as skipped, not passed


def check(cond, what):
    (passed if cond else failed).append(what)
    print(("PASS " if cond else "FAIL ") + what, flush=True)
    return cond


def summary():
    print(f"{len(passed)} passed, {len(failed)} failed")
    return 1 if failed else 0


def unstamp(path):
    """clear erodem's content checksum (the 512-byte user block): an edited file is then read
    as one from another program, so the schema checks are what rejects it"""
    with open(path, "r+b") as b:
        b.write(bytes(512))


def check_unit_checks(validator, src, d, edits):
    """each (name, edit, what) of edits: a copy of src edited by edit(h5py file) must be
    rejected by the validator for its unit; then a copy without any unit and without /@units
    (a file from before units) must be accepted"""
    import h5py
    for name, edit, what in edits:
        gu = os.path.join(d, name)
        shutil.copy(src, gu)
        with h5py.File(gu, "a") as h:
            edit(h)
        unstamp(gu)
        r = subprocess.run([sys.executable, validator, gu], capture_output=True, text=True)
        check(r.returncode == 1 and "unit" in r.stdout, f"{what}: {r.stdout.strip()[-160:]}")
    gold = os.path.join(d, "old.h5")
    shutil.copy(src, gold)
    with h5py.File(gold, "a") as h:
        del h.attrs["units"]
        h.visititems(lambda n, o: o.attrs.__delitem__("unit") if "unit" in o.attrs else None)
    unstamp(gold)
    r = subprocess.run([sys.executable, validator, gold], stdout=subprocess.DEVNULL)
    check(r.returncode == 0, "validator accepts an older file without units")
