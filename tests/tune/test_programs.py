"""verify.tune.programs and verify.tune.translate: generated programs against written ones.

Until the programs were generated from the theorems' expressions, tune kept
a cvxpy program written by hand for DO-ILC and for the Sadegh laws.  Those
programs are restated here, in the tests only, as the reference: for each
bundled case and objective the generated program must reach the written
one's optimum.

Error analysis: both programs are LPs (the gains are written as scalars in
the bundled cases) over the same certified intervals.  Their data differ
only in the order of the outward-rounded operations (the generated program
divides by the interval of 1/beta2 where the written one multiplied by
beta2, and groups the gain-free terms of a condition in one interval sum),
a few units in the last place, below 1e-14 relative.  Clarabel solves both
to a relative gap of 1e-11 (tune's settings), so the optimal values agree
to about 1e-10 relative; the tests allow 1e-7, and the same for the gains
at the optimum (the optima are unique vertices: every objective is strictly
increasing in each gain its binding constraint bounds), except that a gain
far below the objective's scale (one at the margin, 1e-3, beside F_v = 2e4)
is only accurate to Clarabel's tolerances relative to that scale: about
1e-12 of the objective is seen, 1e-9 of it allowed.
"""

from __future__ import annotations

import dataclasses
import functools
from fractions import Fraction

import cvxpy as cp
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from verify.case import load_case
from verify.check import base_values
from verify.cli import main
from verify.errors import InputError
from verify.theorems import Condition, TheoremInstance, Value, get_theorem, register
from verify.theorems import symbolic as sy
from verify.tune import tune, tuning_constants
from verify.tune.programs import Context, formulate
from verify.tune.solve import CLARABEL, program_objective
from verify.tune.translate import Translator, Unsupported

MARGIN = 1e-3
ERRORS = (0.1, 1.0)
REL = 1e-7  # module docstring
SCALE = 1e-9  # module docstring


@functools.cache
def _setup(name: str, theorem_id: str, constants_of: str):
    case = load_case(name)
    constants = tuning_constants(case, constants_of)
    theorem = get_theorem(theorem_id)
    values = base_values(dict(constants), case)
    env = TheoremInstance(theorem, case, values).environment()
    return case, theorem, values, env


def _generated(name: str, theorem_id: str, constants_of: str, objective: str, s=None):
    """Optimal value and tuned gains of the generated program (the searched scalar at s)."""
    case, theorem, values, env = _setup(name, theorem_id, constants_of)
    m = cp.Variable(nonneg=True)
    f = formulate(Context(case, theorem, values, env, ERRORS), m)
    if s is not None:
        f.search.set(s)
    problem = cp.Problem(
        program_objective(f, objective, m), [c for _, c in f.constraints] + [m == MARGIN]
    )
    problem.solve(solver=cp.CLARABEL, **CLARABEL)
    assert problem.status == "optimal"
    return problem.value, {k: float(g.value()) for k, g in f.free.items()}


def _solve(objective, constraints) -> float:
    problem = cp.Problem(cp.Minimize(objective), constraints)
    problem.solve(solver=cp.CLARABEL, **CLARABEL)
    assert problem.status == "optimal"
    return problem.value


# -- DO-ILC -----------------------------------------------------------------------------


@pytest.mark.parametrize("objective", ["gains", "trace", "torque", "nearest"])
@pytest.mark.parametrize("sigma", [60.0, 80.0])
def test_doilc_matches_the_written_program(objective, sigma):
    case, _, values, env = _setup("bouakrif-puma560", "doilc", "doilc")
    n, mu = case.model.n, 4 / 27  # the case's eta / K_v
    # the written program: K_p = sigma K_v, eta = mu K_v; sigma^2 >= 2 psi_hi (1 + m)
    # (a feasibility test at fixed sigma), lambda_min(K_v) - sigma >= mu/2 lambda_max(K_v) + m
    two_psi = (2 * env["psi"]).hi
    assert sigma**2 >= two_psi * (1 + MARGIN)
    kv = cp.Variable()  # the case writes K_v as a scalar
    constraints = [kv - sigma >= mu / 2 * kv + MARGIN, kv >= MARGIN]
    s0, kv0 = float(case.gains["sigma"]), float(case.gains["K_v"])
    e, ed = ERRORS
    written = {
        "gains": sigma + kv + sigma * kv + mu * kv,
        "trace": sigma + n * kv + sigma * n * kv + mu * n * kv,
        "torque": values["beta2"].hi * (sigma * kv * e + kv * ed),
        "nearest": cp.abs(kv - kv0) / kv0 + abs(sigma - s0) / s0,
    }[objective]
    expected = _solve(written, constraints)
    value, gains = _generated("bouakrif-puma560", "doilc", "doilc", objective, sigma)
    assert value == pytest.approx(expected, rel=REL)
    assert gains["K_v"] == pytest.approx(float(kv.value), rel=REL)


def test_doilc_program_states_the_two_conditions_and_keeps_the_ties():
    case, theorem, values, env = _setup("bouakrif-puma560", "doilc", "doilc")
    f = formulate(Context(case, theorem, values, env, ERRORS), cp.Variable(nonneg=True))
    # kp_sigma_kv and eta_mu_kv are identities of the ties; the tied and searched gains'
    # requirements follow from K_v's and the search's domain
    assert [t for t, _ in f.constraints] == ["K_v_pd", "sigma2_ge_2psi", "kv_sigma_eta"]
    assert list(f.free) == ["K_v"] and f.search.name == "sigma"
    tuned = f.finish({"K_v": np.array(59.24649963)}, 54.85689912)
    # the ties hold exactly in the decimals the case file will hold
    sigma, kv = (Fraction(repr(float(tuned[k]))) for k in ("sigma", "K_v"))
    assert Fraction(repr(float(tuned["K_p"]))) == sigma * kv
    assert all(Fraction(repr(float(x))) == kv * Fraction(4, 27) for x in np.ravel(tuned["eta"]))


# -- Sadegh et al. ----------------------------------------------------------------------


def _threshold(env) -> tuple[float, float]:
    """sigma_n's bound and split_exists' lambda_min(F_v) threshold, as the written program
    took them: ((1 + lambda_p) b3)_hi and (beta2 (lambda_p + (4 b1 + b3)/(4 beta1)
    + Q12^2 / (lambda_p - c)))_hi."""
    q = env
    sigma_n = ((Value.exact(1) + q["lambda_p"]) * q["b3"]).hi
    a = q["lambda_p"] - q["c_split"]
    c = q["lambda_p"] + (4 * q["b1"] + q["b3"]) / (4 * q["beta1"]) + q["Q12"] ** 2 / a
    return sigma_n, (c * q["beta2"]).hi


@pytest.mark.parametrize("objective", ["gains", "nearest", "torque"])
@pytest.mark.parametrize("theorem_id", ["dccl", "dcal", "rcl", "hrcl"])
def test_sadegh_matches_the_written_program(theorem_id, objective):
    case, theorem, _, env = _setup("sadegh-scara", theorem_id, "hrcl")
    sigma_n_bound, threshold = _threshold(env)
    names = [k for k in ("F_v", "sigma_n", "Gamma", "K_L", "delta") if k in theorem.gain_names]
    g = {k: cp.Variable() for k in names}  # the case writes each as a scalar
    constraints = [g[k] >= MARGIN for k in names] + [
        g["sigma_n"] >= sigma_n_bound * (1 + MARGIN),
        g["F_v"] >= threshold * (1 + MARGIN),
    ]
    lam, fp = float(case.gains["lambda_p"]), float(case.gains["F_p"])
    e, ed = ERRORS
    rest = sum(g[k] for k in names if k not in ("F_v", "sigma_n"))
    written = {
        "gains": sum(g.values()),
        "nearest": sum(cp.abs(g[k] - float(case.gains[k])) / float(case.gains[k]) for k in g),
        "torque": g["F_v"] * (ed + lam * e) + fp * e + g["sigma_n"] * e**2 * (ed + lam * e) + rest,
    }[objective]
    expected = _solve(written, constraints)
    value, gains = _generated("sadegh-scara", theorem_id, "hrcl", objective)
    assert value == pytest.approx(expected, rel=REL)
    for k in names:
        # a gain at the margin, far below the objective's scale, is accurate to the solver's
        # tolerance relative to that scale (module docstring)
        scale = SCALE * max(1.0, abs(expected))
        assert gains[k] == pytest.approx(float(g[k].value), rel=REL, abs=scale)


def test_sadegh_keeps_the_held_gains_and_leaves_numeric_conditions_to_the_checker():
    case, theorem, values, env = _setup("sadegh-scara", "hrcl", "hrcl")
    f = formulate(Context(case, theorem, values, env, ERRORS), cp.Variable(nonneg=True))
    assert list(f.free) == ["F_v", "sigma_n", "K_L", "delta"]
    assert f.oracle == ("F_v1_positive", "lambda_v_positive")
    assert "F_p, lambda_p, dt kept from the case" in f.notes
    # decided at the case's values, holding: not constraints
    assert not {"split_a_positive", "T_multiple_of_dt", "lambda_p_positive"} & {
        t for t, _ in f.constraints
    }


# -- refused: a condition with no convex statement --------------------------------------

K_D = sy.matrix("K_D")
REFUSED = {
    # lambda_max of a diagonal K_D is convex (max of its entries): lambda_max(K_D) >= 1/2 is
    # not a convex constraint (for a scalar K_D = k I it would be linear, and is tuned)
    "ailc-1-lmax-below": (sy.lambda_max(K_D), "not DCP"),
    # no cvxpy form for a sine
    "ailc-1-sine": (sp.sin(sy.lambda_min(K_D)), "no cvxpy form"),
}
for _id, (_lhs, _) in REFUSED.items():
    register(
        dataclasses.replace(
            get_theorem("ailc-1"),
            id=_id,
            conditions=(
                Condition("KD_refused", r"\text{invented}", "test", _lhs, sp.Rational(1, 2)),
            ),
        ),
        replace=True,
    )


@pytest.mark.parametrize("theorem_id", sorted(REFUSED))
def test_a_condition_without_a_convex_statement_is_not_supported(theorem_id, tmp_path, capsys):
    text = load_case("tayebi-thm1").path.read_text(encoding="utf-8")
    path = tmp_path / f"{theorem_id}.toml"
    text = text.replace('theorems = ["ailc-1"]', f'theorems = ["{theorem_id}"]')
    path.write_text(text.replace("K_D = 10\n", "K_D = [10, 10]\n"))
    case = load_case(path)
    reason = REFUSED[theorem_id][1]
    constants = tuning_constants(case, theorem_id)
    with pytest.raises(InputError, match=f"not supported for this theorem.*KD_refused.*{reason}"):
        tune(case, theorem_id, constants=constants)
    out = str(tmp_path / "never.toml")
    assert main(["tune", str(path), "--theorem", theorem_id, "--out", out]) == 2
    err = capsys.readouterr().err.splitlines()
    assert "not supported for this theorem" in err[-1] and reason in err[-1]
    assert not (tmp_path / "never.toml").exists()


# -- the translator's outward ends --------------------------------------------------------

finite = st.floats(-1e3, 1e3, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(finite, finite, finite, finite, finite, st.floats(0, 1))
def test_constants_enter_at_their_unfavourable_ends(a, b, d, e, x, t):
    """lo <= c x + k <= hi for every c in [a, b], k in [d, e]: the corners bound it."""
    c_lo, c_hi = min(a, b), max(a, b)
    k_lo, k_hi = min(d, e), max(d, e)
    var = cp.Variable(name="x")
    env = {"c": Value(c_lo, c_hi, c_lo), "k": Value(k_lo, k_hi, k_lo)}
    tr = Translator(env, {"x": var}, {})
    with sp.evaluate(False):
        expr = sy.scalar("c") * sy.scalar("x") + sy.scalar("k")
    try:
        bounds = tr.scalar(expr)
    except Unsupported:
        pytest.fail("an affine expression is always translated")
    var.value = x
    c = c_lo + t * (c_hi - c_lo)
    for k in (k_lo, k_hi):
        value = c * x + k
        slack = 1e-12 * (abs(c * x) + abs(k) + 1)  # the float products of the corners
        assert bounds.lo.value <= value + slack and value - slack <= bounds.hi.value
    # the ends are attained: at a corner of c and k
    corners = [cc * x + kk for cc in (c_lo, c_hi) for kk in (k_lo, k_hi)]
    assert bounds.lo.value == pytest.approx(min(corners), abs=1e-9)
    assert bounds.hi.value == pytest.approx(max(corners), abs=1e-9)


def test_a_fixed_condition_that_fails_blocks_the_program():
    """T = N dt reads only dt, which the program keeps: decided by the checker, it makes the
    program infeasible with its reason rather than being stated or dropped."""
    case, theorem, values, _ = _setup("sadegh-scara", "hrcl", "hrcl")
    odd = case.with_gains({**case.gains, "dt": np.array(0.007)})
    env = TheoremInstance(theorem, odd, values).environment()
    f = formulate(Context(odd, theorem, values, env, ERRORS), cp.Variable(nonneg=True))
    assert list(f.impossible) == ["T_multiple_of_dt"]
    assert "is fails with the case's values" not in f.impossible["T_multiple_of_dt"]
    assert "reads no gain the program moves" in f.impossible["T_multiple_of_dt"]
