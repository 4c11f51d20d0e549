"""Benchmark of gain tuning on every bundled case.

Run from the repository root::

    python benchmarks/bench_tune.py [--repeat N]

For each bundled case and each theorem it lists: the median time of the
programs and searches (:func:`verify.tune.optimise`; the certified constants
are computed once beforehand and not counted, goal < 1 s each), and whether
one full :func:`verify.tune.tune` call, whose re-check with
:func:`verify.check.check_case` recomputes every constant from scratch, verifies
the tuned case (the re-check's own time beside it).  Then the tuned gains
next to the published ones for Bouakrif et al.'s PUMA 560 (the case as
published, whose A1 no gain can mend, and a variant without friction, in
which A1 holds) and for Sadegh et al.'s SCARA, with lambda_p kept and searched.

Since the programs are generated from the theorems' expressions (no program
is written by hand), the time to generate one (:func:`verify.tune.programs.
formulate`: inlining, translating, cvxpy's DCP analysis) is printed beside
the baseline measured in the same run, one Clarabel solve of the generated
program (objective "gains", the searched scalar at the case's value), with
their ratio.  ``--cases`` limits the run to some bundled cases (the URDF
ones compute their constants for a long time).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
import tomllib
from pathlib import Path

import cvxpy as cp
import numpy as np

from verify.case import bundled_cases, case_from_data, load_case
from verify.check import base_values
from verify.theorems import TheoremInstance, get_theorem
from verify.tune import TuningOptions, optimise, tune, tuning_constants
from verify.tune.programs import Context, formulate
from verify.tune.solve import CLARABEL as _CLARABEL
from verify.tune.solve import program_objective as _objective
from verify.tune.tomltext import format_value, replace_table

TOL = 1e-3


def _gains(gains: dict, names) -> str:
    return ", ".join(
        f"{k} = {format_value(np.vectorize(lambda x: float(f'{x:.6g}'))(gains[k]))}" for k in names
    )


def _generation(case, theorem_id: str, constants, repeat: int) -> tuple[float, float]:
    """Median seconds to generate the program, and to solve it once (the baseline)."""
    theorem = get_theorem(theorem_id, base_law=case.base_law)
    values = base_values(dict(constants), case)
    ctx = Context(
        case, theorem, values, TheoremInstance(theorem, case, values).environment(), (0.1, 1.0)
    )
    generate, solve = [], []
    for _ in range(repeat):
        m = cp.Variable(nonneg=True)
        start = time.perf_counter()
        f = formulate(ctx, m)
        generate.append(time.perf_counter() - start)
        if f.search is not None:
            f.search.set(f.search.start)
        problem = cp.Problem(_objective(f, "gains", m), [c for _, c in f.constraints] + [m == 1e-3])
        start = time.perf_counter()
        problem.solve(solver=cp.CLARABEL, **_CLARABEL)
        solve.append(time.perf_counter() - start)
    return statistics.median(generate), statistics.median(solve)


def _bench(label: str, case, repeat: int) -> dict:
    tol = TOL
    results = {}
    for theorem in case.theorems:
        constants = tuning_constants(case, theorem, tol=tol)
        generate, solve = _generation(case, theorem, constants, repeat)
        print(
            f"{label:28s} {theorem:7s} generate the program {generate * 1e3:.1f} ms, "
            f"one solve (baseline) {solve * 1e3:.1f} ms, ratio {generate / solve:.2f}"
        )
        options = TuningOptions(tol=tol)
        times = [optimise(case, theorem, constants, options).seconds for _ in range(repeat)]
        result = tune(case, theorem, options, constants=constants)
        results[theorem] = result
        flag = "" if statistics.median(times) < 1 else "  (over the 1 s goal)"
        print(
            f"{label:28s} {theorem:7s} tol {tol:g}: median {statistics.median(times):.3f} s "
            f"over {repeat}; {result.status}, "
            f"{'verified' if result.verified else 'NOT verified'} "
            f"(re-check {result.recheck.seconds if result.recheck else 0:.1f} s){flag}"
        )
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--cases", nargs="*", help="bundled cases to run (default: all)")
    args = parser.parse_args()
    print("time to tune (programs and searches; constants cached, re-check not counted)")
    tuned = {}
    for name in args.cases or bundled_cases():
        tuned[name] = _bench(name, load_case(name), args.repeat)
    if "bouakrif-puma560" in tuned:
        _published(tuned, args.repeat)


def _published(tuned: dict, repeat: int) -> None:
    """The tuned gains beside the published ones (Bouakrif et al., Sadegh et al.)."""
    original = load_case("bouakrif-puma560")
    with tempfile.TemporaryDirectory() as folder:
        text = replace_table(
            original.path.read_text(encoding="utf-8"), "disturbance", {"kind": "none"}
        )
        path = Path(folder) / "bouakrif-puma560-no-friction.toml"
        path.write_text(text, encoding="utf-8")
        variant = case_from_data(tomllib.loads(text), path)
        no_friction = _bench("bouakrif (no friction)", variant, repeat)["doilc"]

    names = ("sigma", "K_v", "K_p", "eta")
    print("\nBouakrif et al., PUMA 560, doilc (objective: smallest gains, margin 1e-3)")
    print(f"  published:                 {_gains(original.gains, names)}")
    honest = tuned["bouakrif-puma560"]["doilc"]
    print(f"  tuned, case as published:  {_gains(honest.gains, names)}")
    for aid, detail in honest.failing_assumptions:
        print(f"    NOT verified: assumption {aid} fails, no gains can mend it: {detail}")
    print(f"  tuned, VARIANT without friction (d = 0, l_d = 0): {_gains(no_friction.gains, names)}")
    print(f"    {'verified' if no_friction.verified else 'NOT verified'} by the re-check")

    if "sadegh-scara" not in tuned:
        return
    scara = load_case("sadegh-scara")
    tol = TOL
    print(f"\nSadegh et al., SCARA stand-in arm (constants to {TOL:g})")
    print(f"  published / case:  {_gains(scara.gains, scara.gains)}")
    print("  lambda_p, F_p, dt kept from the case:")
    for theorem, result in tuned["sadegh-scara"].items():
        word = "verified" if result.verified else "NOT verified"
        print(f"    {theorem:5s} {_gains(result.gains, result.tuned)}  ({word})")
    print("  lambda_p searched too (free_lambda_p=True):")
    for theorem in scara.theorems:
        constants = tuning_constants(scara, theorem, tol=tol)
        result = tune(
            scara, theorem, TuningOptions(tol=tol, free_lambda_p=True), constants=constants
        )
        word = "verified" if result.verified else "NOT verified"
        print(
            f"    {theorem:5s} {_gains(result.gains, result.tuned)}  ({word}; "
            f"{result.seconds:.2f} s)"
        )


if __name__ == "__main__":
    main()
