#!/usr/bin/python3
"""Relative density of a compacted state: Dr = (e_max - e)/(e_max - e_min) (METHODS 3.2),
with e, e_max, e_min the void ratios (METHODS 3.4) of STATE, LOOSE and DENSE
(their /summary@e, as compact reads them).
Usage: reldens.py STATE LOOSE DENSE  -> prints Dr clipped to [0, 1] (a warning on stderr
when clipped). Used by Makefile.runs for the level-1 branch of a target-e_c state."""
import sys

import h5py
import numpy as np


def void_ratio(path):
    """The state's /summary@e (what compact reads from --emax-file/--emin-file), else
    e = (V - V_s)/V_s with V between the inner wall faces (METHODS 3.4)."""
    with h5py.File(path, "r") as f:
        if "summary" in f and "e" in f["summary"].attrs:
            return float(f["summary"].attrs["e"])
        lo, hi = f["walls/lo"][()], f["walls/hi"][()]
        r = f["particles/all/radius"][()]
    v = float(np.prod(hi - lo))
    vs = float(np.sum(4.0 / 3.0 * np.pi * r**3))
    return (v - vs) / vs


def main(argv):
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    e, emax, emin = (void_ratio(p) for p in argv[1:4])
    if not emax > emin:
        print(f"reldens: e_max {emax:.4f} <= e_min {emin:.4f}", file=sys.stderr)
        return 3
    dr = (emax - e) / (emax - emin)
    if dr < 0 or dr > 1:
        print(f"reldens: warning: Dr = {dr:.4f} outside [0, 1], clipped", file=sys.stderr)
        dr = min(1.0, max(0.0, dr))
    print(f"{dr:.6f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
