"""Benchmark of the certified constants as the arm grows, serially and on 2 Dask workers.

Run from the repository root (Dask installed: ``pip install -e '.[dask]'``)::

    python benchmarks/bench_scale.py [--quick] [--budget BOXES]

Two measurements, of whatever :func:`verify.bounds.compute_constants` does
at the time (the method of each bound is printed, so a table of one-box
coarse brackets is not mistaken for one of branch and bound):

1. Growth with dimension.  The six-joint PUMA 560 of ``models/puma560.urdf``
   truncated to k = 2, 3, 4, 5, 6 moving joints: the joints after k become
   fixed at q = 0, so the links beyond are lumped into link k (the URDF
   reader's fixed-joint rule), with the motor inertias of the first k joints
   from ``models/puma560-6.toml`` in an overlay (k = 6 is ``puma560-6``).
   Per constant: boxes and seconds to the issue's tolerance, then the gap
   reached within a fixed box budget (``--budget``).
2. All constants of ``puma560-6`` to the issue's tolerances (beta1, beta2,
   g_m, l_g to 1e-3; l_m, k_c to 1e-2; goal <= 5 minutes with 2 workers),
   serially and on a 2-worker ``LocalCluster`` (the cluster's start-up is
   timed apart; the workers' second pass is the one timed, the first pass on
   fresh workers is printed too), with the serial / 2-worker ratio (goal >= 1.8x on 2 cores)
   and whether the two runs give identical JSON (timings aside).  The
   closed-form ``puma560-3`` follows as a baseline of constants run as
   independent tasks.

The constants cache is off: every figure is computed.  ``--quick`` is a
smoke run: k = 2, 3, 4, three constants, a small budget.
"""

from __future__ import annotations

import argparse
import json
import re
import tempfile
import time
import tomllib
from pathlib import Path

from verify.bounds import cached, compute_constants, open_executor
from verify.model import load_model
from verify.model.files import models_dir

NAMES = ("beta1", "beta2", "l_m", "g_m", "l_g", "k_c")
TOLS = {"beta1": 1e-3, "beta2": 1e-3, "g_m": 1e-3, "l_g": 1e-3, "l_m": 1e-2, "k_c": 1e-2}
JOINTS = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6")


def truncated_puma(k: int, folder: Path):
    """The PUMA 560 with joints k+1..6 fixed at 0 and the first k motor inertias."""
    text = (models_dir() / "puma560.urdf").read_text()
    for name in JOINTS[k:]:
        text, count = re.subn(
            f'<joint name="{name}" type="revolute">', f'<joint name="{name}" type="fixed">', text
        )
        assert count == 1, name
    urdf = folder / f"puma560-{k}j.urdf"
    urdf.write_text(text)
    overlay = tomllib.loads((models_dir() / "puma560-6.toml").read_text())
    lines = [
        "[model]",
        'form = "urdf"',
        f'file = "{urdf.name}"',
        f'name = "puma560-trunc{k}"',
    ]
    for name in JOINTS[:k]:
        lines += [f"[joints.{name}]", f"armature = {overlay['joints'][name]['armature']!r}"]
    path = folder / f"puma560-trunc{k}.toml"
    path.write_text("\n".join(lines) + "\n")
    model = load_model(path)
    assert model.n == k, (k, model.n)
    return model


def _method(bound) -> str:
    if bound.method.startswith("coarse"):
        return "coarse bracket (one box, no branching)"
    return "branch and bound" if "branch and bound" in bound.method else bound.method


def growth(dims, names, budget: int) -> None:
    """Section 1: boxes and seconds per constant as the arm grows; gap within a budget."""
    print("\n1. Growth with dimension: PUMA 560 truncated to k joints")
    to_tol, in_budget, methods = {}, {}, set()
    with tempfile.TemporaryDirectory() as folder:
        for k in dims:
            model = truncated_puma(k, Path(folder))
            for name in names:
                b = compute_constants(model, None, [name], tol=TOLS[name])[name]
                to_tol[k, name] = b
                c = compute_constants(model, None, [name], tol=1e-12, budget=budget)[name]
                in_budget[k, name] = c
                methods.add(_method(b))
    print(f"   method: {'; '.join(sorted(methods))}")
    header = "   k  " + "".join(f"{n:>30s}" for n in names)
    print("\n   to the issue's tolerance: boxes / seconds / stopped by")
    print(header)
    for k in dims:
        cells = []
        for name in names:
            b = to_tol[k, name]
            cells.append(f"{b.boxes:>9d} {b.seconds:8.2f}s {b.stopped_by:>9s}")
        print(f"   {k}  " + "".join(f"{c:>30s}" for c in cells))
    print(f"\n   within a budget of {budget} boxes: relative gap reached (boxes used)")
    print(header)
    for k in dims:
        cells = [f"{in_budget[k, n].gap:9.2e} ({in_budget[k, n].boxes})" for n in names]
        print(f"   {k}  " + "".join(f"{c:>30s}" for c in cells))


def _run(model, executor, tols) -> tuple[dict, float]:
    start = time.perf_counter()
    bounds = {}
    for tol in sorted(set(tols.values())):
        group = [n for n in tols if tols[n] == tol]
        bounds.update(compute_constants(model, None, group, tol=tol, executor=executor))
    return {n: bounds[n] for n in tols}, time.perf_counter() - start


def _json(bounds) -> str:
    return json.dumps({k: b.to_json(timings=False) for k, b in bounds.items()}, sort_keys=True)


def workers(models, tols) -> None:
    """Section 2: all constants serially and on 2 local workers, with the ratio."""
    print("\n2. All constants, serial and on a 2-worker LocalCluster")
    loaded = [load_model(name) for name in models]
    serial = [_run(model, None, tols) for model in loaded]
    start = time.perf_counter()
    with open_executor(workers=2) as executor:
        started = time.perf_counter() - start
        cold = [_run(model, executor, tols) for model in loaded]
        # again on the same workers: their in-process compilations are then warm, as the
        # serial run's are after the first model
        spread = [_run(model, executor, tols) for model in loaded]
    print(f"   LocalCluster(2) start-up {started:.2f} s (not in the ratios)")
    for model, (one, t1), (two, t2), (first, t0) in zip(loaded, serial, spread, cold, strict=True):
        method = "; ".join(sorted({_method(b) for b in one.values()}))
        print(f"\n   {model.name} ({model.n} joints), method: {method}")
        print(
            f"   {'constant':10s} {'tol':>7s} {'lower':>13s} {'upper':>13s} {'gap':>9s}"
            f" {'boxes':>9s} {'serial s':>9s} {'2-worker s':>10s} {'stopped by':>10s}"
        )
        for name in tols:
            b, c = one[name], two[name]
            print(
                f"   {name:10s} {tols[name]:7.0e} {b.lower:13.6g} {b.upper:13.6g} {b.gap:9.2e}"
                f" {b.boxes:9d} {b.seconds:9.2f} {c.seconds:10.2f} {b.stopped_by:>10s}"
            )
        same = "identical" if _json(one) == _json(two) == _json(first) else "DIFFERENT"
        print(
            f"   total: serial {t1:.2f} s, 2 workers {t2:.2f} s (first pass on fresh workers"
            f" {t0:.2f} s), ratio {t1 / t2:.2f}x; JSON without timings {same}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a short smoke run")
    parser.add_argument(
        "--budget", type=int, default=20_000, help="box budget of the fixed-budget table"
    )
    args = parser.parse_args()
    cached.disable()  # every figure is a computation, never an entry of the constants cache
    if args.quick:
        growth((2, 3, 4), ("beta1", "g_m", "l_g"), min(args.budget, 2_000))
        workers(("puma560-3",), {"g_m": 1e-3, "l_g": 1e-3})
        return
    growth((2, 3, 4, 5, 6), NAMES, args.budget)
    workers(("puma560-6", "puma560-3"), {n: TOLS[n] for n in NAMES})


if __name__ == "__main__":
    main()
