#!/usr/bin/env python3
"""The `validate` campaign against fc: one table of every finished piece (issue 11 item 6).

Each committed piece pipeline/validate/fc<F>.md holds the table validate_table.py printed
when that fine content finished (with the rows of the pieces before it, as they were then);
this takes from each file its own fine content's rows (dense and loose) and writes them in
one table, dense then loose, by ascending fc, each row naming the file it came from:

    pipeline/validate/combine.py [--out pipeline/validate/summary.md]
    pipeline/validate/combine.py --check      # exit 1 when summary.md is not what the pieces give

Nothing is recomputed: the values are the pieces' cells as committed. A piece without a row of
its own fine content, or whose table has other columns, is an error (exit 2) naming the file.
"""
import argparse
import glob
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
HEADER = ("| fc | density | particles | e | e_c | e_f | n | N_C^CC | N_C^CF | N_F^FF | Z_mech "
          "| (q/p)_max | eps_1 at peak | (q/p)_res | eps_v (at eps_1) | lateral error % | I "
          "| compact s | shear s |")
# the columns of the summary: the physics (the wall times of a shared machine are left out)
KEEP = ["fc", "density", "particles", "e", "e_c", "e_f", "N_C^CC", "N_C^CF", "N_F^FF",
        "Z_mech", "(q/p)_max", "eps_1 at peak", "(q/p)_res", "eps_v (at eps_1)",
        "lateral error %", "I"]


class PieceError(Exception):
    pass


def cells(line):
    return [c.strip() for c in line.strip().strip("|").split("|")]


def piece_rows(path):
    """(fc, {density: {column: cell}}) of the piece's own fine content"""
    m = re.match(r"fc([0-9.]+)\.md$", os.path.basename(path))
    fc = float(m.group(1))
    lines = open(path, encoding="utf-8").read().splitlines()
    try:
        h = next(i for i, l in enumerate(lines) if l.startswith("| fc | density |"))
    except StopIteration:
        raise PieceError(f"{path}: no table with the header '| fc | density | ...'")
    if lines[h].strip() != HEADER:
        raise PieceError(f"{path}: the table's columns are not validate_table.py's ({HEADER})")
    names = cells(lines[h])
    rows = {}
    for l in lines[h + 2:]:
        if not l.startswith("|"):
            break
        c = cells(l)
        if len(c) != len(names):
            raise PieceError(f"{path}: a row has {len(c)} cells, the header {len(names)}: {l}")
        row = dict(zip(names, c))
        try:
            rfc = float(row["fc"])
        except ValueError:
            raise PieceError(f"{path}: fc cell '{row['fc']}' is not a number")
        if rfc == fc:
            rows[row["density"]] = row
    if not rows:
        raise PieceError(f"{path}: no row of its own fine content {fc:g}")
    return fc, rows


def summary(directory):
    pieces = sorted((piece_rows(p) + (os.path.basename(p),))
                    for p in glob.glob(os.path.join(directory, "fc*.md")))
    out = ["# validate campaign against fc (every finished piece)", "",
           "Made by `pipeline/validate/combine.py` from the committed pieces `fc<F>.md` (each "
           "row is its file's own fine content, as committed; their commands, commits and notes "
           "are there). `combine.py --check` (a test of `make test`) fails when this file is not "
           "what the pieces give. Dense: phi_c = 0; loose: phi_c = 35 deg; drained shear at "
           "0.5 /s to 15 %.", ""]
    out.append("| " + " | ".join(KEEP + ["piece"]) + " |")
    out.append("|" + "---|" * (len(KEEP) + 1))
    for dens in ("dense", "loose"):
        for fc, rows, name in pieces:
            if dens in rows:
                out.append("| " + " | ".join(rows[dens][k] for k in KEEP) +
                           f" | [{name}]({name}) |")
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dir", default=HERE, help="where the pieces are (default: this folder)")
    ap.add_argument("--out", help="write the table here (default: print it)")
    ap.add_argument("--check", action="store_true",
                    help="compare with DIR/summary.md instead: exit 1 when it differs")
    a = ap.parse_args()
    try:
        text = summary(a.dir)
    except PieceError as e:
        print(f"combine.py: {e}", file=sys.stderr)
        return 2
    if a.check:
        target = os.path.join(a.dir, "summary.md")
        have = open(target, encoding="utf-8").read() if os.path.exists(target) else None
        if have != text:
            print(f"combine.py: {target} is not what the pieces give: run "
                  f"pipeline/validate/combine.py --out {target}", file=sys.stderr)
            return 1
        print(f"{target}: up to date with {text.count('](fc')} rows")
        return 0
    if a.out:
        tmp = a.out + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, a.out)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
