"""Benchmark of ``verify report CASE`` (HTML + PDF, with simulation), cold and warm cache.

Run from the repository root::

    python benchmarks/bench_report.py [--repeat N] [CASE ...]

For each case (default ``bouakrif-puma560`` and ``tayebi-thm2``) it runs the
command line in a subprocess, as a user does, with ``XDG_CACHE_HOME`` set to
a fresh temporary folder:

cold
    the cache folder empty: every constant is certified and every
    simulation library compiled;
warm
    the same command again: constants read from the cache, libraries loaded;
no-cache
    again with ``--no-cache``: libraries loaded, constants certified, which
    isolates what the constants cache saves from what the compiled-code
    cache saves.

It prints the seconds (median over ``--repeat`` runs of warm and no-cache)
and the ratios warm/cold and warm/no-cache measured in the same run, against
the issue's goal of 10 s per bundled case; then the same three figures for
``verify check CASE`` alone, the part of the report the constants cache serves.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CASES = ("bouakrif-puma560", "tayebi-thm2")
GOAL = 10.0  # seconds per bundled case: the figure the report must stay within
COMMAND = [sys.executable, "-c", "from verify.cli import main; raise SystemExit(main())"]


def _run(argv: list[str], env: dict[str, str]) -> float:
    start = time.perf_counter()
    run = subprocess.run(
        [*COMMAND, *argv],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    seconds = time.perf_counter() - start
    # check exits 1 when a theorem fails (the PUMA case's does): that is a result, not a failure
    if run.returncode not in (0, 1):
        raise SystemExit(f"verify {' '.join(argv)} failed ({run.returncode}): {run.stderr.strip()}")
    return seconds


def _report(case: str, folder: Path, env: dict[str, str], *extra: str) -> float:
    html, pdf = str(folder / f"{case}.html"), str(folder / f"{case}.pdf")
    return _run(["report", case, "--simulate", "--html", html, "--pdf", pdf, *extra], env)


def _check(case: str, folder: Path, env: dict[str, str], *extra: str) -> float:
    return _run(["check", case, *extra], env)


def _measure(label: str, command, case: str, repeat: int) -> None:
    with tempfile.TemporaryDirectory(prefix="bench-report-") as tmp:
        folder = Path(tmp)
        env = {k: v for k, v in os.environ.items() if k != "VERIFY_NO_CACHE"}
        env["XDG_CACHE_HOME"] = str(folder / "cache")
        cold = command(case, folder, env)
        warm = statistics.median(command(case, folder, env) for _ in range(repeat))
        computed = statistics.median(
            command(case, folder, env, "--no-cache") for _ in range(repeat)
        )
    flag = "" if label == "check" or warm <= GOAL else f"  (over the {GOAL:g} s goal)"
    print(
        f"{label:6s} {case:18s} cold {cold:6.1f} s  warm {warm:6.1f} s  "
        f"no-cache {computed:6.1f} s  warm/cold {warm / cold:.2f}  "
        f"warm/no-cache {warm / computed:.2f}{flag}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", default=CASES)
    parser.add_argument("--repeat", type=int, default=1, help="warm and no-cache runs per case")
    args = parser.parse_args()
    for case in args.cases:
        _measure("report", _report, case, args.repeat)
    for case in args.cases:
        _measure("check", _check, case, args.repeat)


if __name__ == "__main__":
    main()
