#!/usr/bin/python3
"""The campaign's static HTML report: runs/<campaign>/index.html (README "Campaigns").

    /usr/bin/python3 pipeline/report/make_report.py --dir runs/demo [--campaign demo]

Figures (pipeline/plots/make_plots.py, PNG shown, SVG linked), tables (void ratios,
(q/p)_max and residual, loss of strength by method and mu_e, pore-network quantiles, the
cost of every stage) and the provenance of every number: each table row links the file
it was read from; the file table gives each file's tool, version, creation time and wall
time. Kinds that are absent are said so. The page is written to a temporary name and
renamed, so a failed run leaves the previous page.
"""
import argparse
import collections
import html
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "plots"))
import campaign_data as cd  # noqa: E402
import make_plots as mp  # noqa: E402

CSS = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1200px; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; margin-top: 2em; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0; }
td, th { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
th { background: #f0f0f0; } td.l, th.l { text-align: left; }
.figs { display: flex; flex-wrap: wrap; gap: 1em; }
figure { margin: 0.5em 0; flex: 1 1 540px; max-width: 100%; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.85em; color: #444; } .skip { color: #a40; } .src { font-size: 0.8em; }
"""


# After load, the page marks on <body> how many images it has and how many failed to load
# (tests/py/test_campaign_report.py reads these from headless Chromium's DOM).
SELF_CHECK = """<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var bad = imgs.filter(function (i) { return !i.complete || i.naturalWidth === 0; });
  document.body.setAttribute('data-images', String(imgs.length));
  document.body.setAttribute('data-images-broken', String(bad.length));
  document.body.setAttribute('data-broken-list', bad.map(function (i) { return i.getAttribute('src'); }).join(' '));
});
</script>"""


def esc(s):
    return html.escape(str(s))


def fmt(v, nd=4):
    if v is None:
        return "–"
    try:
        x = float(v)
    except (TypeError, ValueError):
        return esc(v)
    if x != x:
        return "NaN"
    return f"{x:.{nd}g}"


def link(c, path, text=None):
    if not path:
        return "–"
    r = c.rel(path)
    return f'<a class="src" href="{esc(r)}">{esc(text or r)}</a>'


def table(head, rows, left=()):
    out = ["<table><tr>" + "".join(f'<th class="{"l" if i in left else ""}">{esc(h)}</th>'
                                   for i, h in enumerate(head)) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f'<td class="{"l" if i in left else ""}">{v}</td>'
                                    for i, v in enumerate(r)) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def section_voids(c):
    if not c.compacted:
        return '<p class="skip">No compacted state (kind compacted) yet.</p>'
    rows = []
    for x in c.compacted:
        init = {}
        if x.analysis:
            lab = "final" if "final" in x.analysis else sorted(x.analysis)[-1]
            init = x.analysis[lab]
        sm = cd.read_summary(x.path)
        conv = sm.get("search_converged")
        search = "–" if conv is None else ("converged" if conv else "<b>not converged</b>")
        rows.append([f"{x.fc:g}", esc(cd.density_label(x.density)), fmt(sm.get("phi_c")), search,
                     fmt(x.voids["fc"]), fmt(x.voids["e"]),
                     fmt(x.voids["e_c"]), fmt(x.voids["e_f"]), fmt(x.voids["porosity"]), str(x.voids["N"]),
                     fmt(init.get("N_C_CC")), fmt(init.get("Z_mech")), link(c, x.path),
                     link(c, x.analysis_path) if x.analysis_path else "–"])
    return ("<p>e, e_c, e_f and n from each compacted state's particles and walls (METHODS 3.4); "
            "phi_c and the search outcome (D_r and e_c modes) from its /summary; coordination from its "
            "analysis. fc (name) is the matrix coordinate, fc (sample) what the sample holds.</p>" +
            table(["fc (name)", "density", "phi_c (deg)", "D_r / e_c search", "fc (sample)", "e", "e_c", "e_f",
                   "n", "N", "N_C^CC", "Z_mech", "state file", "analysis file"], rows, left=(1, 3, 12, 13)))


def section_shear(c):
    bs = [b for b in c.branches if b.shear]
    if not bs:
        return '<p class="skip">No shear file (kind sheared) yet.</p>'
    rows = []
    for b in bs:
        s = b.shear_summary
        loss = mp.strength_loss(c, b) if b.method != "intact" else None
        rows.append([f"{b.fc:g}", esc(cd.density_label(b.density)), esc(cd.METHOD_LABEL[b.method]),
                     fmt(b.mu) if b.mu is not None else "–",
                     fmt(b.mu_actual) if b.method != "intact" else "–",
                     fmt(s.get("qp_max")), fmt(s.get("eps_at_peak")), fmt(s.get("qp_residual")),
                     fmt(s.get("max_dilatancy")), fmt(s.get("inertia_number"), 2),
                     fmt(100 * loss[0], 3) if loss else "–", link(c, b.shear), link(c, b.state)])
    return ("<p>(q/p)_max, the axial strain at the peak, (q/p)_residual (mean over the last 2 % of strain) "
            "and the maximum dilatancy from each shear file's /summary (METHODS 3.3); loss = 1 - (q/p)_max / "
            "(q/p)_max of the intact sample of the same fc and density; mu_e (exact) is the eroded file's "
            "/summary@mu_e (level 1: the nominal value).</p>" +
            table(["fc", "density", "branch", "mu_e", "mu_e (exact)", "(q/p)_max", "eps_1 at peak",
                   "(q/p)_res", "max dilatancy", "I", "loss (%)", "shear file", "input state"], rows,
                  left=(1, 2, 11, 12)))


def section_loss(c):
    eroded = [b for b in c.branches if b.method != "intact" and mp.strength_loss(c, b) is not None]
    if not eroded:
        return '<p class="skip">No sheared eroded sample with a sheared intact reference yet.</p>'
    methods = [m for m in cd.METHOD_ORDER[1:] if any(b.method == m for b in eroded)]
    keys = sorted({(b.fc, b.density, b.mu_tok) for b in eroded},
                  key=lambda k: (k[0], cd.density_key(k[1]), float(k[2]) if k[2] else 9))
    rows = []
    for fc, d, mu in keys:
        row = [f"{fc:g}", esc(cd.density_label(d)), esc(mu or "(transport)")]
        for m in methods:
            hit = [b for b in eroded if (b.fc, b.density, b.mu_tok, b.method) == (fc, d, mu, m)]
            if hit:
                loss, ref, src = mp.strength_loss(c, hit[0])
                row.append(f'{fmt(100 * loss, 3)} <a class="src" href="{esc(c.rel(src))}">[file]</a>')
            else:
                row.append("–")
        rows.append(row)
    return ("<p>Loss of (q/p)_max in %, by removal method (columns) and mu_e (rows); [file] is the eroded "
            "shear file, the reference the intact one of the same row's fc and density.</p>" +
            table(["fc", "density", "mu_e"] + [cd.METHOD_LABEL[m] for m in methods], rows, left=(1, 2)))


def section_porenet(c):
    if not c.porenets:
        return '<p class="skip">No pore-network file (kind erodem.porenet): build-porenet not run.</p>'
    rows = []
    for fc_tok, fc, d, crit, path, data in c.porenets:
        q, s = data["quantiles"], data["summary"]
        rows.append([f"{fc:g}", esc(cd.density_label(d)), esc(crit), fmt(s.get("n_pores")),
                     fmt(s.get("n_constrictions")),
                     fmt(1e3 * q["psd_number_D50"]) if "psd_number_D50" in q else "–",
                     fmt(1e3 * q["psd_volume_D50"]) if "psd_volume_D50" in q else "–",
                     fmt(1e3 * q["csd_Dc35"]) if "csd_Dc35" in q else "–",
                     fmt(1e3 * q["csd_Dc50"]) if "csd_Dc50" in q else "–", link(c, path)])
    return table(["fc", "density", "criterion", "pores", "constrictions", "pore D50 number (mm)",
                  "pore D50 volume (mm)", "Dc35 (mm)", "Dc50 (mm)", "file"], rows, left=(1, 2, 9))


def section_flow(c):
    """level3flow: k of the banded flow before and after clogging, mu_e against i."""
    rows, grads = [], []
    found = []
    for b in c.branches:
        if b.method != "level3flow":
            continue
        fp = b.state[:-3] + ".fates.h5"
        if not os.path.exists(fp):
            continue
        ff = cd.read_flow_fates(fp)
        found.append((b, fp, ff))
        for i in ff["gradient"].get("i", []):
            if i not in grads:
                grads.append(i)
    if not found:
        return ('<p class="skip">No level3flow branch (METHODS without level3flow, or '
                'transport-fines not run).</p>')
    grads.sort()
    for b, fp, ff in found:
        s, g = ff["summary"], ff["gradient"]
        by_i = dict(zip(g.get("i", []), g.get("mu_e", [])))
        rows.append([f"{b.fc:g}", esc(cd.density_label(b.density)), fmt(s.get("k_initial")),
                     fmt(s.get("k_final")),
                     fmt(s["k_final"] / s["k_initial"], 3) if s.get("k_initial") else "–"] +
                    [fmt(by_i[i], 4) if i in by_i else "–" for i in grads] + [link(c, fp)])
    return ("<p>Level 3 under flow (transport-fines --weight flux --gradients, "
            "data-schema/transport.md): k (m2) of the banded pore-network flow along the transport "
            "axis before the fines move and after the clogging they cause, and the eroded mass "
            "fraction mu_e at each hydraulic gradient i.</p>" +
            table(["fc", "density", "k before", "k after", "after / before"] +
                  [f"mu_e at i = {i:g}" for i in grads] + ["file"], rows,
                  left=(1, 5 + len(grads))))


def section_files(c):
    rows, cost = [], collections.OrderedDict()
    for p in c.files:
        try:
            pv = cd.read_provenance(p)
        except OSError as e:  # noqa: F841
            rows.append([link(c, p), "unreadable", "", "", "", ""])
            continue
        tool = pv.get("tool", "?")
        wt = pv.get("wall_time_s")
        st = cost.setdefault(tool, [0, 0.0])
        st[0] += 1
        st[1] += float(wt or 0)
        rows.append([link(c, p), esc(pv.get("kind", "")), esc(tool), esc(pv.get("project_version", "")),
                     esc(pv.get("created", "")), fmt(wt, 3), f'<span class="src">{esc(pv.get("command_line", ""))}</span>'])
    crow = [[esc(t), str(n), fmt(s, 4), fmt(s / n if n else 0, 3)] for t, (n, s) in cost.items()]
    tot = sum(s for _, s in cost.values())
    crow.append(["<b>all</b>", str(sum(n for n, _ in cost.values())), fmt(tot, 4), ""])
    return ("<h3>Cost of the stages (wall time in /provenance, one process each)</h3>" +
            table(["tool", "files", "total wall time (s)", "mean (s)"], crow, left=(0,)) +
            "<h3>Every file</h3>" +
            table(["file", "kind", "tool", "version", "created", "wall time (s)", "command line"], rows,
                  left=(0, 1, 2, 3, 4, 6)))


def section_sizes(c):
    """Sample sizes, so that nobody reads a tiny demo as the study's numbers (METHODS 4, REV)."""
    ns = [x.voids["N"] for x in c.compacted]
    lod = [a.get("L_over_D_max") for x in c.compacted for a in x.analysis.values() if "L_over_D_max" in a]
    if not ns:
        return ""
    txt = f"<p>Samples of {min(ns)} to {max(ns)} particles"
    if lod:
        txt += f", L/D_max = {min(lod):.3g} to {max(lod):.3g}"
    return txt + (". The study's fit of METHODS 4, C_v = -2.0 L/D_max - 0.196 fc + 21.8 (%), gives C_v of "
                  "about 2 % at L/D_max = 10 and fc = 0: far below that size, results scatter from sample to "
                  "sample and show the pipeline, not the material.</p>")


def section_missing(c):
    if not c.stages:
        return ""
    missing = [s for s in c.stages if not os.path.exists(s)]
    if not missing:
        return f"<p>All {len(c.stages)} stage files of the matrix are present.</p>"
    items = "".join(f"<li>{esc(c.rel(s))}</li>"
                    for s in missing[:200])
    more = f"<li>... and {len(missing) - 200} more</li>" if len(missing) > 200 else ""
    return (f'<p class="skip">{len(missing)} of {len(c.stages)} stage files of the matrix are missing '
            f"(not run yet, or failed: see the .log beside each):</p><ul>{items}{more}</ul>")


def build(root, campaign):
    c = cd.load(root, campaign)
    figdir = os.path.join(root, "fig")
    items = mp.make_all(c, figdir)
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>erodem campaign {esc(c.name)}</title>"
             f"<style>{CSS}</style></head><body>",
             f"<h1>erodem campaign <code>{esc(c.name)}</code></h1>",
             f"<p>{len(c.compacted)} compacted states, {len(c.branches)} branches "
             f"({sum(1 for b in c.branches if b.shear)} sheared), {len(c.porenets)} pore networks. "
             "Every number below links the file it was read from; the last section gives each file's "
             "provenance.</p>",
             "<nav><b>Contents</b>: <a href='#sizes'>samples</a> · <a href='#voids'>void ratios</a> · "
             "<a href='#shear'>(q/p)_max and residual</a> · <a href='#loss'>loss of strength</a> · "
             "<a href='#porenet'>pore networks</a> · <a href='#flow'>flow</a> · "
             "<a href='#figures'>figures</a> · "
             "<a href='#provenance'>provenance</a></nav>",
             "<div id='sizes'></div>", section_sizes(c), section_missing(c),
             # the headline tables first, the figures after them (each figure links its data)
             "<h2 id='voids'>Void ratios</h2>", section_voids(c),
             "<h2 id='shear'>Shear: (q/p)_max and residual</h2>", section_shear(c),
             "<h2 id='loss'>Loss of strength by method and mu_e</h2>", section_loss(c),
             "<h2 id='porenet'>Pore networks</h2>", section_porenet(c),
             "<h2 id='flow'>Level 3 under flow: permeability and eroded mass against i</h2>",
             section_flow(c),
             "<h2 id='figures'>Figures</h2>"]
    skipped = [i for i in items if isinstance(i, mp.Skipped)]
    if skipped:
        parts.append("<ul>" + "".join(f'<li class="skip">{esc(s.title)}: not drawn — {esc(s.reason)}.</li>'
                                      for s in skipped) + "</ul>")
    parts.append("<div class='figs'>")
    for it in items:
        if isinstance(it, mp.Figure):
            srcs = ", ".join(link(c, s) for s in it.sources[:12])
            if len(it.sources) > 12:
                srcs += f" and {len(it.sources) - 12} more"
            parts.append(f"<figure id='{esc(it.name)}'><h3>{esc(it.title)}</h3>"
                         f"<img src='{esc(c.rel(it.png))}' alt='{esc(it.title)}'>"
                         f"<figcaption>{esc(it.caption)} <a href='{esc(c.rel(it.svg))}'>SVG</a>. "
                         f"Data: {srcs}</figcaption></figure>")
    parts.append("</div>")
    parts += ["<h2 id='provenance'>Provenance</h2>", section_files(c), SELF_CHECK, "</body></html>"]
    out = os.path.join(root, "index.html")
    tmp = out + ".tmp"
    with open(tmp, "w") as fh:
        fh.write("\n".join(parts))
    os.replace(tmp, out)
    return out, items


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dir", required=True, help="campaign folder, e.g. runs/demo")
    ap.add_argument("--campaign", default=None)
    a = ap.parse_args()
    if not os.path.isdir(a.dir):
        print(f"make_report: error: no folder {a.dir}", file=sys.stderr)
        return 4
    out, items = build(a.dir, a.campaign)
    nf = sum(isinstance(i, mp.Figure) for i in items)
    print(f"wrote {out}: {nf} figures, {len(items) - nf} skipped")
    return 0


if __name__ == "__main__":
    sys.exit(main())
