#!/usr/bin/python3
"""The campaign's figures (README "Campaigns"), PNG and SVG, from the HDF5 files with h5py.

    /usr/bin/python3 pipeline/plots/make_plots.py runs/demo [--out runs/demo/fig]

Each figure function returns a Figure record (files, caption, the source files of its
data) or a Skipped record saying which input kind is absent. make_report.py calls
`make_all` and puts both on the page.
"""
import argparse
import os
import sys
from dataclasses import dataclass, field

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import campaign_data as cd  # noqa: E402

plt.rcParams.update({"figure.constrained_layout.use": True, "figure.dpi": 100, "savefig.dpi": 110, "font.size": 9,
                     "axes.grid": True, "grid.alpha": 0.3, "svg.hashsalt": "erodem"})
METHOD_COLOR = {"intact": "black", "level1": "tab:purple", "random": "tab:blue",
                "forcechain": "tab:red", "moment": "tab:green", "level3": "tab:orange",
                "level3flow": "tab:brown"}
MU_STYLES = ["-", "--", ":", "-."]
STATE_STYLE = {"initial": ("o", "-"), "peak": ("s", "--"), "end": ("^", ":")}


@dataclass
class Figure:
    name: str
    title: str
    caption: str
    png: str
    svg: str
    sources: list = field(default_factory=list)


@dataclass
class Skipped:
    title: str
    reason: str


def _save(fig, out, name):
    os.makedirs(out, exist_ok=True)
    png, svg = os.path.join(out, name + ".png"), os.path.join(out, name + ".svg")
    fig.savefig(png, bbox_inches="tight")
    fig.savefig(svg, bbox_inches="tight", metadata={"Date": None})
    plt.close(fig)
    return png, svg


def _num(v):
    return float(v) if isinstance(v, (int, float)) and v is not None else float("nan")


def state_values(b, key):
    """key at the initial (before shear), peak and end states of a branch, with sources."""
    out = {}
    if b.pre:
        lab = "final" if "final" in b.pre else sorted(b.pre)[-1]
        out["initial"] = (_num(b.pre[lab].get(key)), b.analysis)
    for lab in ("peak", "end"):
        if lab in b.post:
            out[lab] = (_num(b.post[lab].get(key)), b.shear_analysis)
    return out


def densities(c):
    return sorted({b.density for b in c.branches} | {x.density for x in c.compacted}, key=cd.density_key)


# ---- q/p and eps_v against eps_1 ---------------------------------------------------------------
def fig_stress_strain(c, out):
    figs = []
    groups = {}
    for b in c.branches:
        if b.series and "eps_1" in b.series:
            groups.setdefault((b.fc, b.fc_tok, b.density), []).append(b)
    if not groups:
        return [Skipped("q/p and eps_v against eps_1", "no shear file (kind sheared) in the campaign")]
    # intact samples: one figure per density, one curve per fc
    for d in densities(c):
        bs = [b for (fc, tok, dd), v in sorted(groups.items()) if dd == d for b in v if b.method == "intact"]
        if not bs:
            continue
        fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
        cmap = plt.get_cmap("viridis")
        for i, b in enumerate(bs):
            col = cmap(i / max(1, len(bs) - 1) * 0.9)
            ax[0].plot(b.series["eps_1"], b.series.get("q_over_p", np.nan * b.series["eps_1"]), color=col,
                       label=f"fc = {b.fc:g}")
            if "eps_v" in b.series:
                ax[1].plot(b.series["eps_1"], b.series["eps_v"], color=col)
        ax[0].set(xlabel="axial strain eps_1 (-)", ylabel="q/p (-)", title=f"intact, {cd.density_label(d)}")
        ax[1].set(xlabel="axial strain eps_1 (-)", ylabel="volumetric strain eps_v (-, compression +)")
        ax[0].legend(fontsize=7)
        name = f"shear_intact_{d}"
        png, svg = _save(fig, out, name)
        figs.append(Figure(name, f"Intact samples, {cd.density_label(d)}",
                           "q/p and eps_v against eps_1 (shear time series /observables).", png, svg,
                           [b.shear for b in bs]))
    # every series (fc, density): intact and all erosion branches
    for (fc, tok, d), bs in sorted(groups.items(), key=lambda kv: (kv[0][0], cd.density_key(kv[0][2]))):
        if len(bs) < 2:
            continue
        fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
        mus = sorted({b.mu for b in bs if b.mu is not None})
        for b in bs:
            ls = MU_STYLES[mus.index(b.mu) % len(MU_STYLES)] if b.mu is not None else "-"
            lw = 2.0 if b.method == "intact" else 1.2
            lab = cd.METHOD_LABEL[b.method] + (f", mu_e = {b.mu:g}" if b.mu is not None else "")
            ax[0].plot(b.series["eps_1"], b.series.get("q_over_p", np.nan * b.series["eps_1"]),
                       color=METHOD_COLOR[b.method], ls=ls, lw=lw, label=lab)
            if "eps_v" in b.series:
                ax[1].plot(b.series["eps_1"], b.series["eps_v"], color=METHOD_COLOR[b.method], ls=ls, lw=lw)
        ax[0].set(xlabel="axial strain eps_1 (-)", ylabel="q/p (-)", title=f"fc = {fc:g}, {cd.density_label(d)}")
        ax[1].set(xlabel="axial strain eps_1 (-)", ylabel="volumetric strain eps_v (-)")
        ax[0].legend(fontsize=6, loc="lower right")
        name = f"shear_fc{tok}_{d}"
        png, svg = _save(fig, out, name)
        figs.append(Figure(name, f"Series fc = {fc:g}, {cd.density_label(d)}",
                           "q/p and eps_v against eps_1 for the intact sample and every erosion branch.",
                           png, svg, [b.shear for b in bs]))
    return figs


# ---- void ratios against fc ----------------------------------------------------------------------
def fig_void_ratios(c, out):
    if not c.compacted:
        return [Skipped("Void ratios against fc", "no compacted state in the campaign")]
    fig, ax = plt.subplots(1, 3, figsize=(11, 3.4))
    for d in densities(c):
        xs = [x for x in c.compacted if x.density == d]
        if not xs:
            continue
        fc = [x.voids["fc"] for x in xs]
        style = {"loose": ("v", "tab:red"), "dense": ("^", "tab:blue")}.get(d, ("o", None))
        lab = {"loose": "e_max (loose)", "dense": "e_min (dense)"}.get(d, cd.density_label(d))
        ax[0].plot(fc, [x.voids["e"] for x in xs], marker=style[0], color=style[1], label=lab)
        ax[1].plot(fc, [x.voids["e_c"] for x in xs], marker=style[0], color=style[1], label=lab)
        ax[2].plot(fc, [x.voids["e_f"] for x in xs], marker=style[0], color=style[1], label=lab)
    ax[0].set(xlabel="fine content fc (-)", ylabel="void ratio e (-)", title="e; e_max, e_min")
    ax[1].set(xlabel="fine content fc (-)", ylabel="e_c = (e + fc)/(1 - fc)", title="intergranular e_c")
    ax[2].set(xlabel="fine content fc (-)", ylabel="e_f = e / fc", title="interfine e_f")
    ax[2].set_yscale("log")
    ax[0].legend(fontsize=7)
    png, svg = _save(fig, out, "void_ratios")
    return [Figure("void_ratios", "Void ratios against fine content",
                   "e_min (phi_c = 0), e_max (phi_c = 35 deg) and e, e_c, e_f of every compacted state "
                   "(METHODS 3.4, computed from the state's particles and walls), level-1 fc' samples included.",
                   png, svg, [x.path for x in c.compacted])]


# ---- quantities against fc at initial / peak / end ----------------------------------------------
def _vs_fc(c, out, name, title, caption, keys, ylabels, absent):
    intact = [b for b in c.branches if b.method == "intact" and (b.pre or b.post)]
    if not intact:
        return [Skipped(title, absent)]
    dens = [d for d in densities(c) if any(b.density == d for b in intact)]
    fig, axes = plt.subplots(len(keys), len(dens), figsize=(3.2 * len(dens), 2.6 * len(keys)), squeeze=False)
    sources = set()
    for i, d in enumerate(dens):
        bs = sorted([b for b in intact if b.density == d], key=lambda b: b.fc)
        for j, key in enumerate(keys):
            ax = axes[j][i]
            for st, (mk, ls) in STATE_STYLE.items():
                pts = [(b.fc, state_values(b, key).get(st)) for b in bs]
                pts = [(x, v) for x, v in pts if v is not None]
                if pts:
                    ax.plot([p[0] for p in pts], [p[1][0] for p in pts], marker=mk, ls=ls, label=st)
                    sources.update(p[1][1] for p in pts)
            ax.set(xlabel="fc (-)", ylabel=ylabels[j] if i == 0 else None)
            if j == 0:
                ax.set_title(cd.density_label(d), fontsize=9)
            if i == 0 and j == 0:
                ax.legend(fontsize=7)
    png, svg = _save(fig, out, name)
    return [Figure(name, title, caption, png, svg, sorted(sources))]


def fig_coordination(c, out):
    return _vs_fc(c, out, "coordination", "Coordination numbers against fc",
                  "N_C^CC = 2 n_CC/N_C, N_C^CF (study: 2 n_CF/N_C), N_F^FF = 2 n_FF/N_F and the mechanical "
                  "coordination Z_mech of the intact samples, before shear (initial), at the peak of q/p and "
                  "at the end (analyze-micro, METHODS 4).",
                  ["N_C_CC", "N_C_CF_study", "N_F_FF", "Z_mech"],
                  ["N_C^CC", "N_C^CF (study)", "N_F^FF", "Z_mech"], "no analysis file (kind analysis)")


def fig_stress_reduction(c, out):
    return _vs_fc(c, out, "stress_reduction", "Stress reduction factor",
                  "alpha = p^F/p: the fines' partial mean stress over the mean stress (METHODS 4), intact samples.",
                  ["alpha"], ["alpha = p^F / p"], "no analysis file (kind analysis)")


def _bars(c, out, name, title, caption, groups, absent, state="peak"):
    intact = [b for b in c.branches if b.method == "intact" and (state in b.post or (state == "initial" and b.pre))]
    if not intact:
        return [Skipped(title, absent)]
    dens = [d for d in densities(c) if any(b.density == d for b in intact)]
    fig, axes = plt.subplots(len(groups), len(dens), figsize=(3.4 * len(dens), 2.8 * len(groups)), squeeze=False)
    sources = set()
    colors = ["tab:brown", "tab:olive", "tab:cyan"]
    for i, d in enumerate(dens):
        bs = sorted([b for b in intact if b.density == d], key=lambda b: b.fc)
        x = np.arange(len(bs))
        for j, (gtitle, keys, labels) in enumerate(groups):
            ax = axes[j][i]
            bottom = np.zeros(len(bs))
            for k, (key, lab) in enumerate(zip(keys, labels)):
                vals = np.array([state_values(b, key).get(state, (np.nan, None))[0] for b in bs])
                ax.bar(x, np.nan_to_num(vals), bottom=bottom, color=colors[k % 3], label=lab, width=0.6)
                bottom += np.nan_to_num(vals)
            for b in bs:
                v = state_values(b, keys[0]).get(state)
                if v:
                    sources.add(v[1])
            ax.set_xticks(x, [f"{b.fc:g}" for b in bs])
            ax.set(xlabel="fc (-)", ylabel="share (-)")
            ax.set_title(f"{gtitle} — {cd.density_label(d)}", fontsize=8)
            if i == 0 and j == 0:
                ax.legend(fontsize=7)
    png, svg = _save(fig, out, name)
    return [Figure(name, title, caption, png, svg, sorted(sources))]


def fig_categories(c, out):
    return _bars(c, out, "category_contributions", "Contributions of the contact categories to p and q",
                 "Shares p^X/p and q^X/q (X = C-C, C-F, F-F; interior stress, METHODS 4) at the peak of q/p, "
                 "intact samples.",
                 [("p", ["p_share_CC", "p_share_CF", "p_share_FF"], ["C-C", "C-F", "F-F"]),
                  ("q", ["q_share_CC", "q_share_CF", "q_share_FF"], ["C-C", "C-F", "F-F"])],
                 "no analysis of a shear file (kind analysis with a peak snapshot)")


def fig_strong_network(c, out):
    figs = _bars(c, out, "strong_network", "Strong force network",
                 "Fraction of C-C, C-F and F-F contacts in the strong network (f_n > <f_n>, Radjai; METHODS 4) "
                 "at the peak of q/p, intact samples.",
                 [("strong contacts", ["strong_fraction_CC", "strong_fraction_CF", "strong_fraction_FF"],
                   ["C-C", "C-F", "F-F"])],
                 "no analysis of a shear file (kind analysis with a peak snapshot)")
    figs += _vs_fc(c, out, "strong_shares", "Shares of p and q carried by the strong network",
                   "p_strong/p and q_strong/q (interior stress) of the intact samples.",
                   ["p_share_strong", "q_share_strong", "weak_percent"],
                   ["p_strong / p", "q_strong / q", "weak contacts (%)"], "no analysis file (kind analysis)")
    return figs


# ---- strength loss against mu_e ----------------------------------------------------------------
def strength_loss(c, b):
    """1 - (q/p)_max / (q/p)_max of the intact sample of the same series, with sources."""
    it = c.intact(b.fc_tok, b.density)
    if it is None or "qp_max" not in it.shear_summary or "qp_max" not in b.shear_summary:
        return None
    q0, q = float(it.shear_summary["qp_max"]), float(b.shear_summary["qp_max"])
    return 1.0 - q / q0, it.shear, b.shear


def fig_strength_loss(c, out):
    title = "Loss of strength against mu_e"
    eroded = [b for b in c.branches if b.method != "intact" and strength_loss(c, b) is not None]
    if not eroded:
        return [Skipped(title, "no sheared eroded sample with a sheared intact reference")]
    dens = [d for d in densities(c) if any(b.density == d for b in eroded)]
    fcs = sorted({b.fc for b in eroded})
    fig, axes = plt.subplots(len(fcs), len(dens), figsize=(3.4 * len(dens), 2.6 * len(fcs)), squeeze=False)
    sources = set()
    for i, d in enumerate(dens):
        for j, fc in enumerate(fcs):
            ax = axes[j][i]
            for m in cd.METHOD_ORDER[1:]:
                bs = sorted([b for b in eroded if b.density == d and b.fc == fc and b.method == m],
                            key=lambda b: b.mu_actual)
                if not bs:
                    continue
                pts = [(0.0, 0.0)] + [(b.mu_actual, strength_loss(c, b)[0]) for b in bs]
                for b in bs:
                    sources.update(strength_loss(c, b)[1:])
                ax.plot([p[0] for p in pts], [100 * p[1] for p in pts], marker="o", color=METHOD_COLOR[m],
                        label=cd.METHOD_LABEL[m])
            ax.set(xlabel="mu_e (-)", ylabel="loss of (q/p)_max (%)")
            ax.set_title(f"fc = {fc:g}, {cd.density_label(d)}", fontsize=8)
            if i == 0 and j == 0:
                ax.legend(fontsize=6)
    png, svg = _save(fig, out, "strength_loss")
    return [Figure("strength_loss", title,
                   "1 - (q/p)_max / (q/p)_max(intact) against the removed mass fraction mu_e (the eroded file's "
                   "exact mu_e for levels 2 and 3; the nominal one for level 1), per removal method.",
                   png, svg, sorted(sources))]


# ---- pore and constriction sizes -------------------------------------------------------------------
def fig_pores(c, out):
    title = "Pore and constriction size distributions"
    if not c.porenets:
        return [Skipped(title, "no pore-network file (kind erodem.porenet) in the campaign")]
    figs = []
    groups = {}
    for fc_tok, fc, d, crit, path, data in c.porenets:
        groups.setdefault((fc, fc_tok, d), []).append((crit, path, data))
    kinds = [("psd_number", "pore inscribed diameter (mm), by number"),
             ("psd_volume", "pore diameter (mm), by volume"),
             ("csd_number", "constriction diameter (mm), by number")]
    for (fc, tok, d), items in sorted(groups.items(), key=lambda kv: (kv[0][0], cd.density_key(kv[0][2]))):
        fig, ax = plt.subplots(1, 3, figsize=(11, 3.2))
        for crit, path, data in sorted(items):
            for k, (key, xl) in enumerate(kinds):
                if key in data["dist"]:
                    x, y = data["dist"][key]
                    ax[k].plot(1e3 * np.asarray(x), 100 * np.asarray(y), label=crit)
                ax[k].set(xlabel=xl, ylabel="cumulative (%)")
        ax[0].legend(fontsize=7, title="criterion")
        ax[0].set_title(f"fc = {fc:g}, {cd.density_label(d)}", loc="left", fontsize=9)
        name = f"pores_fc{tok}_{d}"
        png, svg = _save(fig, out, name)
        figs.append(Figure(name, f"Pores and constrictions, fc = {fc:g}, {cd.density_label(d)}",
                           "Cumulative pore-size (by number, by volume) and constriction-size distributions "
                           "(METHODS 6.4) per merging criterion.", png, svg, [p for _, p, _ in items]))
    return figs


CLASS_COLOR = {0: "#1f4e9c", 1: "#f2a33a", 2: "#9ad0f5", 3: "#bbbbbb"}  # skeleton, loose, floating, -
CLASS_NAME = {0: "skeleton", 1: "loose", 2: "floating"}


def _slice_data(state_path, analysis_path):
    """Particles cut by the mid-plane z = z_c (centre, section radius, class) and the
    particle-particle contacts whose two centres lie within D_max/2 of it (segments, f_n)."""
    import h5py
    with h5py.File(state_path, "r") as f:
        pa = f["particles/all"]
        ids, pos, rad = pa["id"][()], pa["position"][()], pa["radius"][()]
        lo, hi = f["walls/lo"][()], f["walls/hi"][()]
        pair = f["contacts/pair"][()] if "contacts/pair" in f else np.zeros((0, 2), int)
        fn = f["contacts/normal_force"][()] if "contacts/normal_force" in f else np.zeros(0)
        frac = pa["fraction"][()]
    cls = None
    if analysis_path:
        with h5py.File(analysis_path, "r") as f:
            g = f.get("analyses/final/particles")
            if g is not None and "class" in g:
                m = dict(zip(g["id"][()].tolist(), g["class"][()].tolist()))
                cls = np.array([m.get(int(i), 3) for i in ids])
    # no classes (analyze-micro --no-particles): coarse dark, fines light
    colour = [CLASS_COLOR[int(k)] for k in cls] if cls is not None else \
        ["#555555" if f_ == 0 else "#c8c8c8" for f_ in frac]
    zc = 0.5 * (lo[2] + hi[2])
    dz = np.abs(pos[:, 2] - zc)
    cut = dz < rad
    sec = np.sqrt(np.maximum(rad ** 2 - dz ** 2, 0.0))
    near = dz < rad.max()  # contacts: both centres within D_max/2 of the plane, projected on it
    index = {int(i): k for k, i in enumerate(ids)}
    segs, forces = [], []
    for (a, b), f_ in zip(pair, fn):
        if b < 0:
            continue
        ia, ib = index.get(int(a)), index.get(int(b))
        if ia is not None and ib is not None and near[ia] and near[ib]:
            segs.append([pos[ia, :2], pos[ib, :2]])
            forces.append(f_)
    pp = pair[:, 1] >= 0 if len(pair) else np.zeros(0, bool)
    fn_mean = float(np.mean(fn[pp])) if np.any(pp) else 0.0
    return dict(pos=pos[cut, :2], sec=sec[cut], colour=[colour[k] for k in np.flatnonzero(cut)],
                classes=cls is not None, segs=np.array(segs),
                forces=np.array(forces), fn_mean=fn_mean if fn_mean > 0 else 1.0, lo=lo, hi=hi, zc=zc)


def _draw_slice(ax, d, title):
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle
    circles = [Circle(tuple(c), r) for c, r in zip(d["pos"], d["sec"])]
    ax.add_collection(PatchCollection(circles, facecolors=d["colour"],
                                      edgecolors="white", linewidths=0.2))
    if len(d["segs"]):
        w = 0.4 + 2.5 * d["forces"] / d["fn_mean"]  # line width proportional to f_n / <f_n>
        ax.add_collection(LineCollection(d["segs"], linewidths=np.minimum(w, 6), colors="#c0102a"))
    _slice_frame(ax, d, title)


def _slice_frame(ax, d, title):
    """the box's x-y extent, equal axes, no ticks or grid"""
    ax.set_xlim(d["lo"][0], d["hi"][0])
    ax.set_ylim(d["lo"][1], d["hi"][1])
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.grid(False)
    ax.set_title(title, fontsize=8)


def fig_grains(c, out):
    """A mid-plane slice of the intact and one eroded sample per density (particles by class,
    force chains as segments of width ~ f_n) and of the pore network (pores by size)."""
    title = "Grains, force chains and pores (slices)"
    figs = []
    done = set()
    for b in c.branches:
        if b.method != "intact" or (b.fc_tok, b.density) in done or not b.analysis:
            continue
        done.add((b.fc_tok, b.density))
        eroded = next((e for e in c.branches if e.fc_tok == b.fc_tok and e.density == b.density and
                       e.method not in ("intact", "level1") and e.analysis), None)
        net = next((p for p in c.porenets if p[0] == b.fc_tok and p[2] == b.density), None)
        panels = [(b, "intact")] + ([(eroded, eroded.name)] if eroded else [])
        fig, axes = plt.subplots(1, len(panels) + (1 if net else 0), figsize=(3.6 * (len(panels) + (1 if net else 0)), 3.8))
        axes = np.atleast_1d(axes)
        sources = []
        for ax, (br, label) in zip(axes, panels):
            d = _slice_data(br.state, br.analysis)
            _draw_slice(ax, d, f"{label}: slice z = {1e3 * d['zc']:.1f} mm" +
                        ("" if d["classes"] else " (by fraction)"))
            sources += [br.state, br.analysis]
        if net:
            import h5py
            from matplotlib.collections import PatchCollection
            from matplotlib.patches import Circle
            ax = axes[-1]
            d = _slice_data(b.state, None)
            ax.add_collection(PatchCollection([Circle(tuple(p), r) for p, r in zip(d["pos"], d["sec"])],
                                              facecolors="#dddddd", edgecolors="none"))
            with h5py.File(net[4], "r") as f:
                cen, r = f["pores/centre"][()], f["pores/inscribed_radius"][()]
            dz = np.abs(cen[:, 2] - d["zc"])
            k = dz < r
            pc = PatchCollection([Circle(tuple(p[:2]), np.sqrt(rr ** 2 - z ** 2))
                                  for p, rr, z in zip(cen[k], r[k], dz[k])], cmap="viridis")
            pc.set_array(2e3 * r[k])
            ax.add_collection(pc)
            fig.colorbar(pc, ax=ax, shrink=0.7, label="pore inscribed diameter (mm)")
            _slice_frame(ax, d, f"pores ({net[3]}) cut by the same plane")
            sources.append(net[4])
        first = _slice_data(b.state, b.analysis)
        keys = [(CLASS_COLOR[k], n) for k, n in CLASS_NAME.items()] if first["classes"] else \
            [("#555555", "coarse"), ("#c8c8c8", "fine")]
        handles = [plt.Line2D([], [], marker="o", ls="", color=col, label=n) for col, n in keys] + \
            [plt.Line2D([], [], color="#c0102a", label="contact, width ~ f_n")]
        axes[0].legend(handles=handles, fontsize=6, loc="lower left", framealpha=0.8)
        name = f"grains_fc{b.fc_tok}_{b.density}"
        png, svg = _save(fig, out, name)
        figs.append(Figure(name, f"Grains and pores, fc = {b.fc:g}, {cd.density_label(b.density)}",
                           "Particles cut by the mid-plane z = z_c (section circles) coloured by class "
                           "(METHODS 4: skeleton, loose, floating) where the analysis file has them, else "
                           "by fraction; contacts between particles whose centres lie within D_max/2 of the "
                           "plane, projected on it, as segments of width proportional to f_n/<f_n> (force "
                           "chains); pores cut by the same plane "
                           "coloured by inscribed diameter.", png, svg, [s for s in sources if s]))
    if not figs:
        return [Skipped(title, "no intact state with an analysis file in the campaign")]
    return figs


ALL = [fig_grains, fig_stress_strain, fig_void_ratios, fig_coordination, fig_categories, fig_strong_network,
       fig_stress_reduction, fig_strength_loss, fig_pores]


def make_all(c, out):
    items = []
    for fn in ALL:
        items.extend(fn(c, out))
    return items


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir", help="campaign folder, e.g. runs/demo")
    ap.add_argument("--out", default=None, help="figure folder (default DIR/fig)")
    a = ap.parse_args()
    c = cd.load(a.dir)
    for it in make_all(c, a.out or os.path.join(a.dir, "fig")):
        if isinstance(it, Figure):
            print("figure", it.png, it.svg)
        else:
            print("skipped:", it.title, "-", it.reason)
    return 0


if __name__ == "__main__":
    sys.exit(main())
