"""Benchmark of ``verify report CASE`` (HTML + PDF, with simulation), cold and warm cache.

Run from the repository root::

    python benchmarks/bench_report.py [--repeat N] [--all | --all-only] [--baseline DIR] [CASE ...]

For each case (default: every bundled case) it runs the command line in a
subprocess, as a user does, with ``XDG_CACHE_HOME`` set to a fresh
temporary folder:

cold
    no certified constant and no drawn equation in the cache: each is
    computed and kept.  The compiled closed loops of the simulation are
    copied in from the user's own cache when it has them (gcc takes
    minutes per scheme, which would drown the figures of the report
    itself); without them they are compiled as well;
warm
    the same command again: constants and equations read from the cache;
no-cache
    again with ``--no-cache``: constants certified and equations drawn,
    compiled loops still loaded.

With ``--all`` it also times ``verify report --all`` the same two ways
(``--all-only``: that alone); ``verify report --all`` builds the cases on a
pool of one worker process per core, so its CPU seconds exceed its wall
clock.  It
prints wall-clock seconds and the CPU seconds of the subprocess (user +
system, steadier than the wall clock on a shared machine), the medians over
``--repeat`` runs of warm and no-cache, the ratios warm/cold and
warm/no-cache, and the issue's goals (10 s per case, 60 s for ``--all``).

``--baseline DIR`` also runs every command with an earlier version of the
package first on ``PYTHONPATH`` (a source tree, e.g. ``git archive REV |
tar -x -C DIR``), in the same run and on the same machine, and prints the
ratio of this version's warm time to the baseline's.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GOAL = 10.0  # seconds per bundled case (issue 15)
GOAL_ALL = 60.0  # seconds for `verify report --all`
COMMAND = [sys.executable, "-c", "from verify.cli import main; raise SystemExit(main())"]


def _bundled() -> list[str]:
    from verify.case import bundled_cases

    return list(bundled_cases())


def _user_cache() -> Path:
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"
    return base / "verify"


def _run(argv: list[str], env: dict[str, str], cwd: Path) -> tuple[float, float]:
    """Wall-clock and CPU seconds of one command."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    run = subprocess.run(
        [*COMMAND, *argv], env=env, cwd=cwd, capture_output=True, text=True, check=False
    )
    seconds = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if run.returncode != 0:
        raise SystemExit(f"verify {' '.join(argv)} failed ({run.returncode}): {run.stderr.strip()}")
    return seconds, cpu


def _fresh_cache(folder: Path, constants: bool = False) -> Path:
    """An empty verify cache, holding only copies of the user's compiled simulation loops
    (and, with ``constants``, of the user's certified constants)."""
    cache = folder / "cache"
    (cache / "verify").mkdir(parents=True, mode=0o700)
    os.chmod(cache / "verify", 0o700)
    for kept in ("simulate", "constants") if constants else ("simulate",):
        source = _user_cache() / kept
        if source.is_dir():
            shutil.copytree(source, cache / "verify" / kept)
            os.chmod(cache / "verify" / kept, 0o700)
    return cache


def _measure(
    argv: list[str],
    repeat: int,
    pythonpath: str | None,
    no_cache: bool = True,
    constants: bool = False,
) -> dict[str, tuple]:
    with tempfile.TemporaryDirectory(prefix="bench-report-") as tmp:
        folder = Path(tmp)
        env = {k: v for k, v in os.environ.items() if k != "VERIFY_NO_CACHE"}
        env["XDG_CACHE_HOME"] = str(_fresh_cache(folder, constants))
        if pythonpath is not None:
            env["PYTHONPATH"] = pythonpath
        else:
            argv = ["--quiet", *argv]  # the baseline may predate it; stderr is captured anyway
        runs = {"cold": [_run(argv, env, folder)]}
        runs["warm"] = [_run(argv, env, folder) for _ in range(repeat)]
        if no_cache:
            runs["no-cache"] = [_run([*argv, "--no-cache"], env, folder) for _ in range(repeat)]
    return {
        k: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v))
        for k, v in runs.items()
    }


def _line(label: str, figures: dict[str, tuple], goal: float, base: dict | None) -> str:
    cold, warm = figures["cold"], figures["warm"]
    text = (
        f"{label:26s} cold {cold[0]:6.1f} s ({cold[1]:5.1f} cpu)  "
        f"warm {warm[0]:6.1f} s ({warm[1]:5.1f} cpu)  warm/cold {warm[0] / cold[0]:.2f}"
    )
    if "no-cache" in figures:
        computed = figures["no-cache"]
        text += (
            f"  no-cache {computed[0]:6.1f} s ({computed[1]:5.1f} cpu)  "
            f"warm/no-cache {warm[0] / computed[0]:.2f}"
        )
    if base is not None:
        text += (
            f"  vs baseline warm {base['warm'][0]:.1f} s: {warm[0] / base['warm'][0]:.2f} "
            f"(cpu {warm[1] / base['warm'][1]:.2f})"
        )
    # the machine may be shared: the 1-minute load average says how much it was
    text += f"  (load {os.getloadavg()[0]:.1f})"
    return text + ("" if warm[0] <= goal else f"  (over the {goal:g} s goal)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", help="bundled cases (default: all)")
    parser.add_argument("--repeat", type=int, default=1, help="warm and no-cache runs each")
    parser.add_argument("--all", action="store_true", help="also time `verify report --all`")
    parser.add_argument("--all-only", action="store_true", help="time `verify report --all` only")
    parser.add_argument("--baseline", metavar="DIR", help="source tree of an earlier version")
    parser.add_argument(
        "--skip-no-cache", action="store_true", help="leave out the --no-cache runs"
    )
    parser.add_argument(
        "--user-constants",
        action="store_true",
        help="start from a copy of the user's certified constants: cold then means only "
        "the report's own drawings are not cached (the URDF cases' constants take hours)",
    )
    args = parser.parse_args()
    options = {"no_cache": not args.skip_no_cache, "constants": args.user_constants}
    baseline = str(Path(args.baseline).resolve()) if args.baseline else None
    for case in [] if args.all_only else args.cases or _bundled():
        argv = ["report", case, "--simulate", "--html", "r.html", "--pdf", "r.pdf"]
        base = _measure(argv, args.repeat, baseline, **options) if baseline else None
        figures = _measure(argv, args.repeat, None, **options)
        print(_line(f"report {case}", figures, GOAL, base), flush=True)
    if args.all or args.all_only:
        argv = ["report", "--all"]
        base = _measure(argv, args.repeat, baseline, **options) if baseline else None
        print(_line("report --all", _measure(argv, args.repeat, None, **options), GOAL_ALL, base))


if __name__ == "__main__":
    main()
