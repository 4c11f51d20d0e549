"""Tests of :mod:`verify.simulate.setup`: the reading of record of a run (issue 28)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from verify.case import load_case
from verify.cli import main
from verify.simulate.setup import make_setup

_SPLIT = {"F_v2_scale", "lambda_p_tilde", "lambda_v_lo", "lambda_v_hi"}


def _scara_23000(tmp_path: Path) -> Path:
    """The SCARA case at F_v = 23000, sigma_n = 15: HRCL's split exists under the derived
    reading of Q12 only (``check --reading derived`` holds, the printed is undecided)."""
    text = (Path(__file__).parents[2] / "cases" / "sadegh-scara.toml").read_text(encoding="utf-8")
    text = text.replace("F_v = 40\n", "F_v = 23000\n").replace("sigma_n = 10\n", "sigma_n = 15\n")
    path = tmp_path / "scara-23000.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_the_derived_reading_sets_hrcls_law_from_the_derived_split(tmp_path):
    """simulate's --reading has check's meaning: the split the HRCL law takes is the check's
    under that reading (none under the printed reading here, one under the derived)."""
    case = load_case(_scara_23000(tmp_path))
    printed = make_setup(case, "hrcl", 1, None, None, None)
    derived = make_setup(case, "hrcl", 1, None, None, None, reading="derived")
    assert not _SPLIT & set(printed.constants)
    assert _SPLIT <= set(derived.constants)
    assert derived.constants["F_v2_scale"] > 0
    assert (printed.reading, derived.reading) == ("printed", "derived")


def test_the_json_names_the_reading_the_law_took(tmp_path, capsys):
    path = str(_scara_23000(tmp_path))
    argv = ["simulate", path, "--scheme", "hrcl", "--iterations", "1", "--json", "--quiet"]
    main([*argv, "--reading", "derived"])
    assert json.loads(capsys.readouterr().out)["reading"] == "derived"


@pytest.mark.parametrize(
    ("case", "scheme", "why"),
    [
        ("tayebi-thm1", "ailc-1", "ailc-1 has one reading only"),
        ("sadegh-scara", "dccl", "the readings of dccl differ in Q12, which its conditions read"),
    ],
)
def test_a_reading_that_changes_nothing_simulated_is_refused(capsys, case, scheme, why):
    code = main(["simulate", case, "--scheme", scheme, "--reading", "derived", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert err.startswith("verify: error: <command line>: --reading: ") and why in err
