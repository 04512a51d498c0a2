#!/usr/bin/env python3
"""A generated state file opens in h5py without our code, and the validator accepts it
and rejects a corrupted copy. usage: test_state_h5py.py BIN_DIR"""
import os
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from checks import check, check_unit_checks, summary, unstamp

here = os.path.dirname(os.path.abspath(__file__))
validator = os.path.join(here, "..", "..", "data-schema", "validate.py")
bindir = sys.argv[1]
d = tempfile.mkdtemp(prefix="erodem_py_")


f = os.path.join(d, "s.h5")
subprocess.run([os.path.join(bindir, "generate"), "-o", f, "--coarse", "10", "--fc", "0.25", "--seed", "2"],
               check=True, stdout=subprocess.DEVNULL)
with h5py.File(f, "r") as h:
    r = h["particles/all/radius"][:]
    x = h["particles/all/position"][:]
    fr = h["particles/all/fraction"][:]
    lo, hi = h["walls/lo"][:], h["walls/hi"][:]
    check(h.attrs["schema"] == "erodem.state", "schema attribute")
    check(x.shape == (r.size, 3), "position shape (N,3)")
    check(bool(np.all((x - r[:, None] >= lo) & (x + r[:, None] <= hi))), "particles inside the box")
    m = r ** 3
    fc = m[fr == 1].sum() / m.sum()
    check(abs(fc - h["summary"].attrs["fc"]) < 1e-12, "fc recomputed from particles = summary fc")
    check(abs(fc - 0.25) < 0.01, "fc near the target 0.25")
check(subprocess.run([sys.executable, validator, f]).returncode == 0, "validator accepts the file")




with open(f, "rb") as b:
    check(b.read(17) == b"erodem-sha256 v1 ", "the file carries its content checksum")
g = os.path.join(d, "extra.h5")
shutil.copy(f, g)
with h5py.File(g, "a") as h:
    h["particles/all/undocumented"] = np.zeros(3)
r = subprocess.run([sys.executable, validator, g], capture_output=True, text=True)
check(r.returncode == 1 and "SHA-256" in r.stdout, "validator rejects an edited file by its checksum")
unstamp(g)
check(subprocess.run([sys.executable, validator, g], stdout=subprocess.DEVNULL).returncode == 1,
      "validator rejects an undescribed dataset")
g2 = os.path.join(d, "missing.h5")
shutil.copy(f, g2)
with h5py.File(g2, "a") as h:
    del h["particles/all/velocity"]
unstamp(g2)
check(subprocess.run([sys.executable, validator, g2], stdout=subprocess.DEVNULL).returncode == 1,
      "validator rejects a missing required dataset")
g3 = os.path.join(d, "shape.h5")
shutil.copy(f, g3)
with h5py.File(g3, "a") as h:
    del h["particles/all/radius"]
    h["particles/all/radius"] = np.ones(3)
unstamp(g3)
check(subprocess.run([sys.executable, validator, g3], stdout=subprocess.DEVNULL).returncode == 1,
      "validator rejects an inconsistent dimension N")
with h5py.File(f, "r") as h:
    check(h["particles/all/position"].attrs.get("unit") == "m"
          and h["contacts/normal_force"].attrs.get("unit") == "N"
          and h["walls/stress_target"].attrs.get("unit") == "Pa" and int(h.attrs["units"]) == 1,
          "datasets carry their H5MD unit (m, N, Pa) and the file says so")
check_unit_checks(validator, f, d, (
        ("nounit.h5", lambda h: h["particles/all/velocity"].attrs.__delitem__("unit"),
         "validator rejects a dataset without its unit"),
        ("badunit.h5", lambda h: h["particles/all/radius"].attrs.__setitem__("unit", "mm"),
         "validator rejects a wrong unit")))
shutil.rmtree(d)
sys.exit(summary())
