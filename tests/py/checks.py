"""What the Python tests share: check() prints a PASS/FAIL line and counts it;
summary() prints "N passed, M failed" and returns the exit code (1 on any failure)."""

passed, failed = [], []
SKIPPED = 77  # exit code of a test that cannot run here: CTest shows it as skipped, not passed


def check(cond, what):
    (passed if cond else failed).append(what)
    print(("PASS " if cond else "FAIL ") + what, flush=True)
    return cond


def summary():
    print(f"{len(passed)} passed, {len(failed)} failed")
    return 1 if failed else 0
