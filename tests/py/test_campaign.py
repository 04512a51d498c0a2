#!/usr/bin/python3
"""Makefile.runs on the tiny `test` campaign (pipeline/campaigns/test.mk), with the real tools.

    /usr/bin/python3 tests/py/test_campaign.py BIN_DIR

Every tool call goes through a LAUNCH wrapper that logs "<tool> <output>" (and can inject
a failure after the tool wrote its output), so the checks count tool runs:
  1. a clean run builds every stage of the matrix, each output validates against its schema;
  2. a second run runs no tool;
  3. LOOSE_PHI changed: exactly the two loose compactions (fc and level-1 fc') and their
     descendants rerun (the list is written out below, not derived from make);
  4. progress.py counts done / left before and after;
  5. a stage that fails (the tool wrote its output, then the call failed) leaves no target;
     the next run reruns only the failed stage and what had not run, nothing already done;
  6. progress.py sees a running stage (its tool slowed down by the wrapper).
Prints "N passed, M failed" and exits 1 on any failure; without compact/shear/analyze-micro/
extract-random in BIN_DIR it says what is missing and skips.
"""
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time

REPO = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
from checks import SKIPPED, check, failed, summary


WRAPPER = r"""#!/bin/sh
# LAUNCH wrapper of the test: log "<tool> <output>", run the tool, inject a failure on request
out=""; prev=""
for a in "$@"; do [ "$prev" = "-o" ] && out="$a"; prev="$a"; done
echo "$(basename "$1") $out" >> "$CAMPAIGN_TEST_LOG"
[ -n "$CAMPAIGN_TEST_SLOW" ] && sleep "$CAMPAIGN_TEST_SLOW"
"$@"; rc=$?
if [ -n "$FAIL_MATCH" ] && [ "$out" = "$FAIL_MATCH" ]; then echo "wrapper: injected failure" >&2; exit 1; fi
exit $rc
"""


class Campaign:
    def __init__(self, tmp, bin_dir):
        self.tmp, self.bin = tmp, bin_dir
        self.runs = os.path.join(tmp, "runs")
        self.out = os.path.join(self.runs, "test")
        self.wrapper = os.path.join(tmp, "launch.sh")
        with open(self.wrapper, "w") as fh:
            fh.write(WRAPPER)
        os.chmod(self.wrapper, 0o755)
        self.n = 0

    def make(self, *extra, fail=None, target="stages"):
        self.n += 1
        log = os.path.join(self.tmp, f"calls{self.n}.log")
        open(log, "w").close()
        env = dict(os.environ, CAMPAIGN_TEST_LOG=log)
        env.pop("MAKEFLAGS", None)
        if fail:
            env["FAIL_MATCH"] = fail
        cmd = ["make", "--no-print-directory", "-f", "Makefile.runs", "CAMPAIGN=test", f"RUNS={self.runs}",
               f"BIN={self.bin}", f"LAUNCH={self.wrapper}", "-j2"] + list(extra) + [target]
        t0 = time.time()
        r = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True)
        dt = time.time() - t0
        with open(log) as fh:
            calls = [tuple(l.split(" ", 1)) for l in fh.read().splitlines() if l.strip()]
        print(f"  make run {self.n} ({' '.join(extra) or 'defaults'}{', fail ' + fail if fail else ''}): "
              f"rc {r.returncode}, {len(calls)} tool runs, {dt:.1f} s", flush=True)
        if r.returncode != 0 and not fail:
            print(r.stdout[-3000:], r.stderr[-3000:])
        return r, [(t, os.path.relpath(o, self.out)) for t, o in calls]

    def stages(self, *extra):
        r = subprocess.run(["make", "-s", "--no-print-directory", "-f", "Makefile.runs", "CAMPAIGN=test",
                            f"RUNS={self.runs}", f"BIN={self.bin}"] + list(extra) + ["list"],
                           cwd=REPO, capture_output=True, text=True)
        return [os.path.relpath(s, self.out) for s in r.stdout.split()]

    def progress(self, *extra):
        r = subprocess.run([sys.executable, "pipeline/progress.py", "--campaign", "test", "--runs", self.runs,
                            "--bin", self.bin, "--make-args", " ".join(extra)], cwd=REPO, capture_output=True,
                           text=True)
        last = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else r.stderr
        return r.returncode, last


# the stages of test.mk: FCS 0.2, MUS 0.05 (fc' = 0.15/0.95 = 0.1579), DENSITIES loose dense dr0.5,
# METHODS level1 random
DENS = ["loose", "dense", "dr0.5"]
BRANCH = ["intact", "level1-0.05", "random-0.05"]


def expected_stages():
    s = {"fc0.2/sample.h5", "fc0.1579/sample.h5"}
    s |= {f"fc{f}/{d}.h5" for f in ("0.2", "0.1579") for d in DENS}
    for d in DENS:
        s.add(f"fc0.2/{d}/random-0.05.h5")
        for b in BRANCH:
            s |= {f"fc0.2/{d}/{b}.shear.h5", f"fc0.2/{d}/{b}.analysis.h5", f"fc0.2/{d}/{b}.shear.analysis.h5"}
    return s


def descendants_of_loose():
    """What a changed loose compaction must rerun, written out by hand from METHODS 3.2/5:
    loose at fc and fc'; dr0.5 at fc and fc' (e_max from loose); every branch of fc0.2/loose
    and fc0.2/dr0.5 (their inputs changed: intact, level1 -> fc' loose / fc' dr0.5, random)."""
    s = {"fc0.2/loose.h5", "fc0.1579/loose.h5", "fc0.2/dr0.5.h5", "fc0.1579/dr0.5.h5"}
    for d in ("loose", "dr0.5"):
        s.add(f"fc0.2/{d}/random-0.05.h5")
        for b in BRANCH:
            s |= {f"fc0.2/{d}/{b}.shear.h5", f"fc0.2/{d}/{b}.analysis.h5", f"fc0.2/{d}/{b}.shear.analysis.h5"}
    return s


def main(bin_dir):
    need = ["generate", "compact", "shear", "analyze-micro", "extract-random"]
    missing = [t for t in need if not os.access(os.path.join(bin_dir, t), os.X_OK)]
    if missing:
        print(f"SKIP: tools not built in {bin_dir}: {' '.join(missing)} (the campaign test needs them)")
        print("0 passed, 0 failed (skipped)")
        return SKIPPED
    tmp = tempfile.mkdtemp(prefix="campaign_test_")
    try:
        c = Campaign(tmp, bin_dir)
        exp = expected_stages()
        check(set(c.stages()) == exp, f"make list gives the {len(exp)} stages of the test matrix")
        rc, line = c.progress()
        check(rc == 0 and line.startswith(f"0 done, 0 running, {len(exp)} left"), f"progress before: {line}")

        r, calls = c.make(target="all")
        outs = [o for _, o in calls]
        check(r.returncode == 0, "clean run succeeds")
        check(sorted(outs) == sorted(exp), f"clean run: one tool run per stage ({len(outs)} runs, {len(exp)} stages)")
        check(all(os.path.exists(os.path.join(c.out, s)) for s in exp), "every stage file exists")
        check(os.path.exists(os.path.join(c.out, "index.html")), "report written")
        h5 = [os.path.join(c.out, s) for s in sorted(exp)]
        v = subprocess.run([sys.executable, "data-schema/validate.py"] + h5, cwd=REPO, capture_output=True,
                           text=True)
        if not check(v.returncode == 0, f"every stage file validates against its schema ({len(h5)} files)"):
            print(v.stdout[-2000:], v.stderr[-2000:])
        rc, line = c.progress()
        check(rc == 0 and line.startswith(f"{len(exp)} done, 0 running, 0 left"), f"progress after: {line}")

        r, calls = c.make(target="all")
        check(r.returncode == 0 and calls == [], f"second run runs no tool ({len(calls)})")
        check("==> report" not in r.stdout, "and does not redo the report")

        rc, line = c.progress("LOOSE_PHI=30")
        want = descendants_of_loose()
        check(rc == 0 and line.startswith(f"{len(exp) - len(want)} done, 0 running, {len(want)} left"),
              f"progress with LOOSE_PHI=30: {line}")
        r, calls = c.make("LOOSE_PHI=30")
        outs = [o for _, o in calls]
        check(r.returncode == 0, "run with LOOSE_PHI=30 succeeds")
        check(sorted(outs) == sorted(want), f"LOOSE_PHI=30 reruns the {len(want)} loose compactions and "
              f"descendants only (ran {len(outs)}; extra {sorted(set(outs) - want)}, missed {sorted(want - set(outs))})")
        with open(os.path.join(c.out, ".params", "compact-loose")) as fh:
            check("--phi 30" in fh.read(), "the loose stamp holds the new option")
        r, calls = c.make("LOOSE_PHI=30")
        check(r.returncode == 0 and calls == [], f"then nothing to do ({len(calls)} runs)")

        # a failed stage: change the shear options so every shear reruns, make one fail after writing
        victim = "fc0.2/dense/random-0.05.shear.h5"
        shear2 = "SHEAR_OPTS=--strain-rate 2 --final-strain 0.012 --record-every 1e-3"
        r, calls1 = c.make("LOOSE_PHI=30", shear2, fail=os.path.join(c.out, victim))
        check(r.returncode != 0, "a failing stage fails the run")
        check(not os.path.exists(os.path.join(c.out, victim)), "the failed stage leaves no target (.DELETE_ON_ERROR)")
        check(os.path.exists(os.path.join(c.out, victim + ".log")), "its log stays for the post-mortem")
        done1 = {o for _, o in calls1 if o != victim and os.path.exists(os.path.join(c.out, o))}
        # a stage whose checkpoint is there resumes and appends to its log (Makefile.runs logopen);
        # these shears do not resume from the marker (and remove it when they finish)
        vlog, vck = os.path.join(c.out, victim + ".log"), os.path.join(c.out, victim + ".checkpoint")
        with open(vlog) as fh:
            old_log = fh.read()
        with open(vck, "w") as fh:
            fh.write("marker")
        r, calls2 = c.make("LOOSE_PHI=30", shear2)
        with open(vlog) as fh:
            new_log = fh.read()
        check(old_log != "" and new_log.startswith(old_log) and "present: the log goes on" in new_log[len(old_log):],
              "a stage with a checkpoint appends to the log of the run it resumes")
        if os.path.exists(vck):
            os.remove(vck)
        outs2 = [o for _, o in calls2]
        check(r.returncode == 0, "the next run succeeds")
        check(victim in outs2, "the next run reruns the failed stage")
        check(not (set(outs2) & done1), f"and nothing the failed run had completed ({sorted(set(outs2) & done1)})")
        shears = {s for s in exp if ".shear." in s}
        check(done1 | set(outs2) == shears, f"together they rerun exactly the {len(shears)} shears and their analyses")
        r, calls = c.make("LOOSE_PHI=30", shear2)
        check(r.returncode == 0 and calls == [], "then nothing to do")

        # progress while a stage runs: one analysis removed, its tool slowed down by the wrapper
        gone = "fc0.2/dense/intact.analysis.h5"
        os.remove(os.path.join(c.out, gone))
        env = dict(os.environ, CAMPAIGN_TEST_LOG=os.path.join(tmp, "slow.log"), CAMPAIGN_TEST_SLOW="6")
        env.pop("MAKEFLAGS", None)
        bg = subprocess.Popen(["make", "-s", "-f", "Makefile.runs", "CAMPAIGN=test", f"RUNS={c.runs}", f"BIN={bin_dir}",
                               f"LAUNCH={c.wrapper}", "LOOSE_PHI=30", shear2, "stages"], cwd=REPO, env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for _ in range(50):
            if os.path.exists(os.path.join(c.out, gone + ".running")):
                break
            time.sleep(0.1)
        rc, line = c.progress("LOOSE_PHI=30", shlex.quote(shear2))
        check(rc == 0 and line.startswith(f"{len(exp) - 1} done, 1 running, 0 left"), f"progress while it runs: {line}")
        bg.wait(timeout=120)
        check(bg.returncode == 0 and os.path.exists(os.path.join(c.out, gone)), "the removed stage is rebuilt")
        check(not os.path.exists(os.path.join(c.out, gone + ".running")), "and its running marker is gone")
    finally:
        if failed:
            print("(kept", tmp, "for inspection)")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    return summary()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: test_campaign.py BIN_DIR", file=sys.stderr)
        sys.exit(2)
    sys.exit(main(os.path.abspath(sys.argv[1])))
