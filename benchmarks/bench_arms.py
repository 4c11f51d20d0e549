"""Certified constants of the bundled six- and seven-joint arms, this tree against a baseline.

Run from the repository root::

    python benchmarks/bench_arms.py --baseline /work/base-fa4be8d [--only beta1] [--budget N]

For ``ur5``, ``panda`` and ``puma560-6``, each constant is bounded at the
given box budget (default: the URDF default, ``GRAPH_BUDGET``) on this tree
and on the baseline tree, each robot in a fresh process per tree
(:mod:`benchmarks._tree`), serially, in the same run; the table gives the
certified interval, the relative gap (``(upper - lower) / upper``), the
boxes, and the wall-clock and CPU seconds of each (the CPU seconds of the
process, which the load of a shared machine disturbs less).
"""

from __future__ import annotations

import argparse

from _tree import TIMED_CONSTANTS, run_json

ROBOTS = ("ur5", "panda", "puma560-6")
NAMES = ("beta1", "beta2", "l_m", "k_c", "g_m", "g_m_paper", "l_g")

PROGRAM = (
    """
import json, sys, time, warnings
warnings.simplefilter("ignore")
from verify.bounds import Envelope, compute_constants
from verify.bounds.branch import GRAPH_BUDGET
from verify.model import load_model
name, names, budget = sys.argv[1], sys.argv[2].split(","), int(sys.argv[3])
model = load_model(name)
"""
    + TIMED_CONSTANTS
)


def _gap(lower: float, upper: float) -> float:
    return (upper - lower) / abs(upper) if upper else float("inf")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="source tree to compare with")
    parser.add_argument("--only", default=",".join(NAMES), help="constants, comma separated")
    parser.add_argument("--budget", type=int, default=0, help="boxes (0: the URDF default)")
    parser.add_argument("--robots", default=",".join(ROBOTS))
    args = parser.parse_args()
    header = f"{'robot':10} {'constant':9} {'tree':8} {'certified interval':>30} {'gap':>9}"
    print(f"{header} {'boxes':>7} {'s':>7} {'cpu s':>7}")
    for robot in args.robots.split(","):
        runs = {
            "baseline": run_json(PROGRAM, robot, args.only, str(args.budget), tree=args.baseline),
            "this": run_json(PROGRAM, robot, args.only, str(args.budget)),
        }
        for name in args.only.split(","):
            for tree, found in runs.items():
                lower, upper, boxes, seconds, cpu, _ = found[name]
                interval = f"[{lower:.6g}, {upper:.6g}]"
                print(
                    f"{robot:10} {name:9} {tree:8} {interval:>30} {_gap(lower, upper):9.3g} "
                    f"{boxes:7d} {seconds:7.1f} {cpu:7.1f}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
