"""Reading a campaign folder (Makefile.runs' layout) into records, with h5py only.

Every value keeps the file it came from (`src`), so the report can give the provenance
of every number. Files that are absent give None; nothing here writes anything.

Layout (see Makefile.runs): runs/<c>/fc<fc>/sample.h5, fc<fc>/<d>.h5 (compacted),
fc<fc>/<d>/<branch>.h5 with <branch>.shear.h5, <branch>.analysis.h5,
<branch>.shear.analysis.h5, and fc<fc>/<d>/porenet-<criterion>.h5.
"""
import json
import os
import re
from dataclasses import dataclass, field

import h5py
import numpy as np

METHOD_ORDER = ["intact", "level1", "random", "forcechain", "moment", "level3", "level3flow"]
METHOD_LABEL = {
    "intact": "intact",
    "level1": "level 1 (reconstituted at fc')",
    "random": "level 2, random",
    "forcechain": "level 2, force chain",
    "moment": "level 2, internal moment",
    "level3": "level 3, transport",
    "level3flow": "level 3 under flow (largest i)",
}
BRANCH_RE = re.compile(r"^(intact|level3flow|level3|(level1|random|forcechain|moment)-([0-9.eE+-]+))$")


def density_key(d):
    """Order densities loose, dr (increasing), ec (decreasing), dense."""
    if d == "loose":
        return (0, 0.0)
    if d == "dense":
        return (3, 0.0)
    if d.startswith("dr"):
        return (1, float(d[2:]))
    if d.startswith("ec"):
        return (2, -float(d[2:]))
    return (4, 0.0)


def density_label(d):
    if d == "loose":
        return "loose (e_max)"
    if d == "dense":
        return "dense (e_min)"
    if d.startswith("dr"):
        return f"D_r = {100 * float(d[2:]):g} %"
    if d.startswith("ec"):
        return f"e_c = {d[2:]}"
    return d


def _attrs(obj):
    out = {}
    for k, v in obj.attrs.items():
        if isinstance(v, bytes):
            v = v.decode()
        elif isinstance(v, np.ndarray) and v.shape == ():
            v = v.item()
        elif isinstance(v, np.generic):
            v = v.item()
        out[k] = v
    return out


def exists(path):
    return path is not None and os.path.exists(path)


def void_ratios_of_state(path):
    """e, e_c, e_f, fc from a state file's particles and walls (METHODS 3.4)."""
    with h5py.File(path, "r") as f:
        lo, hi = f["walls/lo"][()], f["walls/hi"][()]
        r = f["particles/all/radius"][()]
        fr = f["particles/all/fraction"][()]
    v = float(np.prod(hi - lo))
    vol = 4.0 / 3.0 * np.pi * r**3
    vs = float(vol.sum())
    fc = float(vol[fr == 1].sum() / vs) if vs > 0 else float("nan")
    e = (v - vs) / vs
    e_c = (e + fc) / (1 - fc) if fc < 1 else float("nan")
    e_f = e / fc if fc > 0 else float("nan")
    return {"e": e, "e_c": e_c, "e_f": e_f, "fc": fc, "porosity": (v - vs) / v, "N": int(r.size)}


def read_summary(path):
    with h5py.File(path, "r") as f:
        return _attrs(f["summary"]) if "summary" in f else {}


def read_provenance(path):
    with h5py.File(path, "r") as f:
        pv = _attrs(f["provenance"]) if "provenance" in f else {}
        pv["kind"] = f.attrs.get("kind", f.attrs.get("schema", b""))
        if isinstance(pv["kind"], bytes):
            pv["kind"] = pv["kind"].decode()
    return pv


def read_series(path):
    """The /observables time series of a state file: {name: array}."""
    out = {}
    with h5py.File(path, "r") as f:
        if "observables" not in f:
            return out
        for k in f["observables"]:
            g = f["observables"][k]
            if isinstance(g, h5py.Group) and "value" in g:
                out[k] = g["value"][()]
    return out


def read_analysis(path):
    """{label: scalars} of an analysis file (data-schema/analysis.md)."""
    out = {}
    with h5py.File(path, "r") as f:
        if "analyses" not in f:
            return out
        for label in f["analyses"]:
            out[label] = _attrs(f["analyses"][label])
    return out


def read_porenet(path):
    """Cumulative pore/constriction size distributions and quantiles of a porenet file."""
    out = {"dist": {}, "quantiles": {}, "summary": {}}
    with h5py.File(path, "r") as f:
        if "distributions" in f:
            g = f["distributions"]
            for k in g:
                if isinstance(g[k], h5py.Group) and "diameter" in g[k] and "cumulative" in g[k]:
                    out["dist"][k] = (g[k]["diameter"][()], g[k]["cumulative"][()])
            out["quantiles"] = _attrs(g)
        if "summary" in f:
            out["summary"] = _attrs(f["summary"])
    return out


@dataclass
class Compacted:
    fc_tok: str
    fc: float
    density: str
    path: str
    voids: dict = field(default_factory=dict)  # e, e_c, e_f, fc, porosity from the state
    analysis: dict = field(default_factory=dict)  # label -> scalars (intact.analysis.h5)
    analysis_path: str = None


@dataclass
class Branch:
    fc_tok: str
    fc: float
    density: str
    method: str
    mu_tok: str  # None for intact, level3 and level3flow
    mu: float
    state: str
    shear: str = None
    analysis: str = None  # before shear
    shear_analysis: str = None
    summary: dict = field(default_factory=dict)  # of the state (eroded: mu_e etc.)
    shear_summary: dict = field(default_factory=dict)
    series: dict = field(default_factory=dict)
    pre: dict = field(default_factory=dict)  # analysis scalars before shear (label -> dict)
    post: dict = field(default_factory=dict)  # analysis scalars of the shear (label -> dict)

    @property
    def mu_actual(self):
        """Removed mass fraction: the eroded file's mu_e (level 2, 3), else the nominal one."""
        v = self.summary.get("mu_e")
        if isinstance(v, (int, float)):
            return float(v)
        return self.mu if self.mu is not None else 0.0

    @property
    def name(self):
        return self.method if self.mu_tok is None else f"{self.method}-{self.mu_tok}"


@dataclass
class Campaign:
    root: str
    name: str
    compacted: list = field(default_factory=list)
    branches: list = field(default_factory=list)
    porenets: list = field(default_factory=list)  # (fc_tok, fc, density, criterion, path, data)
    stages: list = field(default_factory=list)  # expected stage files (Makefile.runs list)
    files: list = field(default_factory=list)  # every .h5 file read (provenance table)

    def rel(self, path):
        return os.path.relpath(path, self.root)

    def intact(self, fc_tok, density):
        for b in self.branches:
            if b.fc_tok == fc_tok and b.density == density and b.method == "intact":
                return b
        return None


def _fc_dirs(root):
    for name in sorted(os.listdir(root)):
        p = os.path.join(root, name)
        if name.startswith("fc") and os.path.isdir(p):
            try:
                yield name[2:], float(name[2:]), p
            except ValueError:
                pass


def load(root, name=None):
    """Read everything there is in a campaign folder."""
    c = Campaign(root=root, name=name or os.path.basename(os.path.normpath(root)))
    stages_file = os.path.join(root, "stages.txt")
    if os.path.exists(stages_file):
        with open(stages_file) as fh:
            c.stages = [os.path.join(root, s) for s in fh.read().split() if s]
    seen = set()

    def note(path):
        real = os.path.realpath(path)
        if real not in seen:
            seen.add(real)
            c.files.append(path)

    for fc_tok, fc, d in _fc_dirs(root):
        for fn in sorted(os.listdir(d)):
            p = os.path.join(d, fn)
            if not fn.endswith(".h5") or fn == "sample.h5" or ".analysis" in fn or os.path.isdir(p):
                continue
            dens = fn[:-3]
            if dens not in ("loose", "dense") and not re.match(r"^(dr|ec)[0-9.eE+-]+$", dens):
                continue
            cp = Compacted(fc_tok, fc, dens, p, voids=void_ratios_of_state(p))
            note(p)
            ap = os.path.join(d, dens, "intact.analysis.h5")
            if exists(ap):
                cp.analysis, cp.analysis_path = read_analysis(ap), ap
            c.compacted.append(cp)
        if exists(os.path.join(d, "sample.h5")):
            note(os.path.join(d, "sample.h5"))
        for dens in sorted(os.listdir(d)):
            bd = os.path.join(d, dens)
            if not os.path.isdir(bd):
                continue
            for fn in sorted(os.listdir(bd)):
                p = os.path.join(bd, fn)
                if fn.startswith("porenet-") and fn.endswith(".h5"):
                    c.porenets.append((fc_tok, fc, dens, fn[len("porenet-"):-3], p, read_porenet(p)))
                    note(p)
                    continue
                base = fn[:-3] if fn.endswith(".h5") else None
                if base is None or base.endswith((".shear", ".analysis")) or not os.path.exists(p):
                    continue
                m = BRANCH_RE.match(base)
                if not m:
                    continue
                method = m.group(2) or m.group(1)
                mu_tok = m.group(3)
                b = Branch(fc_tok, fc, dens, method, mu_tok, float(mu_tok) if mu_tok else None, p)
                b.summary = read_summary(p)
                note(p)
                for attr, suffix in (("shear", ".shear.h5"), ("analysis", ".analysis.h5"),
                                     ("shear_analysis", ".shear.analysis.h5")):
                    q = os.path.join(bd, base + suffix)
                    if exists(q):
                        setattr(b, attr, q)
                        note(q)
                if b.shear:
                    b.shear_summary = read_summary(b.shear)
                    b.series = read_series(b.shear)
                if b.analysis:
                    b.pre = read_analysis(b.analysis)
                if b.shear_analysis:
                    b.post = read_analysis(b.shear_analysis)
                c.branches.append(b)
    c.compacted.sort(key=lambda x: (x.fc, density_key(x.density)))
    c.branches.sort(key=lambda b: (b.fc, density_key(b.density), METHOD_ORDER.index(b.method),
                                   b.mu or 0.0))
    return c


def read_flow_fates(path):
    """A level3flow fates file: k before and after clogging, and mu_e against the gradient."""
    with h5py.File(path, "r") as f:
        s = _attrs(f["summary"]) if "summary" in f else {}
        g = {k: f["gradient"][k][()].tolist() for k in ("i", "n_detached", "n_eroded", "mu_e")} \
            if "gradient" in f else {}
    return {"summary": s, "gradient": g}


def summary_json(path):
    """The JSON summary analyze-micro writes beside its output (NaN as null)."""
    j = path[:-3] + ".summary.json" if path.endswith(".h5") else path + ".summary.json"
    if not os.path.exists(j):
        return None
    with open(j) as fh:
        return json.load(fh)
