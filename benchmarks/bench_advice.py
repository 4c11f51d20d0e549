"""Benchmark of the report's advice stage (:func:`verify.report.advice.advise`).

Run from the repository root::

    python benchmarks/bench_advice.py [--repeat N] [--baseline DIR] [CASE ...]

For each case (default: the bundled cases on TOML models) a subprocess
checks the case (constants from the user's cache when it has them) and then
times ``advise(check)`` ``--repeat`` times, as ``verify report`` calls it.  It
prints the median CPU seconds of the subprocess during ``advise`` (steadier
than the wall clock on a shared machine), the median wall seconds, and the
work counted exactly: the derived quantities and the conditions actually
computed (``Quantity.evaluate``, ``Condition.sides``), which depend on
nothing machine-dependent.

``--baseline DIR`` runs the same measurement with an earlier version of the
package first on ``PYTHONPATH`` (a source tree, e.g. ``git archive REV | tar
-x -C DIR``), alternating with this version in the same run, and prints the
ratio of this version's CPU time to the baseline's.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from _tree import run_json

_MEASURE = r"""
import json, sys, time
from verify.case import bundled_cases, load_case
from verify.check import check_case
from verify.report.advice import advise
from verify.theorems import core

counts = {"quantities": 0, "conditions": 0}
quantity, sides = core.Quantity.evaluate, core.Condition.sides

def counted_quantity(self, env):
    counts["quantities"] += 1
    return quantity(self, env)

def counted_sides(self, env):
    counts["conditions"] += 1
    return sides(self, env)

core.Quantity.evaluate, core.Condition.sides = counted_quantity, counted_sides
check = check_case(load_case(bundled_cases()[sys.argv[1]]))
counts = dict.fromkeys(counts, 0)
cpu, wall = time.process_time(), time.perf_counter()
advice = advise(check)
cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
remedies = sum(len(a.remedies) for a in advice)
print(json.dumps({"cpu": cpu, "wall": wall, "advice": len(advice), "remedies": remedies, **counts}))
"""


def _toml_cases() -> list[str]:
    from verify.case import bundled_cases, load_case

    return [n for n, p in bundled_cases().items() if load_case(p).model.path.suffix == ".toml"]


def _run(case: str, pythonpath: str | None) -> dict:
    return run_json(_MEASURE, case, tree=pythonpath)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline", metavar="DIR", help="source tree of an earlier version")
    args = parser.parse_args()
    baseline = str(Path(args.baseline).resolve()) if args.baseline else None
    for case in args.cases or _toml_cases():
        runs: dict[str, list[dict]] = {"this": [], "baseline": []}
        for _ in range(args.repeat):
            runs["this"].append(_run(case, None))
            if baseline:
                runs["baseline"].append(_run(case, baseline))
        line = [case]
        for label in ("this", "baseline") if baseline else ("this",):
            r = runs[label]
            cpu = statistics.median(x["cpu"] for x in r)
            wall = statistics.median(x["wall"] for x in r)
            line.append(
                f"{label}: cpu {cpu:.3f} s, wall {wall:.3f} s, {r[0]['quantities']} quantities "
                f"and {r[0]['conditions']} conditions computed, {r[0]['remedies']} remedies"
            )
        if baseline:
            this = statistics.median(x["cpu"] for x in runs["this"])
            base = statistics.median(x["cpu"] for x in runs["baseline"])
            # below a millisecond (a case with nothing to advise) a ratio says nothing
            line.append(f"ratio cpu this/baseline {this / base:.2f}" if base > 1e-3 else "")
        print(" | ".join(part for part in line if part), flush=True)


if __name__ == "__main__":
    main()
