"""verify.region.decide: every way a grid is decided agrees with the checker, every theorem."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from verify.case import bundled_cases, load_case
from verify.check import base_values, case_constants
from verify.region import FAILS, HOLDS, UNDECIDED, case_at, region_map
from verify.theorems import THEOREM_IDS, TheoremInstance, get_theorem, theorem_ids


@pytest.mark.parametrize("ranges", ["0.5,50.5,0.5,50.5", "0,60,-5,40"])
def test_doilc_matches_the_checker_cell_by_cell(puma, doilc_constants, naive, ranges):
    r = region_map(puma, "doilc", doilc_constants, ranges=ranges, size=7)
    for j, yv in enumerate(r.y.values):
        for i, xv in enumerate(r.x.values):
            verdicts = naive(puma, "doilc", doilc_constants, "sigma", "K_v", xv, yv)
            for cid, grid in r.conditions.items():
                assert grid[j, i] == {"holds": 1, "undecided": 0, "fails": -1}[verdicts[cid]]


def test_tayebi_matches_the_checker(tayebi, naive):
    case, constants = tayebi
    r = region_map(case, "ailc-3", constants, ranges="-1,4,-1,4", size=5)
    assert r.depends["KD_alpha_psd"] == ("y",) and r.depends["gamma_positive"] == ()
    for j, yv in enumerate(r.y.values):
        for i, xv in enumerate(r.x.values):
            verdicts = naive(case, "ailc-3", constants, "K_P", "K_D", xv, yv)
            for cid, grid in r.conditions.items():
                assert grid[j, i] == {"holds": 1, "undecided": 0, "fails": -1}[verdicts[cid]]
    assert r.verdict_at(1, 3) == "holds"  # K_D = 3 > alpha = 1.29
    assert r.verdict_at(1, 1) == "fails"
    assert r.verdict_at(-1, 3) == "fails"


def test_coupled_condition_cell_by_cell(puma, doilc_constants, coupled):
    r = region_map(puma, coupled, doilc_constants, ranges="0.5,20.5,0,1", size=10)
    assert r.how["sigma_kv_psi"] == "checker cell by cell" and r.exact_cells >= 100
    # psi = 8 as an interval: sigma k_v = 16 itself undecided
    product = np.outer(r.y.floats, r.x.floats)
    expected = np.where(product > 16, HOLDS, np.where(product < 16, FAILS, UNDECIDED))
    assert (r.conditions["sigma_kv_psi"] == expected).all()


# -- the generic fast path against the checker, every theorem ------------------------------


def _smallest_cases() -> dict[str, tuple[str, ...]]:
    """For each registered theorem of the catalogue, the bundled case with the smallest
    model that names it (the cheapest constants), grouped by case."""
    cases = {name: load_case(name) for name in bundled_cases()}
    out: dict[str, tuple[str, ...]] = {}
    for theorem_id in theorem_ids():
        naming = [n for n, c in cases.items() if theorem_id in c.theorems]
        if naming:
            name = min(naming, key=lambda n: (cases[n].model.n, n))
            out[name] = (*out.get(name, ()), theorem_id)
    return out


_CASES = _smallest_cases()


@pytest.fixture(scope="module")
def certified():
    """Each case with constants certified at a coarse tolerance (the agreement with the
    checker does not depend on how tight they are), and its theorems."""
    out = {}
    for name, ids in _CASES.items():
        case = load_case(name)
        theorems = [get_theorem(t, base_law=case.base_law) for t in ids]
        names = set().union(*(t.constants for t in theorems))
        out[name] = (case, case_constants(case, names, tol=0.1)[0], theorems)
    return out


def test_every_theorem_is_covered():
    # every theorem of the catalogue has a bundled case, so the fast path meets it below
    assert sorted(t for ids in _CASES.values() for t in ids) == sorted(THEOREM_IDS)


@pytest.mark.parametrize(("name", "theorem_id"), [(n, t) for n, ids in _CASES.items() for t in ids])
def test_fast_path_matches_the_checker_at_sampled_cells(certified, name, theorem_id):
    case, constants, theorems = certified[name]
    theorem = next(t for t in theorems if t.id == theorem_id)
    if theorem.parameter_count is not None:
        count = theorem.parameter_count(case)  # found once, as tune's oracle does
        theorem = dataclasses.replace(theorem, parameter_count=lambda _c, m=count: m)
    r = region_map(case, theorem_id, constants, size=24)
    values = base_values(constants, case)
    rng = np.random.default_rng(7)
    cells = [(0, 0), (23, 23), (0, 23), (23, 0), *map(tuple, rng.integers(0, 24, size=(16, 2)))]
    for j, i in cells:
        point = case_at(case, theorem_id, r.x.gain, r.y.gain, r.x.values[i], r.y.values[j])
        verdicts = TheoremInstance(theorem, point, values).verdicts()
        for cid, grid in r.conditions.items():
            assert grid[j, i] == {"holds": 1, "undecided": 0, "fails": -1}[verdicts[cid]], cid
    # every condition is decided by an exact form or by the checker's arithmetic along an
    # axis: none of the nine theorems needs the checker cell by cell
    for c in theorem.all_conditions:
        assert r.how[c.id].startswith(("exact form", "checker's arithmetic")), r.how[c.id]


@settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    x0=st.integers(-20, 40),
    dx=st.integers(1, 40),
    y0=st.integers(-20, 40),
    dy=st.integers(1, 40),
    size=st.integers(2, 5),
)
def test_doilc_random_ranges_match_the_checker(puma, doilc_constants, naive, x0, dx, y0, dy, size):
    # ranges across zero reach K_v = 0 and sigma = 0, where the gap conditions divide by 0
    r = region_map(puma, "doilc", doilc_constants, ranges=(x0, x0 + dx, y0, y0 + dy), size=size)
    for j, yv in enumerate(r.y.values):
        for i, xv in enumerate(r.x.values):
            verdicts = naive(puma, "doilc", doilc_constants, "sigma", "K_v", xv, yv)
            for cid, grid in r.conditions.items():
                assert grid[j, i] == {"holds": 1, "undecided": 0, "fails": -1}[verdicts[cid]]


def test_non_diagonal_and_list_gains_match_the_checker(tayebi):
    # K_D a full matrix (no exact form: the checker's arithmetic along the axis, eigenvalues
    # point by point), K_P a list (an exact form by its entries); both axes scaled
    case, constants = tayebi
    exact = dict(case.exact_gains)
    exact["K_D"] = np.array([[sp.Integer(3), sp.Integer(1)], [sp.Integer(1), sp.Integer(2)]])
    exact["K_P"] = np.array([sp.Integer(2), sp.Rational(1, 2)], dtype=object)
    floats = {k: np.asarray(v, dtype=float) for k, v in exact.items()}
    point = dataclasses.replace(case, gains=floats, exact_gains=exact)
    r = region_map(point, "ailc-3", constants, ranges="-1,3,-1,3", size=6)
    assert r.x.scaled and r.y.scaled
    assert r.how["K_P_pd"].startswith("exact form")
    assert r.how["K_D_pd"].startswith("checker's arithmetic")
    theorem = get_theorem("ailc-3")
    values = base_values(constants, case)
    for j, yv in enumerate(r.y.values):
        for i, xv in enumerate(r.x.values):
            cell = case_at(point, "ailc-3", "K_P", "K_D", xv, yv)
            verdicts = TheoremInstance(theorem, cell, values).verdicts()
            for cid, grid in r.conditions.items():
                assert grid[j, i] == {"holds": 1, "undecided": 0, "fails": -1}[verdicts[cid]]
    # K_D = s [[3, 1], [1, 2]] has lambda_min = s (5 - sqrt 5) / 2 >= alpha = 1.29... only for s
    # large enough, and K_P = s diag(2, 1/2) is positive definite exactly for s > 0
    assert r.verdict_at(2.7, 2.7) == "holds" and r.verdict_at(-0.7, 2.7) == "fails"
