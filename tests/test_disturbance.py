"""Disturbance models as classes: a model defined here works in every stage unchanged.

The class below is a disturbance the papers do not have (a constant torque
on every joint).  Registered from this module, it is read from a case file,
bounded by the checker, simulated and reported, with no other module edited.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import casadi as ca
import numpy as np
import pytest

from verify.bounds.result import Bound
from verify.bounds.value import Value
from verify.case import load_case
from verify.check import check_case
from verify.disturbance import DISTURBANCES, Disturbance, NoDisturbance, RandomSine, register
from verify.errors import InputError
from verify.report import build_report
from verify.simulate import simulate
from verify.simulate.plant import Plant


@dataclass(frozen=True, kw_only=True)
class ConstantTorque(Disturbance):
    """d = level on every joint, the same on every trial."""

    kind: ClassVar[str] = "test-constant"
    keys: ClassVar[frozenset[str]] = frozenset({"level"})
    repetitive: ClassVar[bool] = True

    level: float

    @classmethod
    def from_table(cls, table, reader, n, description):
        if "level" not in table:
            raise reader.fail("disturbance.level", "missing")
        return cls(
            level=reader.number(table["level"], "disturbance.level"), description=description
        )

    def bound(self, *, n, T, velocity, source):
        # ||level 1|| = sqrt(n) |level|: one rounding each of sqrt and of the product
        exact = math.sqrt(n) * abs(self.level)
        lower = math.nextafter(math.nextafter(exact, 0.0), 0.0)
        upper = math.nextafter(math.nextafter(exact, math.inf), math.inf)
        return Bound("l_d", Value(max(lower, 0.0), upper, exact), {}, "constant torque"), [
            f"a constant torque {self.level:g} on every joint"
        ]

    def torque(self, *, qd, tau, draw, signals, sign):
        return self.level * ca.SX.ones(qd.numel())

    def sup_on(self, n, times):
        return math.sqrt(n) * abs(self.level)

    def parameter_rows(self):
        return [("level", self.level)]


@pytest.fixture
def constant_torque():
    register(ConstantTorque)
    yield ConstantTorque
    DISTURBANCES.pop(ConstantTorque.kind)


CASE = """
[case]
name = "constant-torque"
model = "planar2"
theorems = ["ailc-2"]

[gains]
K_P = 10
K_D = 10
Gamma = 10

[trajectory]
T = 1
q_d = ["sin(2*pi*t)", "cos(2*pi*t)"]

[disturbance]
kind = "test-constant"
{table}

[simulation]
iterations = 2
dt = 0.01
"""


def _case_file(tmp_path: Path, table: str = "level = 0.5") -> Path:
    path = tmp_path / "constant-torque.toml"
    path.write_text(CASE.format(table=table))
    return path


def test_a_model_registered_here_loads_from_a_case(constant_torque, tmp_path):
    case = load_case(_case_file(tmp_path, 'level = 0.5\ndescription = "a test"'))
    assert case.disturbance == ConstantTorque(level=0.5, description="a test")
    assert case.disturbance.to_json() == {
        "kind": "test-constant",
        "level": 0.5,
        "description": "a test",
    }


@pytest.mark.parametrize(
    ("table", "field", "reason"),
    [
        ('level = "high"', "disturbance.level", "expected a number"),
        ("level = nan", "disturbance.level", "not finite"),
        ("", "disturbance.level", "missing"),
        ("level = 1\namplitude = 2", "disturbance.amplitude", "not used by kind = 'test-constant'"),
        ("level = 1\ngremlins = 2", "disturbance.gremlins", "unknown key"),
    ],
)
def test_its_bad_values_name_file_field_and_reason(constant_torque, tmp_path, table, field, reason):
    path = _case_file(tmp_path, table)
    # one line: the file, the field, the reason
    with pytest.raises(InputError, match=f"^{re.escape(f'{path}: {field}: ')}.*{reason}"):
        load_case(path)


def test_an_unregistered_kind_is_refused_with_the_registered_ones(tmp_path):
    *first, last = DISTURBANCES  # the registry's kinds, in their order of registration
    assert "test-constant" not in DISTURBANCES and len(first) >= 1
    expected = f"expected {', '.join(first)} or {last}, got 'test-constant'"
    with pytest.raises(InputError, match=re.escape(expected)):
        load_case(_case_file(tmp_path))


def test_it_is_bounded_and_checked(constant_torque, tmp_path):
    report = check_case(load_case(_case_file(tmp_path)))
    l_d = report.constants["l_d"]
    assert l_d.lower <= math.sqrt(2) * 0.5 <= l_d.upper
    assert "a constant torque 0.5 on every joint" in report.assumptions_made


def test_its_torque_enters_the_plant(constant_torque, tmp_path):
    """qddot(level) - qddot(none) = M(q)^-1 (level 1) at any state: the plant adds the torque."""
    case = load_case(_case_file(tmp_path))
    plain = Plant.from_case(dataclasses.replace(case, disturbance=NoDisturbance()), 0.01)
    pushed = Plant.from_case(case, 0.01)
    q, qd, tau = (ca.SX.sym(name, 2) for name in ("q", "qd", "tau"))
    draw = ca.SX.sym("draw")
    difference = ca.Function(
        "difference",
        [q, qd, tau, draw],
        [
            pushed.acceleration({}, q, qd, tau, draw) - plain.acceleration({}, q, qd, tau, draw),
            plain.M(q),
        ],
    )
    state = ([0.3, -1.2], [0.5, 2.0], [1.0, -4.0], 0.0)
    gap, mass = (np.asarray(v) for v in difference(*state))
    expected = np.linalg.solve(mass, [0.5, 0.5])
    # two LDL^T solves of a 2x2 system of norm ~10 against numpy's: a few ulps of 1
    np.testing.assert_allclose(gap.ravel(), expected, rtol=0, atol=1e-13)


def test_it_simulates(constant_torque, tmp_path):
    result = simulate(load_case(_case_file(tmp_path)), check=False, compiled=False)
    assert result.diverged is None
    assert len(result.trials) == 2
    assert all(np.isfinite(r.lyapunov) for r in result.trials)


def test_it_is_reported(constant_torque, tmp_path):
    case = load_case(_case_file(tmp_path, 'level = 0.5\ndescription = "a test"'))
    report = build_report(case, simulate=False, command="verify report constant-torque")
    assert report.data["disturbance"] == case.disturbance.to_json()
    for label, value in [("kind", "test-constant"), ("level", "0.5"), ("description", "a test")]:
        assert f'<th scope="row">disturbance: {label}</th><td>{value}</td>' in report.html


def test_a_negative_amplitude_bounds_the_norm_by_its_magnitude():
    """||a r_k sin t 1|| = |a| r_k |sin t| sqrt(n): l_d is |a| sqrt(2) sin 0.5, never negative."""
    bound, _ = RandomSine(amplitude=-2.0, seed=1).bound(n=2, T=0.5, velocity=[], source="x")
    exact = 2.0 * math.sqrt(2) * math.sin(0.5)
    assert 0.0 <= bound.lower <= exact <= bound.upper
    assert "the magnitude of the amplitude 2" in bound.method
