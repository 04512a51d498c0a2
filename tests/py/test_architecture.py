#!/usr/bin/env python3
"""The include directions of ARCHITECTURE.md hold: every #include "x/..." in lib/<module>/
names the module itself or one the table lets it include; every folder under lib/ is a row
of the table. The checker also fails on a planted violation (a copy of lib/ where dem
includes io). usage: test_architecture.py [BIN_DIR] (unused)"""
import os
import re
import shutil
import sys
import tempfile

from checks import check, summary

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.normpath(os.path.join(here, "..", ".."))


def allowed_table(path):
    """{module: set of modules it may include (itself included)} from the table rows
    | `module` | `a` `b` | ... | of ARCHITECTURE.md."""
    table = {}
    for line in open(path, encoding="utf-8"):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 3 or not re.fullmatch(r"`[a-z_]+`", cells[0]):
            continue
        m = cells[0].strip("`")
        table[m] = {m} | set(re.findall(r"`([a-z_]+)`", cells[1]))
    return table


INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/[^"]+"', re.M)


def violations(lib, table):
    """'lib/<module>/<file>: includes "<x>/..."' for each forbidden include, and each
    module folder that has no row."""
    out = []
    for module in sorted(os.listdir(lib)):
        d = os.path.join(lib, module)
        if not os.path.isdir(d):
            continue
        if module not in table:
            out.append(f"lib/{module}/: a module without a row in ARCHITECTURE.md")
            continue
        for dirpath, _, files in os.walk(d):
            for f in sorted(files):
                if not f.endswith((".hpp", ".cpp", ".h")):
                    continue
                p = os.path.join(dirpath, f)
                for target in INCLUDE.findall(open(p, encoding="utf-8").read()):
                    if target in table and target not in table[module]:
                        out.append(f"{os.path.relpath(p, os.path.dirname(lib))}: includes "
                                   f'"{target}/..." ({module} may include only '
                                   f"{', '.join(sorted(table[module]))})")
    return out


table = allowed_table(os.path.join(root, "ARCHITECTURE.md"))
check({"core", "sample", "measure", "dem", "stage", "erosion", "porenet", "io"} <= set(table),
      "ARCHITECTURE.md has a row for every module along the data flow")
check(not any("io" in table[m] for m in table if m != "io"), "no physics module may include io")
bad = violations(os.path.join(root, "lib"), table)
for b in bad:
    print("  " + b)
check(not bad, "every include under lib/ goes in an allowed direction")

# the checker catches a planted violation (and a module without a row)
d = tempfile.mkdtemp(prefix="erodem_arch_")
try:
    lib = os.path.join(d, "lib")
    shutil.copytree(os.path.join(root, "lib"), lib)
    with open(os.path.join(lib, "dem", "simulation.cpp"), "a", encoding="utf-8") as f:
        f.write('\n#include "io/h5.hpp"\n')
    planted = violations(lib, table)
    check(len(planted) == 1 and "lib/dem/simulation.cpp" in planted[0] and '"io/' in planted[0],
          "a planted dem -> io include is reported")
    os.makedirs(os.path.join(lib, "newmodule"))
    check(any("newmodule" in v for v in violations(lib, table)),
          "a module folder without a row is reported")
finally:
    shutil.rmtree(d)
sys.exit(summary())
