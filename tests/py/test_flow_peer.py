#!/usr/bin/python3
"""flow-porenet against YADE's FlowEngine on the same packings (pipeline/peer/peer_flow.py:
150 coarse spheres compacted at phi_c 0, 15 and 35 deg, flow along x). The two codes use
different conductance laws (data-schema/flow.md "Against YADE"), so the test checks the order
of magnitude of the ratio, that it does not drift with porosity, and that both follow the
porosity trend. Skipped (exit 77) when yade is not installed; make test never installs it.

Usage: test_flow_peer.py BIN_DIR"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
from checks import SKIPPED, check, summary  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    if not shutil.which("yade"):
        print("SKIP: yade is not installed")
        return SKIPPED
    d = tempfile.mkdtemp(prefix="erodem_flow_peer_")
    try:
        subprocess.run(["/usr/bin/python3", os.path.join(HERE, "..", "..", "pipeline", "peer",
                                                         "peer_flow.py"),
                        "--bin", sys.argv[1], "--out", d], check=True)
        rows = json.load(open(os.path.join(d, "peer_flow.json")))
        check(len(rows) == 3, "three porosities")
        ratios = [w["k_yade"] / w["k_erodem"] for w in rows]
        for w, q in zip(rows, ratios):
            # measured 2026-12-16: 3.6, 3.1, 3.3 (series law, bands of D_max)
            check(1.0 <= q <= 10.0, f"phi_c {w['phi_c']:g}: YADE / erodem = {q:.2f} within 1-10")
        check(max(ratios) / min(ratios) < 1.5, f"the ratio does not drift with porosity {ratios}")
        for key in ("k_erodem", "k_yade"):
            ks = [w[key] for w in rows]
            check(ks[0] < ks[2] and all(w["n"] < rows[-1]["n"] for w in rows[:-1]),
                  f"{key} grows from the densest to the loosest packing {ks}")
    finally:
        shutil.rmtree(d, ignore_errors=True)
    return summary()


if __name__ == "__main__":
    sys.exit(main())
