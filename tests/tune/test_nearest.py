"""The default objective: the nearest certified gains to the case's, and writing them safely."""

from __future__ import annotations

import math
import stat
import tomllib

import numpy as np
import pytest

from verify.case import case_from_data, load_case
from verify.check import check_case
from verify.cli import main
from verify.errors import InputError
from verify.tune import TuningOptions, tune, tuning_constants, write_case
from verify.tune.tomltext import replace_table

MARGIN = 1e-3


def variant(tmp_path, name: str, tables: dict[str, dict]):
    """A bundled case with some tables replaced, written next to nothing else and loaded."""
    text = load_case(name).path.read_text(encoding="utf-8")
    for table, values in tables.items():
        text = replace_table(text, table, values)
    path = tmp_path / f"{name}-variant.toml"
    path.write_text(text, encoding="utf-8")
    return case_from_data(tomllib.loads(text), path)


def test_tayebi_one_gain_not_pd_moves_only_that_entry(tmp_path):
    # K_P = diag(10, -2) is not positive definite; the nearest diagonal K_P with
    # lambda_min >= margin changes the second entry alone, to the margin
    case = variant(tmp_path, "tayebi-thm1", {"gains": {"K_P": [10, -2], "K_D": 10, "Gamma": 10}})
    assert not check_case(case).holds
    result = tune(
        case, "ailc-1", TuningOptions(margin=MARGIN), constants=tuning_constants(case, "ailc-1")
    )
    assert result.objective == "nearest" and result.verified, result.summary()
    assert result.gains["K_P"].tolist() == pytest.approx([10, MARGIN], rel=1e-6)
    assert result.gains["K_P"][1] >= MARGIN
    assert float(result.gains["K_D"]) == 10 and float(result.gains["Gamma"]) == 10
    # the distance is the relative change of that entry: (0.001 + 2) / 2
    assert result.objective_value == pytest.approx((MARGIN + 2) / 2, rel=1e-6)


def test_gains_that_already_hold_come_back_unchanged():
    case = load_case("tayebi-thm3")
    result = tune(case, "ailc-3", constants=tuning_constants(case, "ailc-3"))
    assert result.verified
    assert {k: float(v) for k, v in result.gains.items()} == {"K_P": 10, "K_D": 10, "gamma": 10}


def test_doilc_only_sigma_rises(tmp_path):
    # without friction (A1 holds) sigma^2 >= 2 psi needs sigma ~ 17; sigma = 5 is short of it,
    # while K_v = 27 leaves k_v - sigma >= mu k_v / 2 (mu = 4/27) room up to sigma = 25: the
    # nearest gains raise sigma to sqrt(2 psi (1 + m)) alone, K_p = sigma K_v following it
    gains = {"sigma": 5, "K_v": 27, "K_p": 135, "eta": [4, 4, 4]}
    case = variant(tmp_path, "bouakrif-puma560", {"gains": gains, "disturbance": {"kind": "none"}})
    constants = tuning_constants(case, "doilc")
    b1 = constants["beta1"].lower
    up = {k: constants[k].upper for k in ("g_m", "l_m", "l_d", "l_g")}
    psi = up["g_m"] / b1 + up["l_m"] * (up["l_d"] + up["l_g"]) / b1**2
    sigma_star = math.sqrt(2 * psi * (1 + MARGIN))
    assert 5 < sigma_star < 25 - 2
    result = tune(case, "doilc", TuningOptions(margin=MARGIN), constants=constants)
    assert result.verified, result.summary()
    sigma = float(result.gains["sigma"])
    assert sigma_star <= sigma <= sigma_star * (1 + 1e-5)
    assert float(result.gains["K_v"]) == 27
    assert float(result.gains["K_p"]) == pytest.approx(27 * sigma, rel=1e-12)
    assert np.asarray(result.gains["eta"], dtype=float).tolist() == [4.0] * 3
    assert result.objective_value == pytest.approx(sigma_star / 5 - 1, rel=1e-4)
    # the written file states K_p = sigma K_v exactly: the re-check of the file agrees
    written = write_case(result, tmp_path / "tuned.toml")
    assert check_case(load_case(written)).holds


def test_write_case_never_overwrites_without_force(tmp_path):
    case = load_case("tayebi-thm3")
    result = tune(case, "ailc-3", constants=tuning_constants(case, "ailc-3"))
    target = tmp_path / "t.toml"
    target.write_text("mine", encoding="utf-8")
    with pytest.raises(InputError, match="exists; --force to overwrite it"):
        write_case(result, target)
    assert target.read_text(encoding="utf-8") == "mine"
    assert [p.name for p in tmp_path.iterdir()] == ["t.toml"]
    write_case(result, target, force=True)
    assert target.read_text(encoding="utf-8") == result.text
    fresh = write_case(result, tmp_path / "u.toml")
    for path in (target, fresh):
        assert stat.S_IMODE(path.stat().st_mode) == 0o644


def test_cli_tune_refuses_an_existing_out(tmp_path, capsys):
    out = tmp_path / "tuned.toml"
    out.write_text("mine", encoding="utf-8")
    args = ["tune", "tayebi-thm3", "--theorem", "ailc-3", "--out", str(out)]
    assert main(args) == 2
    assert "--force" in capsys.readouterr().err and out.read_text(encoding="utf-8") == "mine"
    assert main([*args, "--force"]) == 0
    assert "nearest" in capsys.readouterr().out and out.read_text(encoding="utf-8") != "mine"
