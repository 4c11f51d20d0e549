"""Bad arguments: the library names the parameter (``tol``), the command line the flag (``--tol``).

An :class:`~verify.errors.ArgumentError` is the project's error for a bad
argument of a library call: an InputError (one line, exit code 2) whose
file is ``<arguments>`` and whose field is the parameter.  The command line
prints the flag that sets the parameter instead.
"""

from __future__ import annotations

import pytest
import sympy as sp

from verify.bounds import compute_constants
from verify.case import load_case
from verify.check import check_case
from verify.cli import PARAMETER_FLAGS, main
from verify.cli.entry import _as_typed
from verify.errors import ARGUMENTS, ArgumentError, InputError
from verify.properties import regressor_span
from verify.resources import parse_bytes, set_memory_limit
from verify.simulate import model_constants, simulate


@pytest.fixture(scope="module")
def thm1():
    return load_case("tayebi-thm1")


@pytest.mark.parametrize(
    ("call", "parameter", "reason"),
    [
        (lambda c: check_case(c, tol=-1.0), "tol", "must be a positive number, got -1.0"),
        (lambda c: check_case(c, tol=float("nan")), "tol", "got nan"),
        (lambda c: compute_constants(c.model, tol=0.0), "tol", "must be positive, got 0.0"),
        (lambda c: compute_constants(c.model, budget=0), "budget", "must be positive, got 0"),
        (lambda c: compute_constants(c.model, names=["g_x"]), "names", "unknown constants"),
        (lambda c: model_constants(c, ["nonsense"]), "names", "unknown constants"),
        (lambda c: model_constants(c, ["lambda_v_lo"]), "theorem", "come from the check of"),
        (lambda c: simulate(c, 0), "iterations", "must be a positive integer, got 0"),
        (lambda c: simulate(c, 1, scheme="dccl"), "scheme", "not among the case's theorems"),
        (lambda c: simulate(c, 1, constants={}), "constants", "needs the model constants beta"),
        (lambda c: simulate(c, 1, eps=-1.0), "eps", "must be positive, got -1.0"),
        (lambda c: simulate(c, 1, substeps=0), "substeps", "must be a positive integer"),
        (lambda c: c.with_gains({"K_P": float("inf")}), "gains", "not a finite number"),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_a_library_call_names_the_parameter(thm1, call, parameter, reason):
    with pytest.raises(ArgumentError) as caught:
        call(thm1)
    error = caught.value
    assert isinstance(error, InputError) and isinstance(error, ValueError)
    assert (error.file, error.field, error.parameter) == (ARGUMENTS, parameter, parameter)
    assert reason in error.reason
    assert str(error) == f"<arguments>: {parameter}: {error.reason}"
    assert "--" not in str(error).split(": ", 2)[1]  # a parameter, never a flag
    assert "\n" not in str(error)


def test_a_regressor_of_the_wrong_height_names_psi(thm1):
    psi = sp.ImmutableMatrix([[1, 0]])  # one row for a two-joint arm
    with pytest.raises(ArgumentError, match="<arguments>: psi: Psi has 1 rows, the model has 2"):
        regressor_span(thm1.model, psi)


def test_memory_arguments_name_their_parameter():
    with pytest.raises(ArgumentError, match="<arguments>: nbytes: memory limit must be positive"):
        set_memory_limit(0)
    with pytest.raises(ArgumentError, match="<arguments>: text: 'lots' is not a size"):
        parse_bytes("lots")


def test_the_command_line_maps_the_parameter_to_its_flag(tmp_path, capsys, monkeypatch):
    """A parameter error from deep in the library (the trial count's memory estimate) is
    printed with the flag that set it, on one line, with exit code 2."""
    monkeypatch.chdir(tmp_path)
    code = main(["simulate", "tayebi-thm1", "--iterations", "1000000000"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("verify: error: <command line>: --iterations: "), err
    assert "1000000000 trials" in err and "<arguments>" not in err


def test_the_command_line_names_tol_as_a_flag(capsys):
    assert main(["check", "tayebi-thm1", "--tol", "-1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("verify: error: <command line>: --tol: ")


def test_every_mapped_flag_is_a_flag_of_the_command_line(capsys):
    """The mapping names flags that exist: each is accepted by ``--help`` of some command."""
    helps = ""
    for command in ("bounds", "check", "simulate", "tune", "region"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        helps += capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["--help"])
    helps += capsys.readouterr().out
    for parameter, flag in PARAMETER_FLAGS.items():
        assert f"{flag} " in helps, (parameter, flag)


def test_a_bad_size_on_the_command_line_is_one_line(capsys):
    with pytest.raises(SystemExit) as exited:
        main(["--max-memory", "lots", "check", "tayebi-thm1"])
    err = capsys.readouterr().err
    assert exited.value.code == 2
    assert err.splitlines() == [
        "verify: error: <command line>: --max-memory: 'lots' is not a size (e.g. 512M, 4G)"
    ]


@pytest.mark.parametrize(
    "argv",
    [
        ["bounds", "planar2", "--budget", "0"],
        ["bounds", "planar2", "--tol", "0"],
        ["bounds"],
        ["nonsense"],
        ["models", "--frobnicate"],
    ],
)
def test_every_usage_error_is_one_line_of_the_one_format(capsys, argv):
    """argparse's usage block for --budget 0 against one line for --tol 0 (issue 28)."""
    try:
        code = main(argv)
    except SystemExit as stop:
        code = stop.code
    err = capsys.readouterr().err
    assert code == 2
    (line,) = err.splitlines()
    assert line.startswith("verify: error: <command line>: "), line


def test_a_parameter_no_flag_sets_keeps_its_library_name():
    """substeps has no flag: were it to reach the command line, it would be named as it is."""
    error = ArgumentError("substeps", "must be a positive integer, got 0")
    assert str(_as_typed(error)) == "<arguments>: substeps: must be a positive integer, got 0"
    tol = _as_typed(ArgumentError("tol", "must be positive"))
    assert str(tol) == "<command line>: --tol: must be positive"
