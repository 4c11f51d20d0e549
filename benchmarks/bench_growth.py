"""Growth of the certified constants' cost with the number of joints: PUMA 2..6, Panda 2..7.

Run from the repository root::

    python benchmarks/bench_growth.py [--robots puma,panda] [--dims 2,3,4] [--only beta1,l_g]
                                      [--budget N]

Each robot is truncated to its first n joints by the URDF overlay's
``lock``: the trailing joints are locked at the midpoint of their range (0
for every PUMA joint and for the Panda's joints 5 and 7; -1.5708 for the
Panda's joint 4 and 1.8675 for its joint 6, whose ranges exclude 0), so the
links beyond joint n are lumped exactly into link n (the URDF reader's rule
for fixed and locked joints).  That is a fair truncation: the n-joint arm's
``M, C, G`` are the full arm's restricted to the locked angles (``M`` its
leading n x n block there, G its first n entries: checked at 200 random
states per n, to 3e-15 and 2e-14), so the objectives keep the full arm's masses,
scales and data, and n = 6 (PUMA) and n = 7 (Panda) are the bundled
``puma560-6`` and ``panda`` themselves.  The PUMA keeps the motor
inertias of ``models/puma560-6.toml`` on its first n joints (a locked
joint's motor no longer moves); the Panda's URDF has none.  The benchmark
``bench_scale.py`` truncated the PUMA by the same rule (its fixed joints at
0) with tolerances of its own; this one uses the defaults.

For each n, every model constant at the default budget
(:data:`verify.bounds.branch.GRAPH_BUDGET`) and tolerance, serially, cache
off, all constants of one truncated robot in one fresh process
(:mod:`benchmarks._tree`; the first constant carries the compilation of the
model's tapes, as in ``bench_arms.py``): certified interval, relative gap
``(upper - lower) / upper``, boxes, and the wall-clock and CPU seconds (of
the process, which a shared machine's load disturbs less).  The growth
table gives, per constant, the ratio of CPU seconds per box from n - 1 to
n joints and their geometric mean per added joint (the box count is capped
by the budget, so the cost per box is what grows); runs under 0.5 CPU s are
too short to time per box and are left out.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from _tree import TIMED_CONSTANTS, run_json

NAMES = ("beta1", "beta2", "l_m", "k_c", "g_m", "g_m_paper", "l_g")
SHORT = 0.5  # CPU seconds below which a run is not timed per box

PROGRAM = (
    """
import json, sys, time, warnings
warnings.simplefilter("ignore")
from pathlib import Path
from verify.bounds import Envelope, cached, compute_constants
from verify.bounds.branch import GRAPH_BUDGET
from verify.model import load_model
overlay, names, budget, n = sys.argv[1], sys.argv[2].split(","), int(sys.argv[3]), int(sys.argv[4])
cached.disable()
model = load_model(Path(overlay))
assert model.n == n, (model.n, n)
"""
    + TIMED_CONSTANTS
)


def _joints(urdf: str) -> list[tuple[str, float, float]]:
    """The URDF's revolute joints in file order (a serial chain's order), with their ranges."""
    import xml.etree.ElementTree as ET  # the bundled file, trusted; the toolkit screens others

    from verify.model.files import models_dir

    root = ET.parse(models_dir() / urdf).getroot()
    joints = []
    for joint in root.iter("joint"):
        if joint.get("type") == "revolute":
            limit = joint.find("limit")
            joints.append((joint.get("name"), float(limit.get("lower")), float(limit.get("upper"))))
    return joints


def overlay(robot: str, n: int, folder: Path) -> Path:
    """A TOML overlay of the robot's URDF with the joints after the n-th locked at mid-range."""
    import tomllib

    from verify.model.files import models_dir

    urdf = {"puma": "puma560.urdf", "panda": "panda.urdf"}[robot]
    joints = _joints(urdf)
    lock = ", ".join(f"{name} = {0.5 * (lo + hi)!r}" for name, lo, hi in joints[n:])
    lines = [f"lock = {{ {lock} }}"] if lock else []
    lines += ["[model]", 'form = "urdf"', f'file = "{urdf}"', f'name = "{robot}-{n}j"']
    if robot == "puma":
        armature = tomllib.loads((models_dir() / "puma560-6.toml").read_text())["joints"]
        for name, _, _ in joints[:n]:
            lines += [f"[joints.{name}]", f"armature = {armature[name]['armature']!r}"]
    path = folder / f"{robot}-{n}j.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _gap(lower: float, upper: float) -> float:
    return (upper - lower) / abs(upper) if upper else float("inf")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="puma,panda", help="puma, panda, comma separated")
    parser.add_argument("--dims", default="", help="joint counts (default: 2..6, 2..7)")
    parser.add_argument("--only", default=",".join(NAMES), help="constants, comma separated")
    parser.add_argument("--budget", type=int, default=0, help="boxes (0: the URDF default)")
    args = parser.parse_args()
    names = args.only.split(",")
    load = os.getloadavg()[0]
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, load {load:.1f}")
    header = f"{'robot':6} {'n':>2} {'constant':9} {'certified interval':>30} {'gap':>9}"
    print(f"{header} {'boxes':>6} {'s':>7} {'cpu s':>7}  stopped by", flush=True)
    for robot in args.robots.split(","):
        full = {"puma": 6, "panda": 7}[robot]
        dims = [int(d) for d in args.dims.split(",")] if args.dims else range(2, full + 1)
        rows = {}
        with tempfile.TemporaryDirectory() as folder:
            for n in dims:
                path = overlay(robot, n, Path(folder))
                rows[n] = run_json(PROGRAM, str(path), args.only, str(args.budget), str(n))
                for name in names:
                    lower, upper, boxes, seconds, cpu, stopped = rows[n][name]
                    interval = f"[{lower:.6g}, {upper:.6g}]"
                    print(
                        f"{robot:6} {n:2d} {name:9} {interval:>30} {_gap(lower, upper):9.3g}"
                        f" {boxes:6d} {seconds:7.1f} {cpu:7.1f}  {stopped}",
                        flush=True,
                    )
        _growth(robot, rows, names)
    print(f"load at the end {os.getloadavg()[0]:.1f}")


def _growth(robot: str, rows: dict, names: list[str]) -> None:
    """CPU ms per box, the ratio to n - 1 joints, and the geometric mean per added joint.

    Runs under :data:`SHORT` CPU seconds are too short to time per box: shown
    as ``-`` and left out of the mean (taken from the first timed n to the last).
    """
    dims = sorted(rows)
    print(f"\n{robot}: CPU ms per box, and (ratio to n - 1 joints)")
    print(f"{'constant':9} " + " ".join(f"{f'n={n}':>14}" for n in dims) + f" {'per joint':>10}")
    for name in names:
        cost = {
            n: 1e3 * rows[n][name][4] / max(rows[n][name][2], 1)
            for n in dims
            if rows[n][name][4] >= SHORT
        }
        cells = []
        for n in dims:
            if n not in cost:
                cells.append(f"{'-':>14}")
            elif n - 1 in cost:
                cells.append(f"{f'{cost[n]:.2f} ({cost[n] / cost[n - 1]:.2f})':>14}")
            else:
                cells.append(f"{cost[n]:14.2f}")
        timed = sorted(cost)
        steps = timed[-1] - timed[0] if timed else 0
        mean = (cost[timed[-1]] / cost[timed[0]]) ** (1 / steps) if steps else float("nan")
        print(f"{name:9} " + " ".join(cells) + f" {mean:10.2f}")
    print(flush=True)


if __name__ == "__main__":
    main()
