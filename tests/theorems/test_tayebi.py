"""Tayebi's adaptive ILC: gains violating the law fail, alpha's threshold, the envelope."""

from __future__ import annotations

import numpy as np
import pytest

from verify.case import case_from_data, resolve_case
from verify.check import envelope_of
from verify.cli import main
from verify.errors import InputError
from verify.model.files import read_toml
from verify.theorems.tayebi import AILC1, AILC2, AILC3, alignment_variant


def test_indefinite_gain_fails_with_its_margin(recheck_tayebi):
    r = recheck_tayebi("ailc-2", gains={"K_P": [[1, 2], [2, 1]]})
    c = next(c for c in r.conditions if c.id == "K_P_pd")
    assert c.verdict == "fails" and c.margin.known == -1 and r.verdict == "fails"


def test_non_symmetric_gain_fails(recheck_tayebi):
    r = recheck_tayebi("ailc-2", gains={"K_D": [[10, 1], [0, 10]]})
    assert r.verdicts["K_D_pd"] == "fails"


def test_tiny_positive_definite_gains_hold(recheck_tayebi):
    r = recheck_tayebi("ailc-2", gains={"K_P": 1e-300, "K_D": 1e-300, "Gamma": 1e-300})
    assert r.verdicts["K_P_pd"] == r.verdicts["Gamma_pd"] == "holds"


def test_cli_exit_code_is_one_for_a_failed_requirement(tmp_path, capsys):
    with open(resolve_case("tayebi-thm2")) as f:
        text = f.read().replace("K_P = 10", "K_P = -10")
    path = tmp_path / "neg.toml"
    path.write_text(text.replace('model = "planar2"', f'model = "{_bundled("planar2")}"'))
    assert main(["check", str(path)]) == 1
    assert "K_P_pd" in capsys.readouterr().out


def _bundled(name):
    from verify.model.files import models_dir

    return str(models_dir() / f"{name}.toml")


def test_alpha_threshold(recheck_tayebi):
    q = recheck_tayebi("ailc-3", gains={"gamma": 1}).quantities
    alpha = q["alpha"]
    below = alpha.lo * (1 - 1e-9)
    above = alpha.hi * (1 + 1e-2)
    assert recheck_tayebi("ailc-3", gains={"gamma": 1, "K_D": below}).verdicts["KD_alpha_psd"] in (
        "fails",
        "undecided",
    )
    assert (
        recheck_tayebi("ailc-3", gains={"gamma": 1, "K_D": above}).verdicts["KD_alpha_psd"]
        == "holds"
    )


@pytest.mark.parametrize("base", [AILC1, AILC2, AILC3])
def test_theorem_4_declares_alignment_over_the_base_laws_scheme(base):
    variant = alignment_variant(base)
    assert (variant.id, variant.scheme, variant.alignment) == ("ailc-4", base.scheme, "Theorem 4")
    assert base.alignment is None
    ids = [a.id for a in variant.assumptions]
    assert "alignment" in ids and "A2" not in ids
    assert variant.all_conditions == base.all_conditions


def test_requirements_are_the_conditions_of_theorems_1_and_2():
    for theorem in (AILC1, AILC2):
        assert [c.id for c in theorem.all_conditions] == ["K_P_pd", "K_D_pd", "Gamma_pd"]
    assert [c.id for c in AILC3.all_conditions][-1] == "KD_alpha_psd"


def test_trajectory_outside_the_joint_box_is_refused():
    path = resolve_case("tayebi-thm2")
    data = read_toml(path)
    data["envelope"] = {"joints": [[-4, 4], [1.5, 3]]}
    case = case_from_data(data, path)
    with pytest.raises(InputError) as err:
        envelope_of(case)
    # q_d2 = cos(2 pi t) leaves [1.5, 3] at once
    assert err.value.field == "envelope.joints" and "q_d[2](t = " in err.value.reason
    assert "joint q2" in err.value.reason
    assert np.isfinite(float(err.value.reason.split("t = ")[1].split(")")[0]))


SINGULAR = """
[model]
name = "singular"
title = "an inertia matrix singular everywhere"
source = "issue 10: a singular M"
form = "closed"

[[joints]]
name = "q1"

[[joints]]
name = "q2"

[closed_form]
M = [["2", "0"], ["0", "0"]]
C = [["0", "0"], ["0", "0"]]
G = ["sin(q1)", "0"]
"""


def test_singular_inertia_fails_p1_with_an_exact_witness(tmp_path):
    from verify.case import load_case
    from verify.check import check_case

    (tmp_path / "m.toml").write_text(SINGULAR)
    (tmp_path / "c.toml").write_text(
        '[case]\nmodel = "m.toml"\ntheorems = ["ailc-2"]\n[gains]\nK_P = 10\nK_D = 10\n'
        'Gamma = 10\n[trajectory]\nT = 1\nq_d = ["sin(t)", "0"]\n'
    )
    result = check_case(load_case(tmp_path / "c.toml")).theorems[0]
    p1 = next(a for a in result.assumptions if a.id == "P1")
    assert p1.verdict == "fails" and "exactly at q = 0" in p1.detail
    assert result.verdict == "fails"
