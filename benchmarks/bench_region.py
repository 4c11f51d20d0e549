"""Benchmark of the certified gain-region maps against the naive per-cell checker.

Run from the repository root::

    python benchmarks/bench_region.py [--size N] [--sample K] [--budget B] [--cases NAME ...]

For each bundled case (or the named ones) and each of its theorems (default
axes and ranges) it prints, with the certified constants computed once
beforehand and not counted:

* ``assumptions s``: deciding the theorem's assumptions (independent of the
  gains; a check decides them once per case, and ``region_map(...,
  assumptions=...)`` takes them from it);
* ``map s`` and ``map cpu``: wall-clock and CPU seconds of one
  :func:`verify.region.region_map` of size N x N (default 200) given those
  verdicts, goal <= 1 s (on a shared machine the CPU time is the steadier
  figure);
* the baseline measured in the same run: the checker's idiom on every
  condition (as tune's oracle: validate the gains, derive the quantities,
  evaluate and decide each condition) on K cells spread over the map (default
  40), whose mean time per cell times N^2 is the naive map's time.  The ratio
  is naive / map.

The sampled cells' verdicts are compared with the map's, every condition (a
disagreement stops the benchmark).  ``--budget`` (boxes per constant) is
passed to the constants (the URDF arms take hours at the default budget).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from verify.case import bundled_cases, load_case
from verify.check import base_values, case_constants
from verify.region import case_at, region_map
from verify.theorems import TheoremInstance, get_theorem
from verify.theorems.evidence import Evidence

TOL = 1e-3
CODE = {"holds": 1, "undecided": 0, "fails": -1}


def naive_cell(case, theorem, region, values, i: int, j: int) -> dict[str, str]:
    """The checker's idiom at one cell, as tune's oracle uses it: every gain validated, every
    quantity derived, every condition evaluated and decided."""
    x, y = region.x, region.y
    point = case_at(case, theorem.id, x.gain, y.gain, x.values[i], y.values[j])
    return TheoremInstance(theorem, point, values).verdicts()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=200)
    parser.add_argument("--sample", type=int, default=40)
    parser.add_argument("--budget", type=int, default=None)
    parser.add_argument("--cases", nargs="*", default=None)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    print(f"region maps {args.size} x {args.size}, naive baseline from {args.sample} cells")
    print(
        f"{'case':<22} {'theorem':<8} {'assumptions s':>13} {'map s':>7} {'map cpu':>7} "
        f"{'exact cells':>11} {'naive s':>9} {'ratio':>7}"
    )
    for name in args.cases or bundled_cases():
        case = load_case(name)
        for tid in case.theorems:
            theorem = get_theorem(tid, base_law=case.base_law)
            constants, _, _ = case_constants(
                case, set(theorem.constants), tol=TOL, budget=args.budget
            )
            values = base_values(constants, case)
            start = time.perf_counter()
            evidence = Evidence(case, values)
            assumptions = {a.id: a.evaluate(evidence).verdict for a in theorem.assumptions}
            decided = time.perf_counter() - start
            start, cpu = time.perf_counter(), time.process_time()
            region = region_map(case, tid, constants, size=args.size, assumptions=assumptions)
            fast, cpu = time.perf_counter() - start, time.process_time() - cpu
            if theorem.parameter_count is not None:
                # as tune's oracle does: the size m found once, not per cell
                count = theorem.parameter_count(case)
                theorem = dataclasses.replace(theorem, parameter_count=lambda _c, m=count: m)
            cells = rng.integers(0, args.size, size=(args.sample, 2))
            start = time.perf_counter()
            for j, i in cells:
                verdicts = naive_cell(case, theorem, region, values, i, j)
                for cid, grid in region.conditions.items():
                    if grid[j, i] != CODE[verdicts[cid]]:
                        raise SystemExit(f"{name} {tid} {cid}: map and checker disagree")
            per_cell = (time.perf_counter() - start) / args.sample
            naive = per_cell * args.size**2
            print(
                f"{name:<22} {tid:<8} {decided:13.3f} {fast:7.3f} {cpu:7.3f} "
                f"{region.exact_cells:11d} {naive:9.1f} {naive / fast:7.0f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
