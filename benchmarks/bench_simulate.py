"""Benchmark of the simulation stage (a script that prints figures, not a test).

1. 40 DO-ILC trials of the PUMA 560 (case ``bouakrif-puma560``: Sec. 4
   gains, friction (30)-(34), T = 3 s on a 1 ms grid) on the fast path
   (compiled RK4); goal <= 0.1 s on the 2-core machine.
2. The same closed loop written with numpy and integrated by scipy's
   ``solve_ivp`` (RK45, rtol 1e-6) for a few trials, scaled to 40; goal:
   the fast path at least 200 times faster.
3. The fast path's largest position deviation from a CVODES reference run
   (abstol = reltol 1e-10, the learning fed by CVODES's own states) over
   all 40 trials; goal <= 1e-6 rad.
4. First and last sup-norm errors, Lyapunov verdict and CVODES deviation
   of every bundled case and scheme.

Run with ``python benchmarks/bench_simulate.py`` (about a minute).

``python benchmarks/bench_simulate.py --stiff [--baseline DIR]`` measures
instead the stiff cases (``bouakrif-ur5``, ``tayebi-thm2-panda``): wall and
CPU seconds of the whole run with its checks (compiled code warmed up
first), the method and steps per interval, and the half-step and CVODES
deviations, each in a fresh process; with ``--baseline`` the same in an
earlier source tree (e.g. ``git archive 64a3476 verify models``) in the same
run, and the ratio of this tree's CPU seconds to the baseline's.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
import sympy as sp
from _tree import run_json
from scipy.integrate import solve_ivp

from verify.case import bundled_cases, load_case
from verify.model.workspace import ModelData
from verify.simulate import simulate, simulate_reference

TRIALS = 40
SCIPY_TRIALS = 2
REPEATS = 5


def fast_path_seconds(case, substeps: int = 1) -> tuple[float, object]:
    """Best of REPEATS wall-clock times of the 40 trials (compiled code cached by a warm-up)."""
    simulate(case, iterations=2, check=False, substeps=substeps)
    best, result = np.inf, None
    for _ in range(REPEATS):
        result = simulate(case, iterations=TRIALS, check=False, substeps=substeps)
        best = min(best, result.timings["fast"])
    return best, result


class NumpyDoIlc:
    """Bouakrif et al.'s DO-ILC (13)-(14) with friction (30)-(34), in numpy, for solve_ivp."""

    def __init__(self, case) -> None:
        self.case = case
        self.data = ModelData(case.model)
        n = case.model.n
        self.n = n
        self.sigma = case.scalar("sigma", theorem="doilc")
        self.K_v = case.gain("K_v", n, theorem="doilc")
        self.K_p = case.gain("K_p", n, theorem="doilc")
        self.eta = case.gain("eta", n, theorem="doilc")
        dist = case.disturbance
        self.c1, self.c2 = np.array(dist.c1), np.array(dist.c2)
        self.l, self.K = dist.l, dist.K
        self.traj = case.trajectory
        # Lambdified once: the right-hand side is called thousands of times per trial.
        traj = case.trajectory
        self._desired = [
            sp.lambdify(traj.t, list(m), modules="numpy") for m in (traj.q, traj.qd, traj.qdd)
        ]

    def desired(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return tuple(np.array(f(t), dtype=float) for f in self._desired)

    def rhs(self, t: float, x: np.ndarray, times: np.ndarray, S: np.ndarray) -> np.ndarray:
        n = self.n
        q, qd = x[:n], x[n:]
        q_d, qd_d, qdd_d = self.desired(t)
        s = np.array([np.interp(t, times, S[:, i]) for i in range(n)])
        M = self.data.M(q)
        C = self.data.C(q, qd)
        G = self.data.G(q)
        e, ed = q_d - q, qd_d - qd
        tau = M @ (qdd_d + self.K_v @ ed + self.K_p @ e + s) + C @ qd
        d = self.c1 * np.sign(qd) + self.c2 * qd
        d_r = d + (np.clip(tau, -self.K, self.K) - d) * np.exp(-((qd / self.l) ** 2))
        qdd = np.linalg.solve(M, tau - d_r - C @ qd - G)
        return np.concatenate([qd, qdd])

    def trials(self, count: int, times: np.ndarray) -> list[np.ndarray]:
        n = self.n
        x0 = np.concatenate([self.desired(0.0)[0], self.desired(0.0)[1]])
        q_d = self.traj.evaluate(times, 0)
        qd_d = self.traj.evaluate(times, 1)
        S = np.zeros((len(times), n))
        states = []
        for _ in range(count):
            sol = solve_ivp(
                self.rhs,
                (times[0], times[-1]),
                x0,
                method="RK45",
                rtol=1e-6,
                t_eval=times,
                args=(times, S),
            )
            X = sol.y.T
            states.append(X)
            z = (qd_d - X[:, n:]) + self.sigma * (q_d - X[:, :n])
            S = S + z @ self.eta.T
        return states


STIFF_CASES = ("bouakrif-ur5", "tayebi-thm2-panda")

_STIFF_RUN = r"""
import json, sys, time
from verify.case import load_case
from verify.simulate import simulate

case = load_case(sys.argv[1])
simulate(case, iterations=1, check=False)  # warm-up: build (or load) the compiled code
cpu, wall = time.process_time(), time.perf_counter()
result = simulate(case)
cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
i = result.integrator
keys = ("half_step_deviation", "cvodes_deviation", "cvodes_position_deviation",
        "cvodes_lyapunov_deviation")
print(json.dumps({"cpu": cpu, "wall": wall, "methods": sorted(set(i.get("methods", ["RK4"]))),
                  "substeps": sorted(set(i["substeps"])), "trials": len(result.trials),
                  "lyapunov": result.verdict, "resolution": result.resolution,
                  **{k: i[k] for k in keys}}))
"""


def _stiff_run(name: str, tree: str | None) -> dict:
    """One whole run of a case in a fresh process, on ``tree``'s sources (None: this one)."""
    return run_json(_STIFF_RUN, name, tree=tree)


def stiff(baseline: str | None) -> None:
    """The stiff cases on this tree (and on ``baseline``), with the CPU ratio of the two."""
    print(f"load before: {os.getloadavg()[0]:.2f}")
    trees = {"this": None} | ({"baseline": baseline} if baseline else {})
    for name in STIFF_CASES:
        runs = {label: _stiff_run(name, tree) for label, tree in trees.items()}
        for label, r in runs.items():
            print(
                f"{name:<18} {label:<8} {r['wall']:6.1f} s wall {r['cpu']:6.1f} s CPU  "
                f"{'/'.join(r['methods'])} steps {r['substeps']}  "
                f"half-step {r['half_step_deviation']:.3g}  CVODES state "
                f"{r['cvodes_deviation']:.3g}, positions {r['cvodes_position_deviation']:.3g} "
                f"rad, V {r['cvodes_lyapunov_deviation']:.3g}"
            )
        if baseline:
            ratio = runs["this"]["cpu"] / runs["baseline"]["cpu"]
            print(f"{name:<18} CPU ratio this / baseline: {ratio:.3f}")
    print(f"load after: {os.getloadavg()[0]:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stiff", action="store_true", help="measure the stiff cases only")
    parser.add_argument("--baseline", metavar="DIR", help="source tree of an earlier version")
    args = parser.parse_args()
    if args.stiff:
        stiff(str(Path(args.baseline).resolve()) if args.baseline else None)
        return
    case = load_case("bouakrif-puma560")
    print(f"case {case.name}: {TRIALS} DO-ILC trials of {case.trajectory.T:g} s on a 1 ms grid")

    seconds, fast = fast_path_seconds(case)
    print(f"fast path (best of {REPEATS}): {seconds:.4f} s  (goal <= 0.1 s)")
    print(f"  method: {fast.integrator['method']}")
    print(f"  RK4 steps per grid interval: {sorted(set(fast.integrator['substeps']))}")

    numpy_loop = NumpyDoIlc(case)
    start = time.perf_counter()
    states = numpy_loop.trials(SCIPY_TRIALS, fast.times)
    scipy_seconds = (time.perf_counter() - start) / SCIPY_TRIALS * TRIALS
    print(
        f"scipy solve_ivp RK45 rtol 1e-6, numpy closed loop: {SCIPY_TRIALS} trials, "
        f"scaled to {TRIALS}: {scipy_seconds:.1f} s"
    )
    print(f"  speed-up of the fast path: {scipy_seconds / seconds:.0f}x  (goal >= 200x)")
    scipy_gap = max(
        float(np.max(np.abs(X[:, :3] - fast.trials[k].signals["q"]))) for k, X in enumerate(states)
    )
    print(f"  largest |q_scipy - q_fast| over its trials: {scipy_gap:.2e} rad")

    start = time.perf_counter()
    reference = simulate_reference(case, iterations=TRIALS)
    print(
        f"CVODES reference (abstol = reltol 1e-10), {TRIALS} trials: "
        f"{time.perf_counter() - start:.1f} s"
    )
    runs = {1: (seconds, fast), 2: fast_path_seconds(case, substeps=2)}
    for substeps, (took, run) in runs.items():
        gaps = [
            float(np.max(np.abs(a.signals["q"] - b.signals["q"])))
            for a, b in zip(run.trials, reference.trials, strict=True)
        ]
        worst = int(np.argmax(gaps))
        print(
            f"  {substeps} RK4 step(s) per interval ({took:.4f} s): largest |q_fast - q_cvodes| "
            f"= {max(gaps):.2e} rad at trial {worst + 1} (goal <= 1e-6 rad)"
        )

    print()
    print("bundled cases (default trials or periods; checks on)")
    header = f"{'case':<18} {'scheme':<7} {'K':>3} {'first sup |e| [rad]':<26} "
    header += f"{'last sup |e| [rad]':<26} {'Lyapunov':<16} {'cvodes dev [rad]':<16} s"
    print(header)
    for name in bundled_cases():
        case = load_case(name)
        for scheme in case.theorems:
            result = simulate(case, scheme=scheme)
            first = np.array2string(result.trials[0].error_sup, precision=3)
            last = np.array2string(result.trials[-1].error_sup, precision=3)
            verdict = result.verdict
            if not result.finished:
                verdict = f"DIVERGED k={result.diverged.trial}"
            dev = result.integrator["cvodes_position_deviation"]
            print(
                f"{name:<18} {scheme:<7} {len(result.trials):>3} {first:<26} {last:<26} "
                f"{verdict:<16} {dev:<16.2e} {result.seconds:.1f}"
            )


if __name__ == "__main__":
    main()
