"""Referee: certified constants of random planar link models contain independent estimates.

The models are seeded random 2- and 3-link planar arms in a vertical plane,
written as link-parameter files and loaded by the toolkit.  The referee
below knows nothing of the toolkit: it writes the arm's dynamics in plain
NumPy (centre-of-mass Jacobians by hand, M = sum m J^T J + I J_w^T J_w,
derivatives by the complex step, which is exact to rounding for these
analytic functions, C by Christoffel symbols, G as the gradient of the
potential) and estimates each constant by seeded sampling plus L-BFGS-B
from the best samples (scipy.optimize).

Each estimate is a value at a point, so it can exceed neither the
supremum nor the certified upper end (an infimum: nor fall below the lower
end); and with 1e-3 gaps and a global search of these small problems it is
not below the certified lower end either.  The only allowance is the
rounding of the referee's own float evaluation: a few hundred operations,
each of relative error 2^-53, on terms of the size of the constant, so a
relative 1e-12 (about 4500 ulps) covers it with room.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from verify.bounds import Envelope, compute_constants
from verify.model import load_model

NAMES = ("beta1", "beta2", "l_m", "g_m", "l_g", "k_c")
ROUNDING = 1e-12
STEP = 1e-30  # complex step


def _arm(seed: int, n: int) -> dict:
    rng = np.random.default_rng(seed)

    def decimal(lo: float, hi: float) -> float:
        return round(float(rng.uniform(lo, hi)), 3)

    links = []
    for _ in range(n):
        length = decimal(0.3, 1.0)
        links.append(
            {
                "m": decimal(0.5, 3.0),
                "l": length,
                "lc": round(length * decimal(0.2, 0.9), 3),
                "I": decimal(0.01, 0.2),
            }
        )
    return {"links": links, "g": 9.81}


def _toml(arm: dict, name: str) -> str:
    lines = [
        "[model]",
        f'name = "{name}"',
        f'title = "random planar arm {name}"',
        'source = "tests/bounds/test_referee.py"',
        'form = "links"',
        'gravity = [0, "-g", 0]',
        "",
    ]
    for i in range(len(arm["links"])):
        lines += ["[[joints]]", f'name = "q{i + 1}"', ""]
    lines += ["[parameters]", f"g = {{ value = {arm['g']} }}"]
    for i, link in enumerate(arm["links"], start=1):
        for key in ("m", "l", "lc", "I"):
            lines.append(f"{key}{i} = {{ value = {link[key]} }}")
    lines.append("")
    for i in range(1, len(arm["links"]) + 1):
        lines += [
            "[[links]]",
            f'joint = "q{i}"',
            f'a = "l{i}"',
            f'mass = "m{i}"',
            f'com = ["lc{i} - l{i}", 0, 0]',
            f'inertia = "I{i}"',
            "",
        ]
    return "\n".join(lines)


class Referee:
    """The arm's dynamics in plain NumPy (complex-safe, for the complex step)."""

    def __init__(self, arm: dict) -> None:
        self.links = arm["links"]
        self.g = arm["g"]
        self.n = len(self.links)

    def _com_jacobians(self, q):
        theta = np.cumsum(q)
        jacobians = []
        for i, link in enumerate(self.links):
            jac = np.zeros((2, self.n), dtype=q.dtype)
            for j in range(i + 1):
                for k in range(j, i + 1):
                    arm = self.links[k]["l"] if k < i else link["lc"]
                    jac[0, j] += -arm * np.sin(theta[k])
                    jac[1, j] += arm * np.cos(theta[k])
            jacobians.append(jac)
        return jacobians

    def M(self, q):
        M = np.zeros((self.n, self.n), dtype=q.dtype)
        for i, (link, jac) in enumerate(zip(self.links, self._com_jacobians(q), strict=True)):
            spin = np.zeros(self.n)
            spin[: i + 1] = 1.0
            M = M + link["m"] * jac.T @ jac + link["I"] * np.outer(spin, spin)
        return M

    def G(self, q):
        # dV/dq with V = sum m g y_c: the y rows of the Jacobians
        return sum(
            link["m"] * self.g * jac[1]
            for link, jac in zip(self.links, self._com_jacobians(q), strict=True)
        )

    def _derivative(self, f, q, j):
        shift = np.zeros(self.n, dtype=complex)
        shift[j] = STEP * 1j
        return np.imag(f(q.astype(complex) + shift)) / STEP

    def dM(self, q):
        return [self._derivative(self.M, q, j) for j in range(self.n)]

    def dG(self, q):
        return np.stack([self._derivative(self.G, q, j) for j in range(self.n)], axis=1)

    def C(self, q, v):
        dM = self.dM(q)
        C = np.zeros((self.n, self.n))
        for k in range(self.n):
            for j in range(self.n):
                C[k, j] = sum(
                    0.5 * (dM[i][k, j] + dM[j][k, i] - dM[k][i, j]) * v[i] for i in range(self.n)
                )
        return C


def _estimate(sign, f, dim, box_lo, box_hi, seed):
    """Best value of sign * f by seeded sampling, then L-BFGS-B from the best five."""
    rng = np.random.default_rng(seed)
    lo = np.concatenate([box_lo, -np.ones(dim - len(box_lo))])
    hi = np.concatenate([box_hi, np.ones(dim - len(box_hi))])
    points = lo + rng.random((600, dim)) * (hi - lo)
    values = np.array([sign * f(x) for x in points])
    best = float(values.max())
    for x0 in points[np.argsort(-values)[:5]]:
        result = minimize(
            lambda x: -sign * f(x),
            x0,
            method="L-BFGS-B",
            bounds=list(zip(lo, hi, strict=True)),
            options={"maxiter": 200},
        )
        best = max(best, -float(result.fun))
    return sign * best


@pytest.mark.parametrize(("seed", "n"), [(11, 2), (12, 2), (13, 3)])
def test_certified_constants_contain_the_referee_estimate(
    tmp_path, seed, n, constant_objectives
) -> None:
    arm = _arm(seed, n)
    path = tmp_path / f"arm{seed}.toml"
    path.write_text(_toml(arm, f"arm{seed}"))
    model = load_model(path)
    envelope = Envelope.from_model(model)
    box = np.array([envelope.joints[str(q)] for q in model.q])
    bounds = compute_constants(model, envelope, NAMES, tol=1e-3)
    ref = Referee(arm)
    for name, (sign, f, dim) in constant_objectives(ref).items():
        b = bounds[name]
        assert b.stopped_by == "tolerance", name
        estimate = _estimate(sign, f, dim, box[:, 0], box[:, 1], seed)
        slack = ROUNDING * max(abs(estimate), 1.0)
        assert b.lower - slack <= estimate <= b.upper + slack, (name, b.lower, estimate, b.upper)
        assert math.isfinite(b.upper)
