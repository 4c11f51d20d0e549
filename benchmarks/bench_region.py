"""Benchmark of the certified gain-region maps against the naive per-cell checker.

Run from the repository root::

    python benchmarks/bench_region.py [--size N] [--sample K]

For each bundled case and each of its theorems (default axes and ranges) it
prints the time of one :func:`verify.region.region_map` of size N x N
(default 200; the certified constants are computed once beforehand and not
counted, goal <= 1 s), and the baseline measured in the same run: the
checker's idiom on every condition (as tune's oracle: validate the gains,
derive the quantities, evaluate and decide each condition; the assumptions,
independent of the gains, are not counted) on K cells spread over the map (default 40), whose mean
time per cell times N^2 is the naive map's time.  The ratio is naive / fast.
The sampled cells' verdicts are compared with the map's, every condition
(a disagreement stops the benchmark).  The dcal map includes the regressor
of :mod:`verify.properties` (about 2.5 s, once per map), which sizes its Gamma.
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
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    print(f"region maps {args.size} x {args.size}, naive baseline from {args.sample} cells")
    print(
        f"{'case':<22} {'theorem':<8} {'map s':>7} {'exact cells':>11} {'naive s':>9} {'ratio':>7}"
    )
    for name in bundled_cases():
        case = load_case(name)
        for tid in case.theorems:
            theorem = get_theorem(tid, base_law=case.base_law)
            if theorem.parameter_count is not None:
                # as the map and tune's oracle do: the size m found once, not per cell
                count = theorem.parameter_count(case)
                theorem = dataclasses.replace(theorem, parameter_count=lambda _c, m=count: m)
            constants, _, _ = case_constants(case, set(theorem.constants), tol=TOL)
            start = time.perf_counter()
            region = region_map(case, tid, constants, size=args.size)
            fast = time.perf_counter() - start
            values = base_values(constants, case)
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
                f"{name:<22} {tid:<8} {fast:7.3f} {region.exact_cells:11d} {naive:9.1f} "
                f"{naive / fast:7.0f}"
            )


if __name__ == "__main__":
    main()
