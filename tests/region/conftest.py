"""Region maps' shared fixtures: DO-ILC on given constants, Tayebi's Theorem 3 certified."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import sympy as sp

from verify import bounds as bnd
from verify.bounds.value import Value
from verify.case import load_case
from verify.check import case_constants, evaluate_case
from verify.disturbance import NoDisturbance
from verify.region import region_map
from verify.theorems import Condition, get_theorem, register
from verify.theorems import symbolic as sy


def exact_bound(name: str, value: float) -> bnd.Bound:
    """A constant given as an exact point (a Bound without a computation)."""
    return bnd.Bound(name, Value(value, value, value), {}, "given")


@pytest.fixture(scope="session")
def given_bound():
    """:func:`exact_bound`, for the tests."""
    return exact_bound


@pytest.fixture(scope="session")
def puma():
    return load_case("bouakrif-puma560")


@pytest.fixture(scope="session")
def doilc_constants():
    # psi = g_m / beta1 + l_m (l_d + l_g) / beta1^2 = 8: sigma^2 >= 2 psi iff sigma >= 4
    values = {"beta1": 1.0, "beta2": 2.0, "g_m": 8.0, "l_m": 0.0, "l_d": 0.0, "l_g": 0.0}
    return {k: exact_bound(k, v) for k, v in values.items()}


@pytest.fixture(scope="session")
def doilc_map(puma, doilc_constants):
    # cell centres 1, 2, ..., 50 on both axes (sigma and k_v); the case: sigma 25, K_v 27,
    # eta 4, so mu = 4/27 and kv_sigma_eta reads k_v - sigma >= 2 k_v / 27, i.e. 27 sigma <= 25 k_v
    return region_map(puma, "doilc", doilc_constants, ranges="0.5,50.5,0.5,50.5", size=50)


@pytest.fixture(scope="session")
def still(puma):
    """The PUMA case without its friction: d = 0 is repetitive, so A1 holds."""
    return dataclasses.replace(puma, disturbance=NoDisturbance())


@pytest.fixture(scope="session")
def still_map(still, doilc_constants):
    """:func:`doilc_map` on :func:`still`: every assumption holds."""
    return region_map(still, "doilc", doilc_constants, ranges="0.5,50.5,0.5,50.5", size=50)


@pytest.fixture(scope="session")
def tayebi():
    case = load_case("tayebi-thm3")
    theorem = get_theorem("ailc-3")
    constants, _, _ = case_constants(case, set(theorem.constants))
    return case, constants


def _naive(case, theorem_id, constants, x_gain, y_gain, xv, yv):
    """The checker's verdicts on the case with the two gains set (and DO-ILC's ties)."""
    exact = dict(case.exact_gains)

    def scalar(v):
        a = np.empty((), dtype=object)
        a[()] = sp.Rational(v)
        return a

    exact[x_gain], exact[y_gain] = scalar(xv), scalar(yv)
    if theorem_id == "doilc":
        mu = sp.Rational(4, 27)
        exact["K_p"] = scalar(sp.Rational(exact["sigma"][()] * exact["K_v"][()]))
        exact["eta"] = scalar(mu * exact["K_v"][()])
    floats = {k: v.astype(float) for k, v in exact.items()}
    point = dataclasses.replace(case, gains=floats, exact_gains=exact)
    theorem = get_theorem(theorem_id, base_law=case.base_law)
    return evaluate_case(point, constants, [theorem])[0].verdicts


@pytest.fixture(scope="session")
def naive():
    """The checker's verdicts at one point, computed without the region's machinery."""
    return _naive


# DO-ILC with a condition over both axes and an interval constant: no exact form, so the
# checker decides it cell by cell
COUPLED = dataclasses.replace(
    get_theorem("doilc"),
    id="region-coupled",
    conditions=(
        *get_theorem("doilc").conditions,
        Condition(
            "sigma_kv_psi",
            r"\sigma \lambda_{\min}(K_v) \ge 2 \psi",
            "test",
            sy.scalar("sigma") * sy.lambda_min(sy.matrix("K_v")),
            2 * sy.scalar("psi"),
        ),
    ),
)
register(COUPLED, replace=True)


@pytest.fixture(scope="session")
def coupled():
    """The id of DO-ILC with a two-axis condition that has no exact form."""
    return COUPLED.id


@pytest.fixture(scope="session")
def sadegh_hrcl_map():
    """HRCL on sadegh-scara over its default extent: several boundaries coincide."""
    case = load_case("sadegh-scara")
    theorem = get_theorem("hrcl")
    constants = case_constants(case, set(theorem.constants))[0]
    return region_map(case, "hrcl", constants, size=60)
