#!/usr/bin/python3
"""What `shear --stop-past-peak D --peak-drop F` would have given on finished shears: the rule
applied to each file's series (observables eps_1 and q_over_p), its stop strain, the peak up to
the stop against the whole run's, and the fraction of the strain it needs. Check a kind of
sample with it before a set uses the option (README "Sample size (REV)").
   pipeline/rev/stop_rule_check.py [--past 0.03] [--drop 0.05] SHEAR.h5 ..."""
import argparse
import h5py


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="+")
    ap.add_argument("--past", type=float, default=0.03)
    ap.add_argument("--drop", type=float, default=0.05)
    a = ap.parse_args()
    for p in a.files:
        with h5py.File(p, "r") as f:
            e = f["observables/eps_1/value"][:]
            q = f["observables/q_over_p/value"][:]
        best, eb, stop = -1e300, 0.0, None
        for i in range(len(e)):  # the tool's rule: the row is recorded, then tested
            if q[i] > best:
                best, eb = q[i], e[i]
            if i > 0 and e[i] >= eb + a.past and q[i] <= (1 - a.drop) * best:
                stop = i
                break
        full, ef = q.max(), e[q.argmax()]
        if stop is None:
            print(f"{p}: no stop; peak {full:.4f} at {ef:.3f}")
        else:
            qs = q[: stop + 1]
            print(f"{p}: stop at {e[stop]:.3f}: peak {qs.max():.4f} at {e[qs.argmax()]:.3f}; "
                  f"whole run {full:.4f} at {ef:.3f}; same peak {qs.max() == full}; "
                  f"strain fraction {e[stop] / e[-1]:.2f}")


if __name__ == "__main__":
    main()
