"""Benchmark of reading each bundled case with its model (a script that prints figures, not a test).

``load_case`` is what every command does first.  A link-parameter model
derives M, C, G by Lagrange's method with a trigsimp of every entry, and a
URDF model imports its parser (yourdfpy, trimesh, scipy.spatial); both are
kept in the user's cache (:mod:`verify.model.stored`, :mod:`verify.model.urdf_tree`).
Each case is read in a fresh process (the in-process memo of sympy and the
imports would answer otherwise), REPEATS times, with the cache off (the
baseline: derived or parsed every time) and with a warm cache in a temporary
folder, in the same run; the figures are medians of wall-clock seconds, the
process start and ``import verify.case`` excluded.  Goal: the link and URDF
cases at least 2x faster warm.

Run with ``python benchmarks/bench_model_load.py`` (about a minute).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile

from verify.case import bundled_cases

REPEATS = 3
PROGRAM = (
    "import sys, time\n"
    "from verify.case import load_case\n"
    "t = time.perf_counter()\n"
    "load_case(sys.argv[1])\n"
    "print(time.perf_counter() - t)\n"
)


def seconds(case: str, env: dict[str, str]) -> float:
    """Median seconds of ``load_case(case)`` in fresh processes under ``env``."""
    runs = []
    for _ in range(REPEATS):
        out = subprocess.run(
            [sys.executable, "-c", PROGRAM, case], env=env, check=True, capture_output=True
        )
        runs.append(float(out.stdout))
    return statistics.median(runs)


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        off = os.environ | {"VERIFY_NO_CACHE": "1"}
        warm = {k: v for k, v in os.environ.items() if k != "VERIFY_NO_CACHE"}
        warm["XDG_CACHE_HOME"] = folder
        print(f"{'case':22} {'cache off':>10} {'warm':>8} {'ratio':>7}")
        for case in bundled_cases():
            seconds(case, warm)  # writes the entries
            baseline, cached = seconds(case, off), seconds(case, warm)
            print(f"{case:22} {baseline:10.3f} {cached:8.3f} {baseline / cached:6.1f}x")


if __name__ == "__main__":
    main()
