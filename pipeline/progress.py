#!/usr/bin/python3
"""Progress of a campaign: how many stages are done, running and left, by stage.

    /usr/bin/python3 pipeline/progress.py --campaign demo [--runs runs] [--bin build/bin]
    make -f Makefile.runs CAMPAIGN=demo progress          (the same)

The stage list is Makefile.runs' own (`make -f Makefile.runs list`); what is left is what
`make -n` would run (so a stale file counts as left, not done); a stage is running while its
marker <target>.running (written by Makefile.runs' recipe: the pid of its shell) names a live
process, or while the tool's temporary output (<target>.tmp-<pid>) exists. A marker of a dead
process (make was killed) is reported as abandoned and counted as left. Pass the variables of
the run (--make-args "LOOSE_PHI=30 ..."): like make itself, parsing Makefile.runs rewrites
the option stamps that differ, which is what makes the changed stages count as left.
"""
import argparse
import collections
import glob
import os
import re
import shlex
import subprocess
import sys

ANNOUNCE = re.compile(r"==> (\S+) ([^\s']+)")


def stage_of(path):
    """The stage (tool) that writes a file of Makefile.runs' layout."""
    name = os.path.basename(path)
    if name.endswith(".analysis.h5"):
        return "analyze-micro"
    if name.endswith(".shear.h5"):
        return "shear"
    if name == "sample.h5":
        return "generate"
    if name.startswith("porenet-"):
        return "build-porenet"
    if name == "level3.h5":
        return "transport-fines"
    if name.startswith("random-"):
        return "extract-random"
    if name.startswith(("forcechain-", "moment-")):
        return "extract-forcechain"
    return "compact"  # <d>.h5 and level1-<mu>.h5 of a target-e_c state


def make(args, extra):
    cmd = ["make", "--no-print-directory", "-f", args.makefile, f"CAMPAIGN={args.campaign}",
           f"RUNS={args.runs}"] + (shlex.split(args.make_args) if args.make_args else []) + extra
    if args.bin:
        cmd.append(f"BIN={args.bin}")
    r = subprocess.run(cmd, capture_output=True, text=True)
    return r


def pid_alive(pid):
    return pid.isdigit() and os.path.exists(f"/proc/{pid}")


def running_state(target):
    """'running', 'abandoned' or None: <target>.running (the pid of Makefile.runs' recipe
    shell, on the machine that runs make) or the tool's temporary output."""
    marker = target + ".running"
    if os.path.exists(marker):
        try:
            with open(marker) as fh:
                pid = fh.read().strip()
        except OSError:
            pid = ""
        return "running" if pid_alive(pid) else "abandoned"
    state = None
    for tmp in glob.glob(glob.escape(target) + ".tmp-*"):
        pid = tmp.rsplit("-", 1)[-1]
        if pid.isdigit() and not os.path.exists(f"/proc/{pid}"):
            state = state or "abandoned"
        else:
            return "running"  # alive here, or a pid of another node (cluster): assume running
    return state


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--campaign", default="demo")
    ap.add_argument("--runs", default="runs")
    ap.add_argument("--makefile", default="Makefile.runs")
    ap.add_argument("--bin", default=None, help="tools folder (Makefile.runs' BIN)")
    ap.add_argument("--make-args", default="", help="more make variables, e.g. 'CAMPAIGN_FILE=x.mk'")
    ap.add_argument("--list", action="store_true", help="also list the running and left stages")
    args = ap.parse_args()

    r = make(args, ["-s", "list"])
    if r.returncode != 0:
        sys.stderr.write(r.stderr)
        return 1
    stages = [s for s in r.stdout.split() if s]
    r = make(args, ["-n", "all"])
    if r.returncode != 0:
        sys.stderr.write(r.stderr)
        return 1
    todo = set()
    for line in r.stdout.splitlines():
        m = ANNOUNCE.search(line)
        if m and m.group(1) != "report":
            todo.add(m.group(2))
    table = collections.OrderedDict()
    running, abandoned = [], []
    for s in stages:
        row = table.setdefault(stage_of(s), collections.Counter())
        if s not in todo:
            row["done"] += 1
            continue
        st = running_state(s)
        if st == "running":
            row["running"] += 1
            running.append(s)
        else:
            row["left"] += 1
            if st == "abandoned":
                abandoned.append(s)
    total = collections.Counter()
    print(f"campaign {args.campaign} ({os.path.join(args.runs, args.campaign)}):")
    print(f"  {'stage':<20} {'done':>6} {'running':>8} {'left':>6}")
    for k, row in table.items():
        total.update(row)
        print(f"  {k:<20} {row['done']:>6} {row['running']:>8} {row['left']:>6}")
    print(f"  {'total':<20} {total['done']:>6} {total['running']:>8} {total['left']:>6}")
    if args.list:
        for s in running:
            print("running:", s)
        for s in stages:
            if s in todo and s not in running:
                print("left:", s)
    for s in abandoned:
        print("abandoned temporary output (dead process):", s)
    print(f"{total['done']} done, {total['running']} running, {total['left']} left")
    return 0


if __name__ == "__main__":
    sys.exit(main())
