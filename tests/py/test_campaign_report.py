#!/usr/bin/python3
"""The campaign report renders in headless Chromium with every image present.

    /usr/bin/python3 tests/py/test_campaign_report.py BIN_DIR

Runs a reduced `test` campaign (one fc, loose and dense, random removal, two pore-network
criteria when build-porenet is built) into a temporary folder, then checks:
  - runs/<c>/index.html exists, names every expected figure, and each figure's PNG and SVG
    exist (the SVG parses as XML);
  - every link of the page (numbers' provenance, SVGs) resolves to an existing file;
  - headless Chromium loads the page: the page's own load-time count of images equals the
    <img> count of the HTML and none failed (a copy with one image renamed must report 1
    broken image: the check can fail);
  - a campaign folder without shear or analysis files gives a page that says so and still
    renders without a broken image.
Without chromium (Debian package `chromium`) the render checks are skipped with a message.
Prints "N passed, M failed"; exits 1 on any failure.
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

REPO = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
from checks import SKIPPED, check, failed, summary


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        p = shutil.which(name)
        if p:
            return p
    return None


def render(browser, page):
    """(images, broken, list) counted by the page itself after load, from Chromium's DOM."""
    r = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--allow-file-access-from-files",
                        "--virtual-time-budget=10000", "--dump-dom", "file://" + os.path.abspath(page)],
                       capture_output=True, text=True, timeout=120)
    m = re.search(r'<body[^>]*data-images="(\d+)"[^>]*data-images-broken="(\d+)"[^>]*data-broken-list="([^"]*)"',
                  r.stdout)
    if not m:
        print(r.stdout[:500], r.stderr[-1000:])
        return None
    return int(m.group(1)), int(m.group(2)), m.group(3)


def page_refs(path):
    with open(path) as fh:
        text = fh.read()
    imgs = re.findall(r"<img src='([^']+)'", text)
    hrefs = re.findall(r"""href=["']([^"']+)["']""", text)
    return text, imgs, hrefs


def main(bin_dir):
    need = ["generate", "compact", "shear", "analyze-micro", "extract-random"]
    missing = [t for t in need if not os.access(os.path.join(bin_dir, t), os.X_OK)]
    if missing:
        print(f"SKIP: tools not built in {bin_dir}: {' '.join(missing)}")
        print("0 passed, 0 failed (skipped)")
        return SKIPPED
    browser = chromium()
    tmp = tempfile.mkdtemp(prefix="campaign_report_")
    try:
        runs = os.path.join(tmp, "runs")
        out = os.path.join(runs, "test")
        porenet = os.access(os.path.join(bin_dir, "build-porenet"), os.X_OK)
        flow = os.access(os.path.join(bin_dir, "transport-fines"), os.X_OK)
        env = dict(os.environ)
        env.pop("MAKEFLAGS", None)
        r = subprocess.run(["make", "--no-print-directory", "-f", "Makefile.runs", "CAMPAIGN=test", f"RUNS={runs}",
                            f"BIN={bin_dir}", "-j2", "DENSITIES=loose dense",
                            "METHODS=random" + (" level3flow" if flow else ""),
                            "PORENET_CRITERIA=" + ("new shire" if porenet else "")],
                           cwd=REPO, env=env, capture_output=True, text=True)
        if not check(r.returncode == 0, "reduced test campaign runs"):
            print(r.stdout[-3000:], r.stderr[-3000:])
            return 1
        page = os.path.join(out, "index.html")
        check(os.path.exists(page), "index.html written")
        text, imgs, hrefs = page_refs(page)
        names = ["shear_intact_loose", "shear_intact_dense", "shear_fc0.2_loose", "void_ratios", "coordination",
                 "category_contributions", "strong_network", "strong_shares", "stress_reduction", "strength_loss"]
        if porenet:
            names += ["pores_fc0.2_loose", "pores_fc0.2_dense"]
        for n in names:
            check(f"fig/{n}.png" in imgs, f"figure {n} on the page")
        for i in imgs:
            png = os.path.join(out, i)
            svg = png[:-4] + ".svg"
            ok = os.path.getsize(png) > 1000 if os.path.exists(png) else False
            try:
                ET.parse(svg)
                ok = ok and True
            except (ET.ParseError, OSError):
                ok = False
            check(ok, f"{i}: PNG and a well-formed SVG exist")
        # a '#name' link (the table of contents) must name an id of the page
        ids = set(re.findall(r"""id=["']([^"']+)["']""", text))
        bad = [h for h in hrefs if (h[1:] not in ids if h.startswith("#")
                                    else not os.path.exists(os.path.join(out, h)))]
        check(hrefs and not bad, f"every link of the page resolves ({len(hrefs)} links; broken {bad[:5]})")
        check("not drawn" not in text or not porenet, "no figure skipped when every kind is present")
        for cell in ("(q/p)_max", "Loss of strength", "Void ratios", "Provenance"):
            check(cell in text, f"section {cell} present")
        if flow:
            sec = text[text.find("id='flow'"):]
            sec = sec[:sec.find("<h2", 10)]
            check("k before" in sec and "mu_e at i = 10000" in sec and
                  sec.count("level3flow.fates.h5") >= 2,
                  "the flow section has k before/after and mu_e against i for both densities")

        # a folder with compacted states only: the page says what is absent
        part = os.path.join(tmp, "partial", "p")
        os.makedirs(os.path.join(part, "fc0.2"))
        for f in ("loose.h5", "dense.h5"):
            shutil.copy(os.path.join(out, "fc0.2", f), os.path.join(part, "fc0.2", f))
        r2 = subprocess.run([sys.executable, "pipeline/report/make_report.py", "--dir", part], cwd=REPO,
                            capture_output=True, text=True)
        check(r2.returncode == 0, "report of a partial campaign")
        ptext, pimgs, _ = page_refs(os.path.join(part, "index.html"))
        check("not drawn" in ptext and "no shear file" in ptext, "the partial page says which kinds are absent")
        check(pimgs == ["fig/void_ratios.png"], f"and draws what it can ({pimgs})")

        if browser is None:
            print("SKIP render checks: no chromium on this machine (apt-get install chromium)")
        else:
            res = render(browser, page)
            check(res is not None and res[0] == len(imgs) and res[0] > 0 and res[1] == 0,
                  f"Chromium renders the page: {res and res[0]} images of {len(imgs)}, {res and res[1]} broken")
            broken = os.path.join(out, "broken.html")
            with open(broken, "w") as fh:
                fh.write(text.replace(f"<img src='{imgs[0]}'", "<img src='fig/no-such-figure.png'", 1))
            res = render(browser, broken)
            check(res is not None and res[1] == 1 and "no-such-figure" in res[2],
                  f"a page with a missing image is caught ({res})")
            res = render(browser, os.path.join(part, "index.html"))
            check(res is not None and res[0] == 1 and res[1] == 0, f"partial page renders ({res})")
    finally:
        if failed:
            print("(kept", tmp, "for inspection)")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    return summary()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: test_campaign_report.py BIN_DIR", file=sys.stderr)
        sys.exit(2)
    sys.exit(main(os.path.abspath(sys.argv[1])))
