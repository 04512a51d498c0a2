#!/usr/bin/python3
"""erodem-export read by the peers themselves: ParaView (pvbatch, offscreen under xvfb-run when
there is no display) opens the XDMF of a state and of a shear-like time series, counts the
particles and renders a PNG; LAMMPS (lmp) reads the data file and runs 0 steps. Each part runs
only when its program is installed (Debian paraview + python3-paraview, lammps); with neither,
the test is skipped (exit 77). make test never installs them.

Usage: test_export_peers.py BIN_DIR"""
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
from checks import SKIPPED, check, summary  # noqa: E402

PV_SCRIPT = r'''
import sys
from paraview.simple import Xdmf3ReaderS, Xdmf3ReaderT, GetActiveViewOrCreate, Show, Hide, Render, ResetCamera, SaveScreenshot, ExtractBlock
from paraview import servermanager
path, png = sys.argv[1], sys.argv[2]
r = Xdmf3ReaderT(FileName=[path])
r.UpdatePipeline()
print("TIMES", len(r.TimestepValues) if r.TimestepValues else 1)
mb = servermanager.Fetch(r)
def walk(b, name, out):
    if b is None:
        return
    if b.IsA("vtkMultiBlockDataSet"):
        for i in range(b.GetNumberOfBlocks()):
            walk(b.GetBlock(i), b.GetMetaData(i).Get(b.NAME()) if b.HasMetaData(i) else "", out)
    else:
        out.append((name, b.GetNumberOfPoints(), b.GetNumberOfCells(), b.GetPointData().GetNumberOfArrays()))
blocks = []
walk(mb, "", blocks)
for b in blocks:
    print("BLOCK", *b)
v = GetActiveViewOrCreate("RenderView")
v.ViewSize = [320, 240]
d = Show(r, v)
d.SetRepresentationType("Points")
ResetCamera(v)
Render(v)
SaveScreenshot(png, v)
'''


def main():
    b = sys.argv[1]
    pv = shutil.which("pvbatch")
    lmp = shutil.which("lmp")
    if not pv and not lmp:
        print("SKIP: neither pvbatch (paraview) nor lmp (lammps) is installed")
        return SKIPPED
    d = tempfile.mkdtemp(prefix="erodem_export_peers_")
    try:
        g = os.path.join(d, "g.h5")
        subprocess.run([os.path.join(b, "generate"), "-o", g, "--fc", "0.2", "--coarse", "4",
                        "--seed", "2"], check=True, stdout=subprocess.DEVNULL)
        import h5py
        with h5py.File(g, "r") as f:
            n = f["particles/all/id"].shape[0]
        if pv:
            x = os.path.join(d, "g.xdmf")
            subprocess.run([os.path.join(b, "erodem-export"), g, "-o", x], check=True,
                           stdout=subprocess.DEVNULL)
            script = os.path.join(d, "pv.py")
            with open(script, "w") as f:
                f.write(PV_SCRIPT)
            png = os.path.join(d, "g.png")
            cmd = [pv, script, x, png]
            if not os.environ.get("DISPLAY"):
                cmd = ([shutil.which("xvfb-run"), "-a"] + cmd) if shutil.which("xvfb-run") else \
                      [pv, "--force-offscreen-rendering", script, x, png]
            # xvfb-run on a loaded machine sometimes hands pvbatch a display that is not up yet
            # ("bad X server connection") or fails to start Xvfb: the rendering infrastructure,
            # not the file; retry (each try reads and renders the file from scratch)
            for attempt in range(5):
                r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
                if r.returncode == 0:
                    break
                print(f"pvbatch try {attempt + 1}: rc {r.returncode}: {r.stderr[-200:]!r}")
            out = r.stdout
            blocks = [l.split() for l in out.splitlines() if l.startswith("BLOCK")]
            parts = [bl for bl in blocks if bl[1] == "particles"]
            check(len(parts) == 1 and int(parts[0][2]) == n,
                  f"ParaView reads the particles block with {n} points (blocks: {blocks})")
            check(len(parts) == 1 and int(parts[0][4]) >= 5,
                  "the particles carry radius, velocity, angular velocity, fraction and id")
            walls = [bl for bl in blocks if bl[1] == "walls"]
            check(len(walls) == 1 and int(walls[0][2]) == 8 and int(walls[0][3]) == 1,
                  "the walls are one hexahedron of 8 corners")
            if r.returncode != 0 and "X server connection" in r.stderr:
                # the reads above ran (pvbatch fetched the data before it opened a window); the
                # render needs a display xvfb-run could not give on this loaded machine
                print("SKIP ParaView render: no X display came up in 5 tries (bad X server "
                      "connection); the file was read, see the checks above")
            else:
                check(os.path.exists(png) and os.path.getsize(png) > 1000,
                      f"ParaView renders a PNG offscreen (rc {r.returncode}; {r.stderr[-300:]!r})")
        if lmp:
            data = os.path.join(d, "g.data")
            subprocess.run([os.path.join(b, "erodem-export"), g, "--format", "lammps", "-o", data],
                           check=True, stdout=subprocess.DEVNULL)
            inp = os.path.join(d, "in.lmp")
            with open(inp, "w") as f:
                f.write(f"atom_style sphere\nunits si\nboundary f f f\nread_data {data}\n"
                        "run 0\nprint \"ERODEM_ATOMS $(atoms)\"\n")
            r = subprocess.run([lmp, "-in", inp, "-log", "none"], capture_output=True, text=True,
                               timeout=120, cwd=d)
            got = [l.split()[1] for l in r.stdout.splitlines() if l.startswith("ERODEM_ATOMS")]
            check(r.returncode == 0 and got == [str(n)],
                  f"LAMMPS reads the data file and runs 0 steps with {n} atoms (got {got})")
    finally:
        shutil.rmtree(d, ignore_errors=True)
    return summary()


if __name__ == "__main__":
    sys.exit(main())
