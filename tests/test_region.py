"""Region maps: hand-computed boundaries, a pixel of each colour, the checker cell by cell, JSON."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from verify import bounds as bnd
from verify.bounds.value import Value
from verify.case import load_case
from verify.check import base_values, case_constants, evaluate_case
from verify.cli import main
from verify.errors import ArgumentError
from verify.region import FAILS, HOLDS, UNDECIDED, case_at, plot_region, region_map
from verify.theorems import THEOREM_IDS, Condition, TheoremInstance, get_theorem, register
from verify.theorems import symbolic as sy


def exact_bound(name: str, value: float) -> bnd.Bound:
    return bnd.Bound(name, Value(value, value, value), {}, "given")


@pytest.fixture(scope="module")
def puma():
    return load_case("bouakrif-puma560")


@pytest.fixture(scope="module")
def doilc_constants():
    # psi = g_m / beta1 + l_m (l_d + l_g) / beta1^2 = 8: sigma^2 >= 2 psi iff sigma >= 4
    values = {"beta1": 1.0, "beta2": 2.0, "g_m": 8.0, "l_m": 0.0, "l_d": 0.0, "l_g": 0.0}
    return {k: exact_bound(k, v) for k, v in values.items()}


@pytest.fixture(scope="module")
def doilc_map(puma, doilc_constants):
    # cell centres 1, 2, ..., 50 on both axes (sigma and k_v); the case: sigma 25, K_v 27,
    # eta 4, so mu = 4/27 and kv_sigma_eta reads k_v - sigma >= 2 k_v / 27, i.e. 27 sigma <= 25 k_v
    return region_map(puma, "doilc", doilc_constants, ranges="0.5,50.5,0.5,50.5", size=50)


def test_doilc_boundaries_by_hand(doilc_map):
    r = doilc_map
    sigma = np.arange(1, 51)[None, :]
    kv = np.arange(1, 51)[:, None]
    assert r.x.floats.tolist() == list(range(1, 51)) and r.y.gain == "K_v"
    line = np.where(27 * sigma <= 25 * kv, HOLDS, FAILS)
    assert (r.conditions["kv_sigma_eta"] == line).all()
    # psi = 8 is known only as an interval (a constant), so sigma = 4 itself is undecided
    psi_line = np.where(sigma > 4, HOLDS, np.where(sigma < 4, FAILS, UNDECIDED))
    assert (r.conditions["sigma2_ge_2psi"] == np.broadcast_to(psi_line, (50, 50))).all()
    # the corner: sigma = 4 (undecided) meets 27 sigma = 25 k_v
    expected = np.where(
        (line == HOLDS) & (psi_line == HOLDS),
        HOLDS,
        np.where((line == FAILS) | (psi_line == FAILS), FAILS, UNDECIDED),
    )
    assert (r.verdict == expected).all()
    assert r.depends["kv_sigma_eta"] == ("x", "y") and r.depends["sigma2_ge_2psi"] == ("x",)
    assert r.ties == ("K_p = sigma K_v", "eta = mu K_v, mu = 4/27")


def test_doilc_pixels_of_each_colour(doilc_map):
    r = doilc_map
    assert r.verdict_at(5, 10) == "holds"
    assert r.verdict_at(5, 5) == "fails"  # 27 * 5 > 25 * 5
    assert r.verdict_at(4, 10) == "undecided"
    assert r.verdict_at(3, 10) == "fails"
    # the case's own gains sit exactly on the line (27 - 25 = 4 / 2): equality holds, exactly
    assert r.verdict_at(25, 27, "kv_sigma_eta") == "holds"
    assert r.verdict_at(26, 27, "kv_sigma_eta") == "fails"
    assert r.marks["case"] == (25.0, 27.0)


def naive(case, theorem_id, constants, x_gain, y_gain, xv, yv):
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


@pytest.mark.parametrize("ranges", ["0.5,50.5,0.5,50.5", "0,60,-5,40"])
def test_doilc_matches_the_checker_cell_by_cell(puma, doilc_constants, ranges):
    r = region_map(puma, "doilc", doilc_constants, ranges=ranges, size=7)
    for j, yv in enumerate(r.y.values):
        for i, xv in enumerate(r.x.values):
            verdicts = naive(puma, "doilc", doilc_constants, "sigma", "K_v", xv, yv)
            for cid, grid in r.conditions.items():
                assert grid[j, i] == {"holds": 1, "undecided": 0, "fails": -1}[verdicts[cid]]


def test_tuned_gains_are_marked(puma, doilc_constants):
    tuned = {"sigma": np.array(30.0), "K_v": np.array(40.0), "K_p": np.array(1200.0)}
    r = region_map(puma, "doilc", doilc_constants, ranges="0,50,0,50", size=10, tuned=tuned)
    assert r.marks == {"case": (25.0, 27.0), "tuned": (30.0, 40.0)}
    assert r.to_json()["marks"]["tuned"] == [30.0, 40.0]


def test_doilc_axes_swapped(puma, doilc_constants):
    r = region_map(
        puma, "doilc", doilc_constants, x="K_v", y="sigma", ranges="0.5,50.5,0.5,50.5", size=50
    )
    assert r.verdict_at(10, 5) == "holds" and r.verdict_at(5, 5) == "fails"


@pytest.fixture(scope="module")
def tayebi():
    case = load_case("tayebi-thm3")
    theorem = get_theorem("ailc-3")
    constants, _, _ = case_constants(case, set(theorem.constants))
    return case, constants


def test_tayebi_matches_the_checker(tayebi):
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


def test_default_range_reaches_the_switch(puma, doilc_constants):
    # sigma >= 4 switches inside [0, 2 * 25]; the map keeps the default [0, 50]
    r = region_map(puma, "doilc", doilc_constants, size=10)
    assert (r.x.lo, r.x.hi) == (0.0, 50.0)
    psi = {**doilc_constants, "g_m": exact_bound("g_m", 5000.0)}  # sigma >= 100
    r = region_map(puma, "doilc", psi, size=10)
    assert r.x.hi > 100 and (r.conditions["sigma2_ge_2psi"] == HOLDS).any()


def test_bad_arguments(puma, doilc_constants):
    # the library names its parameters (the command line maps them to flags)
    with pytest.raises(ArgumentError, match="x: 'nope' is not a gain") as caught:
        region_map(puma, "doilc", doilc_constants, x="nope")
    assert caught.value.parameter == "x"
    with pytest.raises(ArgumentError, match="ranges"):
        region_map(puma, "doilc", doilc_constants, ranges="1,0,0,1")
    with pytest.raises(ArgumentError, match="size"):
        region_map(puma, "doilc", doilc_constants, size=1)
    with pytest.raises(ArgumentError, match="y: the two axes"):
        region_map(puma, "doilc", doilc_constants, x="sigma", y="sigma")
    # a two-gain condition without an exact form (an interval constant times both axes)
    # is decided cell by cell, counted against the limit
    with pytest.raises(ArgumentError, match="max_cells"):
        region_map(puma, COUPLED.id, doilc_constants, size=60)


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


def test_coupled_condition_cell_by_cell(puma, doilc_constants):
    r = region_map(puma, COUPLED.id, doilc_constants, ranges="0.5,20.5,0,1", size=10)
    assert r.how["sigma_kv_psi"] == "checker cell by cell" and r.exact_cells >= 100
    # psi = 8 as an interval: sigma k_v = 16 itself undecided
    product = np.outer(r.y.floats, r.x.floats)
    expected = np.where(product > 16, HOLDS, np.where(product < 16, FAILS, UNDECIDED))
    assert (r.conditions["sigma_kv_psi"] == expected).all()


@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["--x", "nope"], "--x: 'nope' is not a gain"),
        (["--y", "K_P"], "--y: the two axes must be different"),
        (["--range", "1,0,0,1"], "--range: each minimum"),
        (["--range", "a,b"], "--range: expected XMIN,XMAX,YMIN,YMAX"),
    ],
)
def test_cli_bad_arguments_one_line(argv, flag, capsys):
    code = main(["region", "tayebi-thm3", "--theorem", "ailc-3", "--json", *argv])
    err = capsys.readouterr().err
    assert code == 2 and flag in err and len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_json_shape_and_figures(puma, doilc_constants, tmp_path):
    r = region_map(puma, "doilc", doilc_constants, ranges="0,60,0,60", size=12, tuned=None)
    data = json.loads(json.dumps(r.to_json()))
    assert len(data["x"]["values"]) == 12 and len(data["verdict"]) == 12
    assert {len(row) for row in data["verdict"]} == {12}
    assert set(data["conditions"]) == {c.id for c in get_theorem("doilc").all_conditions}
    assert {len(c["verdict"]) for c in data["conditions"].values()} == {12}
    assert data["assumptions"]["A1"] == "fails"
    for suffix in ("png", "svg"):
        path = tmp_path / f"map.{suffix}"
        plot_region(r, path)
        assert path.stat().st_size > 1000
    assert (tmp_path / "map.png").read_bytes()[:4] == b"\x89PNG"
    assert "kv_sigma_eta" in (tmp_path / "map.svg").read_text()


def test_cli_region(tmp_path, capsys):
    out = tmp_path / "r.svg"
    code = main(["region", "tayebi-thm3", "--theorem", "ailc-3", "--size", "5", "--out", str(out)])
    assert code == 0 and out.exists()
    assert "case gains at (10, 10): holds" in capsys.readouterr().out
    code = main(["region", "tayebi-thm3", "--theorem", "ailc-3", "--size", "4", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["x"]["gain"] == "K_P" and len(data["verdict"]) == 4
    code = main(["region", "tayebi-thm3", "--theorem", "doilc", "--json"])
    assert code == 2 and "--theorem" in capsys.readouterr().err


# -- the generic fast path against the checker, every theorem ------------------------------

_CASES = {
    "bouakrif-puma560": ("doilc",),
    "tayebi-thm1": ("ailc-1",),
    "tayebi-thm2": ("ailc-2",),
    "tayebi-thm3": ("ailc-3",),
    "tayebi-thm4": ("ailc-4",),
    "sadegh-scara": ("dccl", "dcal", "rcl", "hrcl"),
}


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
def test_doilc_random_ranges_match_the_checker(puma, doilc_constants, x0, dx, y0, dy, size):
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
