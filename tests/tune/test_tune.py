"""verify.tune: gains found by convex programs, certified by the re-check."""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import tomllib

import numpy as np
import pytest

from verify.case import case_from_data, load_case
from verify.check import check_case
from verify.cli import main
from verify.errors import ArgumentError, InputError
from verify.model.paths import models_dir
from verify.theorems import Value, get_theorem
from verify.tune import TuningOptions, optimise, tune, tuning_constants, write_case
from verify.tune.tomltext import format_value, replace_table

MARGIN = 1e-3
SADEGH_TOL = 1e-3


@functools.cache
def _constants(name: str, theorem_id: str, tol: float = 1e-3):
    return tuning_constants(load_case(name), theorem_id, tol=tol)


def _variant(tmp_path, name: str, table: str, values: dict):
    """A bundled case with one table replaced, written to tmp_path and loaded."""
    original = load_case(name)
    text = replace_table(original.path.read_text(encoding="utf-8"), table, values)
    path = tmp_path / f"{name}-{table}.toml"
    path.write_text(text, encoding="utf-8")
    return load_case(path)


@pytest.fixture(scope="module")
def no_friction(tmp_path_factory):
    """Bouakrif's PUMA case without friction: d = 0, so A1 holds and l_d = 0."""
    return _variant(
        tmp_path_factory.mktemp("doilc"), "bouakrif-puma560", "disturbance", {"kind": "none"}
    )


@pytest.fixture(scope="module")
def no_friction_constants(no_friction):
    return tuning_constants(no_friction, "doilc")


@pytest.fixture(scope="module")
def doilc_tuned(no_friction, no_friction_constants):
    return tune(
        no_friction, "doilc", TuningOptions(objective="gains"), constants=no_friction_constants
    )


@pytest.fixture(scope="module")
def sadegh(shared_cache):
    """The SCARA case tuned for each of its theorems, on one set of constants.

    The tuned gains' rechecks certify the model's constants again; the shared cache
    certifies them once (a hit is the cold result byte for byte).
    """
    case = load_case("sadegh-scara")
    with shared_cache():
        constants = tuning_constants(case, "hrcl", tol=SADEGH_TOL)  # a superset of the others'
        options = TuningOptions(tol=SADEGH_TOL)
        tuned = {t: tune(case, t, options, constants=constants) for t in case.theorems}
    return case, constants, tuned


def _psi(constants) -> float:
    """psi at the unfavourable ends, by hand: upper ends, and beta1's lower end."""
    b1 = constants["beta1"].lower
    up = {k: constants[k].upper for k in ("g_m", "l_m", "l_d", "l_g")}
    return up["g_m"] / b1 + up["l_m"] * (up["l_d"] + up["l_g"]) / b1**2


# -- every theorem: a tuned case the checker certifies ------------------------------------


@pytest.mark.parametrize("name", ["tayebi-thm1", "tayebi-thm2", "tayebi-thm3", "tayebi-thm4"])
def test_tayebi_cases_verified(name, tmp_path):
    case = load_case(name)
    theorem = case.theorems[0]
    result = tune(case, theorem, constants=_constants(name, theorem))
    assert result.status == "optimal" and result.verified
    assert all(c.verdict == "holds" for c in result.conditions)
    written = write_case(result, tmp_path / f"{name}-tuned.toml")
    assert check_case(load_case(written)).holds
    assert json.loads(json.dumps(result.to_json()))["verified"] is True


def test_doilc_variant_verified(doilc_tuned):
    assert doilc_tuned.verified, doilc_tuned.summary()
    assert not doilc_tuned.failing_assumptions


def test_doilc_gains_tune_to_multiples_of_the_identity(tmp_path, no_friction_constants):
    # (13) takes K_v = k_v I: tuned as one scalar (a diagonal nearest to [27, 30, 27] would
    # keep its 30), written back in the case's list form
    case = _variant(tmp_path, "bouakrif-puma560", "disturbance", {"kind": "none"})
    gains = {"K_v": np.array([27.0, 30.0, 27.0]), "K_p": np.array([675.0, 750.0, 675.0])}
    case = case.with_gains({**case.gains, **gains})
    result = tune(case, "doilc", constants=no_friction_constants)
    assert result.verified, result.summary()
    for name in ("K_v", "K_p"):
        assert result.gains[name].shape == (3,) and len(set(result.gains[name])) == 1


def test_dccl_with_nominal_parameters_is_not_verified(sadegh):
    """The DCCL law at the nominal values of the payload intervals: w_d != 0, whatever the gains."""
    _, _, results = sadegh
    result = results["dccl"]
    assert result.status == "optimal" and not result.verified
    assert [a for a, *_ in result.failing_assumptions] == ["w_d_zero"]
    assert all(c.verdict == "holds" for c in result.conditions)


@pytest.mark.parametrize("theorem", ["dcal", "rcl", "hrcl"])
def test_sadegh_theorems_verified(sadegh, theorem):
    case, _, results = sadegh
    result = results[theorem]
    assert result.verified, result.summary()
    # lambda_p, F_p (and dt) stay as the case writes them
    for kept in ("lambda_p", "F_p", "dt"):
        assert np.array_equal(result.gains[kept], case.gains[kept])


def test_failing_assumption_is_reported_not_tuned_away():
    case = load_case("bouakrif-puma560")
    result = tune(case, "doilc", constants=_constants("bouakrif-puma560", "doilc"))
    # the gains meet both conditions, but A1 (repetitive d) fails with friction
    assert result.status == "optimal" and not result.verified
    theorem = get_theorem("doilc")
    assert [c.verdict for c in result.conditions] == ["holds"] * len(theorem.all_conditions)
    assert [a for a, *_ in result.failing_assumptions] == ["A1"]
    assert "assumption A1 fails (no gains can mend it)" in result.summary()
    undecided = dataclasses.replace(result, failing_assumptions=(("A1", "undecided", "why"),))
    assert "A1 fails" not in undecided.summary() and "A1 does not hold" not in undecided.summary()
    assert "assumption A1 is undecided (it does not depend on the gains" in undecided.summary()
    # an undecided assumption is not known to fail, and no budget is promised to decide it
    assert "so tuning cannot decide it; it is not known to fail): why" in undecided.summary()
    assert "--budget" not in undecided.summary() and "must decide" not in undecided.summary()
    with pytest.raises(ValueError, match="refusing"):
        write_case(result, "/nonexistent/never-written.toml")


# -- optima known by hand ------------------------------------------------------------------


def test_ailc3_smallest_gains_by_hand():
    constants = _constants("tayebi-thm3", "ailc-3")
    options = TuningOptions(objective="gains", margin=MARGIN)
    result = tune(load_case("tayebi-thm3"), "ailc-3", options, constants=constants)
    alpha = constants["k_c"].upper * constants["sup_qd"].upper
    assert float(result.gains["K_D"]) == pytest.approx(alpha + MARGIN, rel=1e-5)
    assert float(result.gains["K_D"]) >= alpha + MARGIN * (1 - 1e-6)
    assert float(result.gains["K_P"]) == pytest.approx(MARGIN, rel=1e-5)
    assert float(result.gains["gamma"]) == pytest.approx(MARGIN, rel=1e-5)


def test_doilc_sigma_by_hand(doilc_tuned, no_friction, no_friction_constants):
    psi = _psi(no_friction_constants)
    assert no_friction_constants["l_d"].upper == 0
    sigma_star = math.sqrt(2 * psi * (1 + MARGIN))
    sigma = float(doilc_tuned.gains["sigma"])
    assert sigma == pytest.approx(sigma_star, rel=1e-5) and sigma >= sigma_star
    # K_v smallest with K_v - sigma >= mu K_v / 2 + margin, mu kept at the case's 4/27
    mu = 4 / 27
    kv = float(doilc_tuned.gains["K_v"])
    assert kv == pytest.approx((sigma + MARGIN) / (1 - mu / 2), rel=1e-5)
    assert float(doilc_tuned.gains["K_p"]) == sigma * kv
    assert doilc_tuned.gains["eta"] / kv == pytest.approx(mu * np.ones(3), rel=1e-12)


def test_doilc_largest_margin_by_hand(no_friction, no_friction_constants):
    """With only K_v capped the margin m meets sigma^2 = 2 psi (1 + m) = 2 psi (1 + C' - sigma)."""
    cap, mu = 40.0, 4 / 27
    options = TuningOptions(objective="margin", caps={"K_v": cap})
    result = tune(no_friction, "doilc", options, constants=no_friction_constants)
    assert result.verified, result.summary()
    psi, c = _psi(no_friction_constants), cap * (1 - mu / 2)
    # sigma^2 / (2 psi) + sigma - (1 + c) = 0
    sigma = (-1 + math.sqrt(1 + 4 * (1 + c) / (2 * psi))) / (2 / (2 * psi))
    assert result.objective_value == pytest.approx(c - sigma, rel=1e-5)
    assert float(result.gains["sigma"]) == pytest.approx(sigma, rel=1e-5)
    assert float(result.gains["K_v"]) <= cap * (1 + 1e-6)


# -- infeasible: the conflicting conditions are named ------------------------------------


def test_caps_too_tight_name_the_conflict():
    case = load_case("tayebi-thm3")
    result = tune(
        case,
        "ailc-3",
        TuningOptions(caps={"K_D": 1.0}),
        constants=_constants("tayebi-thm3", "ailc-3"),
    )
    assert result.status == "infeasible" and not result.verified
    assert set(result.conflicts) == {"KD_alpha_psd", "cap:K_D"}
    assert result.recheck is None and result.text is None
    assert "KD_alpha_psd" in result.summary()


def test_doilc_sigma_cap_conflict(no_friction, no_friction_constants):
    psi = _psi(no_friction_constants)
    result = tune(
        no_friction,
        "doilc",
        TuningOptions(caps={"sigma": math.sqrt(2 * psi) * 0.9}),
        constants=no_friction_constants,
    )
    assert result.status == "infeasible"
    assert set(result.conflicts) == {"sigma2_ge_2psi", "cap:sigma"}


def test_a_condition_on_an_unbounded_quantity_is_undecided_not_conflicting(
    no_friction, no_friction_constants
):
    """beta1's bracket reaching 0 leaves psi = [-inf, inf]: sigma2_ge_2psi cannot be stated,
    which is no conflict (tune said "infeasible; conflicting conditions: sigma2_ge_2psi" on
    the UR5, issue 28); the note names psi, beta1's bracket and what would bound psi."""
    beta1 = no_friction_constants["beta1"]
    wide = dataclasses.replace(beta1, value=Value(-1.0, beta1.upper, beta1.estimate))
    result = tune(no_friction, "doilc", constants={**no_friction_constants, "beta1": wide})
    assert result.status == "undecided" and not result.verified
    assert result.conflicts == ()
    text = result.summary()
    assert "conflicting" not in text.replace("not conflicting", "")
    assert "sigma2_ge_2psi is undecided, not conflicting: psi = [-inf, inf]" in text
    assert f"bracket of beta1 = [-1, {beta1.upper:.6g}]" in text


def test_unknown_cap_and_bad_arguments():
    """The library names the parameter (ArgumentError), the command line the flag."""
    case, constants = load_case("tayebi-thm1"), _constants("tayebi-thm1", "ailc-1")
    for kwargs, parameter in (
        ({"caps": {"K_X": 3}}, "caps"),
        ({"objective": "margin"}, "caps"),
        ({"objective": "fastest"}, "objective"),
        ({"margin": 0}, "margin"),
        ({"free_lambda_p": True}, "free_lambda_p"),
    ):
        with pytest.raises(ArgumentError) as caught:
            tune(case, "ailc-1", TuningOptions(**kwargs), constants=constants)
        assert caught.value.parameter == parameter


@pytest.mark.parametrize(
    "args, flag",
    [(["--objective", "fastest"], "--objective"), (["--cap", "K_X=3"], "--cap")],
)
def test_cli_names_the_flag(args, flag, tmp_path, capsys):
    out = str(tmp_path / "never.toml")
    assert main(["tune", "tayebi-thm1", "--theorem", "ailc-1", "--out", out, *args]) == 2
    err = capsys.readouterr().err.splitlines()
    # the progress lines of the constants, then the one error line
    assert err[-1].startswith(f"verify: error: <command line>: {flag}: ")
    assert not any("Traceback" in line for line in err)


# -- objectives ---------------------------------------------------------------------------


def test_objectives_change_the_result():
    case, constants = load_case("tayebi-thm3"), _constants("tayebi-thm3", "ailc-3")
    alpha = constants["k_c"].upper * constants["sup_qd"].upper
    small = tune(case, "ailc-3", TuningOptions(objective="gains"), constants=constants)
    caps = {"K_P": 5.0, "K_D": 5.0, "gamma": 5.0}
    wide = tune(case, "ailc-3", TuningOptions(objective="margin", caps=caps), constants=constants)
    assert wide.verified
    # the largest margin is what K_D - alpha leaves under its cap; the others sit on it
    assert wide.objective_value == pytest.approx(5.0 - alpha, rel=1e-6)
    assert float(wide.gains["K_D"]) == pytest.approx(5.0, rel=1e-6)
    assert float(wide.gains["K_P"]) == pytest.approx(5.0 - alpha, rel=1e-5)
    assert min(c.margin for c in wide.conditions) > 100 * min(c.margin for c in small.conditions)
    torque = tune(
        case, "ailc-3", TuningOptions(objective="torque", errors=(0.2, 2.0)), constants=constants
    )
    # torque bound 0.2 K_P + 2 K_D, with gamma minimised beside it
    # (at the gains written, rounded to 6 digits)
    expected = 0.2 * MARGIN + 2 * (alpha + MARGIN) + MARGIN
    assert torque.objective_value == pytest.approx(expected, rel=1e-5)
    assert any("|e| <= 0.2" in n for n in torque.notes)


def test_torque_weighs_full_matrices_differently_from_trace(tmp_path):
    """A full K_P: 'trace' and 'gains' minimise different functions of the same LMI."""
    rows = [[2.0, 0.5], [0.5, 2.0]]
    case = _variant(tmp_path, "tayebi-thm1", "gains", {"K_P": rows, "K_D": 10, "Gamma": 10})
    constants = tuning_constants(case, "ailc-1")
    for objective in ("gains", "trace", "torque"):
        result = tune(case, "ailc-1", TuningOptions(objective=objective), constants=constants)
        assert result.verified
        assert result.gains["K_P"].shape == (2, 2)
        assert np.linalg.eigvalsh(result.gains["K_P"])[0] >= MARGIN * (1 - 1e-6)
    result = tune(
        case,
        "ailc-1",
        TuningOptions(objective="margin", caps={"K_P": 3, "K_D": 2, "Gamma": 4}),
        constants=constants,
    )
    assert result.objective_value == pytest.approx(2.0, rel=1e-6)


def test_loose_constants_still_tune_to_certified_gains(sadegh):
    """Constants only 1e-2 tight: the checker decides the existence of a split on the same
    intervals the program's constraints are written on, so the oracle agrees with it (a split
    chosen at the estimates used to leave this undecided)."""
    case, constants, _ = sadegh
    sol = optimise(case, "dcal", constants, TuningOptions(objective="gains", tol=1e-2))
    assert sol.status == "optimal" and sol.found and not sol.conflicts


def test_lambda_p_search_beats_the_kept_lambda_p(sadegh):
    case, constants, results = sadegh
    kept = results["dccl"]
    searched = TuningOptions(tol=SADEGH_TOL, free_lambda_p=True)
    free = optimise(case, "dccl", constants, searched)
    assert free.found and "lambda_p" in free.tuned
    assert free.objective_value < kept.objective_value
    assert float(free.gains["F_v"]) < float(kept.gains["F_v"])
    torque = optimise(case, "dccl", constants, dataclasses.replace(searched, objective="torque"))
    # the torque bound weighs lambda_p through e_v = edot + lambda_p e: another optimum
    assert float(torque.gains["lambda_p"]) != float(free.gains["lambda_p"])
    with pytest.raises(ArgumentError, match="lambda"):
        optimise(load_case("tayebi-thm1"), "ailc-1", {}, TuningOptions(free_lambda_p=True))


# -- the case file ------------------------------------------------------------------------


def test_case_text_keeps_everything_but_gains(doilc_tuned, no_friction):
    original = tomllib.loads(no_friction.path.read_text(encoding="utf-8"))
    tuned = tomllib.loads(doilc_tuned.text)
    assert {k: v for k, v in tuned.items() if k != "gains"} == {
        k: v for k, v in original.items() if k != "gains"
    }
    assert set(tuned["gains"]) == set(original["gains"])
    # the text outside [gains] is the original's, byte for byte
    head = no_friction.path.read_text(encoding="utf-8").split("[gains]")[0]
    assert doilc_tuned.text.startswith(head)


def test_writer_round_trips_value_kinds():
    values = {
        "s": 'a "quoted"\tline',
        "i": 3,
        "f": 0.1,
        "neg": -2.5e-7,
        "v": [1, 2.5, 3],
        "rows": [[1.0, 0.5], [0.5, 1.0]],
        "t": {"a": 1, "b": [1, 2]},
        "b": True,
    }
    text = "[gains]\n" + "".join(f"{k} = {format_value(v)}\n" for k, v in values.items())
    assert tomllib.loads(text)["gains"] == values


def test_replace_table_skips_matrix_rows():
    text = (
        '[case]\nname = "x"\n\n[gains]\nK = [\n    [1, 0],\n    [0, 1],\n]\n\n[trajectory]\nT = 1\n'
    )
    new = replace_table(text, "gains", {"K": np.eye(2) * 3})
    data = tomllib.loads(new)
    assert data["gains"] == {"K": [[3, 0], [0, 3]]} and data["trajectory"] == {"T": 1}


def test_write_case_is_atomic_and_refuses_unverified(tmp_path):
    case = load_case("tayebi-thm3")
    constants = _constants("tayebi-thm3", "ailc-3")
    bad = tune(case, "ailc-3", TuningOptions(caps={"K_D": 1.0}), constants=constants)
    target = tmp_path / "t.toml"
    with pytest.raises(ValueError, match="refusing"):
        write_case(bad, target)
    assert not target.exists()
    good = tune(case, "ailc-3", constants=constants)
    write_case(good, target)
    assert target.read_text(encoding="utf-8") == good.text
    assert target.stat().st_mode & 0o777 == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["t.toml"]


def test_write_case_keeps_a_relative_model_path_resolvable(tmp_path):
    """A case naming its model by a relative path may only be written beside the original."""
    original = load_case("tayebi-thm1")
    folder = tmp_path / "cases"
    folder.mkdir()
    model = models_dir() / "planar2.toml"
    (folder / "planar2.toml").write_text(model.read_text(encoding="utf-8"), encoding="utf-8")
    meta = tomllib.loads(original.path.read_text(encoding="utf-8"))["case"] | {
        "model": "planar2.toml"
    }
    text = replace_table(original.path.read_text(encoding="utf-8"), "case", meta)
    path = folder / "relative.toml"
    path.write_text(text, encoding="utf-8")
    case = case_from_data(tomllib.loads(text), path)
    result = tune(case, "ailc-1", constants=tuning_constants(case, "ailc-1"))
    assert result.verified
    elsewhere = tmp_path / "other"
    elsewhere.mkdir()
    with pytest.raises(InputError, match="relative path"):
        write_case(result, elsewhere / "tuned.toml")
    assert not (elsewhere / "tuned.toml").exists()
    assert check_case(load_case(write_case(result, folder / "tuned.toml"))).holds


def test_tune_meets_the_reading_of_record(tmp_path, shared_cache):
    """sadegh-scara at F_v = 23 000, sigma_n = 15: the derived Q12 certifies the case's gains,
    the printed one (of record) does not, so tune moves F_v only under the printed reading."""
    gains = {"F_v": 23000, "F_p": 20, "sigma_n": 15, "lambda_p": 2, "K_L": 40, "Gamma": 1}
    case = _variant(tmp_path, "sadegh-scara", "gains", gains | {"dt": 0.01, "delta": 0.1})
    with shared_cache():  # the two rechecks read the constants the first certifies
        constants = tuning_constants(case, "dcal")
        printed = tune(case, "dcal", constants=constants)
        derived = tune(case, "dcal", TuningOptions(reading="derived"), constants=constants)
    assert printed.verified and derived.verified
    assert float(derived.gains["F_v"]) == 23000 < float(printed.gains["F_v"])
    (of_printed,) = printed.recheck.theorems
    (of_derived,) = derived.recheck.theorems
    assert of_printed.theorem.read_as == "printed" and of_printed.readings == {}
    assert of_derived.theorem.read_as == "derived"
    assert of_derived.readings == {"derived": "holds", "printed": "undecided"}
    assert "reading of record: derived (--reading derived) (holds)" in derived.summary()
    assert "--reading derived" in derived.text and "--reading" not in printed.text
