"""Case files: the bundled cases load, and bad ones are rejected with file, field and reason."""

from __future__ import annotations

import contextlib
import tomllib

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from verify.case import bundled_cases, case_from_data, load_case
from verify.check import validate_case
from verify.cli import main
from verify.errors import InputError
from verify.model.paths import cases_dir

CASE = """
[case]
name = "small"
model = "planar2"
theorems = ["ailc-2"]

[gains]
K_P = 10
K_D = [10, 12]
Gamma = [[10, 0], [0, 10]]

[trajectory]
T = 1
q_d = ["sin(2*pi*t)", "cos(2*pi*t)"]

[disturbance]
kind = "tayebi"
"""


def write(tmp_path, text):
    path = tmp_path / "case.toml"
    path.write_text(text)
    return path


def test_every_case_file_of_the_cases_folder_is_bundled():
    assert set(bundled_cases()) == {path.stem for path in cases_dir().glob("*.toml")}
    assert bundled_cases(), "no bundled case"


@pytest.mark.parametrize("name", sorted(bundled_cases()))
def test_bundled_cases_load_and_validate(name):
    case = load_case(name)
    assert validate_case(case)
    assert case.sha256 and len(case.sha256) == 64


@pytest.mark.parametrize("law", ["sgn", "remark7-vector", "remark7-elementwise"])
def test_the_sign_law_is_read_from_the_simulation_table(tmp_path, law):
    path = write(tmp_path, CASE + f'\n[simulation]\nsign = "{law}"\n')
    assert load_case(path).simulation["sign"] == law


def test_trajectory_derivatives_are_symbolic():
    case = load_case("bouakrif-puma560")
    t = case.trajectory.t
    assert (
        sp.simplify(case.trajectory.qd[1] - sp.Rational(2, 5) * sp.pi * sp.cos(2 * sp.pi * t)) == 0
    )
    values = case.trajectory.evaluate(np.array([0.0, 0.25]), 1)
    assert values.shape == (2, 3)
    assert values[0, 0] == pytest.approx(np.pi**2)


def test_gain_shapes(tmp_path):
    case = load_case(write(tmp_path, CASE))
    assert np.array_equal(case.gain("K_P", 2, theorem="x"), 10 * np.eye(2))
    assert np.array_equal(case.gain("K_D", 2, theorem="x"), np.diag([10.0, 12.0]))


BAD = [
    (CASE.replace("K_D = [10, 12]", "K_D = [10, 12, 13]"), "gains.K_D", "diagonal entries"),
    (CASE.replace("K_P = 10", "K_P = nan"), "gains.K_P", "not finite"),
    (CASE.replace("[[10, 0], [0, 10]]", "[[1, 2], [2]]"), "gains.Gamma", "square"),
    (
        CASE.replace('theorems = ["ailc-2"]', 'theorems = ["ailc-9"]'),
        "case.theorems",
        "unknown theorem",
    ),
    (CASE.replace("K_P = 10\n", ""), "gains.K_P", "missing"),
    (CASE.replace('"sin(2*pi*t)"', '"sin(2*pi*s)"'), "trajectory.q_d[1]", "undeclared name 's'"),
    (CASE.replace("T = 1", "T = 0"), "trajectory.T", "positive"),
    (CASE.replace("T = 1", "T = -2.5"), "trajectory.T", "positive"),
    (CASE.replace('"cos(2*pi*t)"]', '"cos(2*pi*t)", "t"]'), "trajectory.q_d", "2 expressions"),
    (CASE.replace('model = "planar2"', 'model = "nope"'), "case.model", "unknown model"),
    (CASE.replace('kind = "tayebi"', 'kind = "gremlins"'), "disturbance.kind", "expected"),
    (CASE + "\n[envelope]\nvelocity = [[1, -1], [0, 1]]\n", "envelope.velocity[1]", "empty"),
    (CASE + "\n[bogus]\n", "bogus", "unknown table"),
    (CASE.replace('"sin(2*pi*t)"', "\"__import__('os')\""), "trajectory.q_d[1]", "not allowed"),
    # which theorems run over a base law, and over which, is the registry's to say
    (
        CASE.replace('["ailc-2"]', '["ailc-4"]'),
        "case.base_law",
        "ailc-4 needs base_law = ailc-1 or ailc-2 or ailc-3",
    ),
    (
        CASE.replace('["ailc-2"]', '["ailc-4"]\nbase_law = "doilc"'),
        "case.base_law",
        "ailc-4 needs base_law",
    ),
    (CASE.replace('["ailc-2"]', '["ailc-2"]\nbase_law = 2'), "case.base_law", "a theorem id"),
    (
        CASE.replace('["ailc-2"]', '["ailc-2"]\nlaw_parameters = "exact"'),
        "case.law_parameters",
        "expected 'nominal' or 'true' (the robot's own), got 'exact'",
    ),
    (CASE + '\n[simulation]\nsign = "sign"\n', "simulation.sign", "expected one of sgn, "),
    (CASE + "\n[simulation]\nsign = 1\n", "simulation.sign", "remark7-elementwise, got 1"),
    # exact numbers are held to a size their arithmetic answers in (MAX_DIGITS, bits)
    (CASE.replace("K_P = 10", "K_P = 10." + "3" * 618), "gains.K_P", "620 digits (at most 40)"),
    (CASE.replace("K_P = 10", "K_P = 1" + "0" * 40), "gains.K_P", "41 digits"),
    (CASE.replace("T = 1", "T = 1." + "0" * 39 + "1"), "trajectory.T", "41 digits"),
    (CASE.replace("K_P = 10", "K_P = 1e-2000"), "gains.K_P", "more than 4096 bits"),
    (CASE + "\n[initial]\nq = [0, 1e-2000]\n", "initial.q[2]", "more than 4096 bits"),
]


@pytest.mark.parametrize(("text", "field", "reason"), BAD)
def test_bad_case_files(tmp_path, text, field, reason):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        validate_case(load_case(path))
    assert info.value.file == str(path)
    assert info.value.field == field, info.value
    assert reason in info.value.reason


@pytest.mark.parametrize(
    "gamma", ["[[10, 1], [0, 10]]", "[[1, 2], [2, 1]]"], ids=["non-symmetric", "indefinite"]
)
def test_gain_violating_the_law_is_a_failed_condition(tmp_path, capsys, gamma):
    """A gain of the right shape that the law does not allow fails its condition: exit 1."""
    path = write(tmp_path, CASE.replace("[[10, 0], [0, 10]]", gamma))
    assert main(["check", str(path)]) == 1
    out = capsys.readouterr().out
    assert "Gamma_pd" in out and "FAILS" in out


@pytest.mark.parametrize(("text", "field", "reason"), BAD[:6])
def test_bad_case_files_exit_2_from_check(tmp_path, capsys, text, field, reason):
    path = write(tmp_path, text)
    assert main(["check", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and field in err and "Traceback" not in err


_leaf = st.one_of(
    st.integers(-3, 3),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.booleans(),
    st.lists(st.integers(-2, 2), max_size=3),
    st.lists(st.lists(st.floats(-5, 5), max_size=3), max_size=3),
)
_paths = st.sampled_from(
    [
        ("gains", "K_P"),
        ("gains", "K_D"),
        ("gains", "Gamma"),
        ("trajectory", "T"),
        ("trajectory", "q_d"),
        ("case", "model"),
        ("case", "theorems"),
        ("case", "base_law"),
        ("disturbance", "kind"),
        ("disturbance", "amplitude"),
        ("initial", "policy"),
        ("initial", "q"),
        ("envelope", "velocity"),
        ("envelope", "velocity_margin"),
        ("reported", "g_m"),
    ]
)


@settings(
    max_examples=300,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(edits=st.lists(st.tuples(_paths, _leaf), min_size=1, max_size=3))
def test_fuzzed_case_files_never_traceback(tmp_path, edits):
    data = tomllib.loads(CASE)
    for (table, key), value in edits:
        data.setdefault(table, {})[key] = value
    path = tmp_path / "fuzz.toml"
    path.write_text(CASE)
    with contextlib.suppress(InputError):
        validate_case(case_from_data(data, path))


def test_forty_digits_and_tiny_exact_numbers_are_read_exactly(tmp_path):
    digits = "10." + "3" * 38
    case = load_case(write(tmp_path, CASE.replace("K_P = 10", f"K_P = {digits}")))
    assert case.exact_gains["K_P"][()] == sp.Rational(digits)
    case = load_case(write(tmp_path, CASE.replace("K_P = 10", "K_P = 1e-300")))
    assert case.exact_gains["K_P"][()] == sp.Rational(1, 10**300)


def test_the_initial_state_is_kept_as_written(tmp_path):
    text = CASE + '\n[initial]\npolicy = "resetting"\nq = [1e16, 0.1]\n'
    case = load_case(write(tmp_path, text))
    assert case.initial_stated
    assert case.exact_initial("q") == (sp.Integer(10**16), sp.Rational(1, 10))
    assert case.exact_initial("qd") is None
    assert list(case.initial_q) == [1e16, 0.1]


def test_an_unstated_policy_is_recorded(tmp_path):
    case = load_case(write(tmp_path, CASE))
    assert case.initial_policy == "resetting" and not case.initial_stated


def test_a_missing_velocity_envelope_defaults_to_a_stated_margin(tmp_path):
    envelope = load_case(write(tmp_path, CASE)).envelope
    assert envelope.velocity is None
    assert envelope.velocity_margin == 1.0 and envelope.margin_default
    stated = load_case(write(tmp_path, CASE + "\n[envelope]\nvelocity_margin = 1.0\n"))
    assert stated.envelope.velocity_margin == 1.0 and not stated.envelope.margin_default


def test_the_model_resolves_beside_the_case_from_any_folder(tmp_path, monkeypatch):
    from verify.model.paths import models_dir

    folder, elsewhere = tmp_path / "cases", tmp_path / "elsewhere"
    folder.mkdir()
    elsewhere.mkdir()
    (folder / "arm.urdf").write_bytes((models_dir() / "ur3.urdf").read_bytes())
    # a file of the same name in the working directory, which must not be used
    (elsewhere / "arm.urdf").write_bytes((models_dir() / "kinova.urdf").read_bytes())
    text = (cases_dir() / "bouakrif-ur3.toml").read_text(encoding="utf-8")
    path = folder / "arm-case.toml"
    path.write_text(text.replace('model = "ur3.urdf"', 'model = "arm.urdf"'))
    monkeypatch.chdir(elsewhere)
    case = load_case(path)
    assert case.model.path == folder / "arm.urdf" and case.model.n == 6


def test_a_gain_file_replaces_the_gains_exactly_and_is_named(tmp_path):
    from decimal import Decimal

    from verify.case import with_gains
    from verify.model.paths import file_sha256

    case = load_case("tayebi-thm3")
    toml = tmp_path / "g.toml"
    toml.write_text("K_P = 10.1\nK_D = 2\ngamma = 3\n", encoding="utf-8")
    swapped = with_gains(case, toml)
    assert swapped.exact_gains["K_P"][()] == sp.Rational(101, 10)  # the decimal, not a double
    assert float(swapped.gains["K_D"]) == 2.0 and float(swapped.gains["gamma"]) == 3.0
    assert swapped.gains_file == (str(toml), file_sha256(toml))
    assert case.gains_file is None and case.gains["K_P"] == 10
    js = tmp_path / "g.json"
    js.write_text('{"K_P": 0.1, "K_D": 10, "gamma": 10}', encoding="utf-8")
    assert with_gains(case, js).exact_gains["K_P"][()] == sp.Rational(str(Decimal("0.1")))


@pytest.mark.parametrize(
    ("text", "field", "reason"),
    [
        ("K_P = 10\nK_D = 10\ngamma = 10\nK_I = 1\n", "K_I", "did you mean K_P?"),
        ("K_P = 10\ngamma = 10\n", "K_D", "missing: tayebi-thm3 has the gain K_D"),
        ("K_P = [[1, 0], [0, 1]]\nK_D = 10\ngamma = 10\n", "K_P", "shape (2, 2) where"),
        ("K_P = nan\nK_D = 10\ngamma = 10\n", "K_P", "not finite"),
    ],
)
def test_a_gain_file_in_other_names_or_shapes_is_refused(tmp_path, text, field, reason):
    from verify.case import with_gains

    path = tmp_path / "g.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as raised:
        with_gains(load_case("tayebi-thm3"), path)
    assert (raised.value.file, raised.value.field) == (str(path), field)
    assert reason in raised.value.reason


def test_a_json_gain_file_takes_no_nan(tmp_path):
    from verify.case import with_gains

    path = tmp_path / "g.json"
    path.write_text('{"K_P": NaN, "K_D": 10, "gamma": 10}', encoding="utf-8")
    with pytest.raises(InputError, match="NaN is not a number a gain may take"):
        with_gains(load_case("tayebi-thm3"), path)
