#!/usr/bin/env python3
"""An analysis file (analyze-micro of a compacted sample) opens in h5py without our code and
carries the H5MD unit of each dataset that has one; the validator rejects a dataset without
its unit or with another one, and accepts an older file without units (as for states:
test_state_h5py.py). usage: test_analysis_h5py.py BIN_DIR"""
import os
import shutil
import subprocess
import sys
import tempfile

import h5py

from checks import check, check_unit_checks, summary, unstamp

here = os.path.dirname(os.path.abspath(__file__))
validator = os.path.join(here, "..", "..", "data-schema", "validate.py")
bindir = sys.argv[1]
d = tempfile.mkdtemp(prefix="erodem_py_analysis_")


def tool(*args):
    subprocess.run([os.path.join(bindir, args[0])] + list(args[1:]), check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)



def validate(path):
    return subprocess.run([sys.executable, validator, path], capture_output=True, text=True)


s, c, a = (os.path.join(d, n) for n in ("s.h5", "c.h5", "a.h5"))
tool("generate", "-o", s, "--coarse", "4", "--fc", "0.2", "--seed", "3")
tool("compact", s, "-o", c, "--phi", "20")
tool("analyze-micro", c, "-o", a)
check(validate(a).returncode == 0, "validator accepts the analysis file")

want = {"wall_stress": "Pa", "stress/total": "Pa", "stress/CF": "Pa", "fabric/CC/H": "m",
        "fabric/total/principal": "m", "particles/internal_moment": "N m",
        "particles/mean_internal_moment": "N m", "particles/particle_stress": "Pa"}
with h5py.File(a, "r") as h:
    g = h["analyses/final"]
    check(int(h.attrs["units"]) == 1, "the file says its datasets carry units (/@units = 1)")
    got = {k: g[k].attrs.get("unit") for k in want}
    check(got == want, f"datasets carry their H5MD unit: {got}")
    check(all("unit" not in g[k].attrs for k in ("force_pdf/edges", "force_pdf/pdf", "particles/id",
                                                  "particles/class")),
          "dimensionless datasets and counts carry none")
    n_units = []
    h.visititems(lambda n, o: n_units.append(n) if "unit" in o.attrs else None)
    check(len(n_units) == 26, f"26 datasets with a unit ({len(n_units)})")

check_unit_checks(validator, a, d, (
        ("nounit.h5", lambda h: h["analyses/final/stress/CC"].attrs.__delitem__("unit"),
         "validator rejects a dataset without its unit"),
        ("badunit.h5", lambda h: h["analyses/final/fabric/CF/H"].attrs.__setitem__("unit", "mm"),
         "validator rejects a wrong unit")))
shutil.rmtree(d)
sys.exit(summary())
