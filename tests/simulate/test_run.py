"""The half-step run and the CVODES checks beside the main run (the same numbers, no leftovers)
and the three-valued verdict on the Lyapunov-like sequence."""

from __future__ import annotations

import dataclasses
import json
import threading

import numpy as np
import pytest

from verify.cli import main
from verify.errors import ArgumentError
from verify.simulate import run as run_module
from verify.simulate import simulate
from verify.simulate import verdict as verdict_module
from verify.simulate.integrate import FastPath


def _document(result) -> str:
    """The result's JSON without what may differ from run to run (timings, the library's path)."""
    document = result.to_json()
    document.pop("seconds")
    document.pop("timings", None)
    for key in ("method", "cvodes_method"):
        document["integrator"].pop(key)
    return json.dumps(document, sort_keys=True)


def _stiff(case):
    """tayebi-thm3 with K_D = 1e6: every trial on RODAS3 (test_divergence)."""
    thm3 = case("tayebi-thm3")
    return dataclasses.replace(thm3, gains={**thm3.gains, "K_D": np.array(1e6)})


def _threads() -> set[str]:
    return {t.name for t in threading.enumerate() if t is not threading.main_thread()}


@pytest.fixture
def where_runs(monkeypatch):
    """The names of the threads that ran FastPath.run: the main run's and the half-step run's."""
    names: set[str] = set()
    original = FastPath.run

    def recorded(self, *args, **options):
        names.add(threading.current_thread().name)
        return original(self, *args, **options)

    monkeypatch.setattr(FastPath, "run", recorded)
    return names


@pytest.mark.parametrize("which", ["tayebi-thm2", "stiff tayebi-thm3"])
def test_side_by_side_and_one_after_the_other_give_the_same_numbers(
    which, case, sampled_constants, where_runs
):
    """RK4 climbing to more substeps (tayebi-thm2) and RODAS3 throughout (stiff tayebi-thm3)."""
    name = which.split()[-1]
    subject = _stiff(case) if which.startswith("stiff") else case(name)
    constants = sampled_constants(name)
    alone = simulate(subject, 4, constants=constants, parallel=False)
    assert where_runs == {"MainThread"}
    where_runs.clear()
    beside = simulate(subject, 4, constants=constants, parallel=True)
    assert where_runs == {"MainThread", "half-step run"}
    assert _document(beside) == _document(alone)
    assert beside.integrator["half_step_deviation"] > 0
    assert beside.integrator["cvodes_trials"] == [1, 4]
    assert "half-step run" not in _threads()


def test_an_error_of_the_half_step_run_reaches_the_caller(case, sampled_constants, monkeypatch):
    original = FastPath.run

    def failing(self, *args, **options):
        if threading.current_thread().name == "half-step run":
            raise RuntimeError("the half-step run failed")
        return original(self, *args, **options)

    monkeypatch.setattr(FastPath, "run", failing)
    with pytest.raises(RuntimeError, match="the half-step run failed"):
        simulate(case("tayebi-thm1"), 3, constants=sampled_constants("tayebi-thm1"), parallel=True)
    assert not {"half-step run", "cvodes check_0"} & _threads()


def test_a_main_run_that_stops_stops_the_threads_beside_it(case, sampled_constants):
    """An interrupt between trials (the progress callback raising) ends both threads."""

    def interrupt(k, total):
        if k == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        simulate(
            case("tayebi-thm1"),
            5,
            progress=interrupt,
            constants=sampled_constants("tayebi-thm1"),
            parallel=True,
        )
    assert not {"half-step run", "cvodes check_0"} & _threads()


def test_a_check_of_a_trial_that_did_not_run_is_refused_beside_too(case, sampled_constants):
    with pytest.raises(ArgumentError, match="no trial 7"):
        simulate(
            case("tayebi-thm1"),
            2,
            constants=sampled_constants("tayebi-thm1"),
            cvodes_trials=[1, 7],
            parallel=True,
        )
    assert not {"half-step run", "cvodes check_0"} & _threads()


def test_the_rising_sequence_of_the_issue_is_not_called_non_increasing(masses, capsys):
    """Two unit masses, the exact computed-torque law, a load of 1e-11 N m, eta = 400 I.

    The exact errors grow by the trial-to-trial map (condition 2 fails): the
    fixed-step V_k rise from 6.8e-21 to 0.13 in seven trials.  The half-step
    run's positions differ from the main run's by 3.4e-3 rad and its V by as
    much as V itself (RK4's error of the positions, 1e-13 rad, is as large as
    the error the load causes, and the learning amplifies both alike), so the
    trials run again on CVODES at 1e-10 and 1e-8: those differ by 2.2 rad
    (CVODES's error is larger still), and the rise is not resolved.  Before,
    the run said "non-increasing (largest rise ...)" and exited 0.
    """
    loaded = masses(1e-11, 400, 7)
    result = simulate(loaded)
    assert result.finished
    assert np.all(np.diff(result.lyapunov) > 0) and result.max_increase > 1e-3
    assert result.verdict == "not resolved"
    fixed = result.integrator["fixed_step"]
    assert fixed["verdict"] == "not resolved"
    assert fixed["half_step_position_deviation"] > 1e-3
    assert result.integrator["resolved_by"].startswith(
        "CVODES on every trial, because the integrator does not resolve the loop"
    )
    assert result.integrator["looser_position_deviation"] > 1e-3
    assert "from CVODES at the looser tolerance" in result.verdict_reason
    assert "the error is as large as V" in result.verdict_reason
    document = json.loads(json.dumps(result.to_json()))
    assert document["lyapunov"] == "not resolved"
    assert document["resolution"] == result.resolution > 1.0
    assert document["lyapunov_reason"] == result.verdict_reason
    assert main(["simulate", str(loaded.path)]) == 1
    out = capsys.readouterr().out
    assert f"Lyapunov-like sequence: not resolved (resolution {result.resolution:.3g}" in out


def test_a_diverged_run_is_never_non_increasing(masses):
    """eta = 4000 I and no load: the error is zero in exact arithmetic, and the learning
    amplifies the integration error until a position error passes 100 rad (trial 7).

    The half-step run's positions differ by 9.3 rad, so the trials run again on CVODES,
    whose run at the looser tolerance passes 100 rad in trial 6: not resolved either.
    """
    case = masses(0.0, 4000, 12)
    fixed = simulate(case, resolve=False)
    assert fixed.diverged is not None and not fixed.finished
    assert fixed.verdict == "not resolved"
    assert "a run that does not finish is never non-increasing" in fixed.verdict_reason
    assert fixed.to_json()["lyapunov"] == "not resolved"
    result = simulate(case)
    assert result.integrator["fixed_step"]["reason"] == fixed.verdict_reason
    assert result.verdict == "not resolved" and not result.finished
    assert "CVODES at the looser tolerance diverged in trial" in result.verdict_reason


def test_the_error_estimate_of_a_zero_error_loop_covers_its_value(masses):
    """The exact V_k of a loop whose error is zero is 0.

    Integrated along the RK4 stages, the computed one was the stages' O(h^4)
    bias: 6.0e-13 at dt = 1e-3, 3.8e-14 at 5e-4.  From the grid it is the
    square of RK4's error of the motion, 3.4e-23 and 1.3e-25, and each V_k is below
    its error estimate e_k (the half-step run, CVODES, the quadrature's): the
    verdict is not resolved.
    """
    for dt in (1e-3, 5e-4):
        result = simulate(masses(0.0, 4, 3, dt=dt))
        errors = np.asarray(result.integrator["tolerances"])
        assert np.all(result.lyapunov < 1e-20)
        assert np.all(result.lyapunov < errors)
        assert result.verdict == "not resolved"
        assert result.verdict_reason.startswith("the error is as large as V")


def test_a_loop_the_fixed_step_does_not_resolve_is_judged_on_cvodes(masses, monkeypatch):
    """Where the checks say the fixed-step path does not resolve the loop (here made to say
    so of a smooth loop, which it does resolve), the trials run again on CVODES at 1e-10
    and 1e-8, which agree, and their falling sequence is resolved as non-increasing."""
    case = masses(-5.0, 4, 3)
    fixed = simulate(case)
    assert fixed.verdict == "non-increasing" and "resolved_by" not in fixed.integrator
    original = verdict_module.unresolved_integrator

    def fixed_step_unresolved(integrator, stopped):
        if "looser_tolerance" in integrator:
            return original(integrator, stopped)
        return "the integrator does not resolve the loop (as this test says)"

    monkeypatch.setattr(verdict_module, "unresolved_integrator", fixed_step_unresolved)
    assert simulate(case, resolve=False).verdict == "not resolved"
    result = simulate(case)
    integrator = result.integrator
    assert integrator["method"].startswith("CVODES (abstol = reltol = 1e-10)")
    assert integrator["resolved_by"] == (
        "CVODES on every trial, because the integrator does not resolve the loop (as this "
        "test says)"
    )
    assert integrator["looser_tolerance"] == 1e-8
    assert 0.0 < integrator["looser_position_deviation"] < 1e-6
    assert integrator["fixed_step"]["verdict"] == "not resolved"
    assert integrator["fixed_step"]["method"].startswith("RK4")
    assert result.verdict == "non-increasing", result.verdict_reason
    np.testing.assert_allclose(result.lyapunov, fixed.lyapunov, rtol=1e-6)
    assert result.finished and len(result.trials) == 3


def test_a_resolving_run_that_fails_leaves_the_fixed_step_verdict(masses, monkeypatch):
    monkeypatch.setattr(verdict_module, "RESOLVED_DEVIATION", 0.0)

    def fail(self, x0, U, draw):
        raise RuntimeError("CV_TOO_MUCH_WORK")

    monkeypatch.setattr(run_module.CvodesPath, "run", fail)
    result = simulate(masses(-5.0, 4, 2), check=True)
    assert result.verdict == "not resolved"
    assert "CVODES, run on every trial to resolve it, failed (CV_TOO_MUCH_WORK)" in (
        result.verdict_reason
    )


def test_a_rise_the_integrator_resolves_rises(masses, capsys):
    """A load of 0.01 N m under eta = 400 I: the error the learning amplifies is ten
    orders of magnitude above RK4's, and V_k rises far beyond its error estimates."""
    case = masses(0.01, 400, 3)
    result = simulate(case)
    assert result.finished and result.verdict == "rises"
    assert result.resolution < 1e-6
    first = next(item for item in result.increases if item["significant"])
    assert first["rise"] > 1e3 * first["tolerance"]
    assert result.verdict_reason.startswith("V_")
    assert "resolved_by" not in result.integrator
    assert main(["simulate", str(case.path)]) == 1
    assert "Lyapunov-like sequence: rises" in capsys.readouterr().out


@pytest.mark.parametrize("parallel", [False, True])
def test_the_bar_does_not_sit_full_while_the_checks_run(
    case, sampled_constants, monkeypatch, parallel
):
    """The terminal bar reached 100 % at the last trial and stayed there while the half-step
    run and the CVODES checks finished (seconds on a long run, issue 28): that work is now a
    stage of its own.  A fake clock draws every update (no redraw is skipped as too soon)."""
    import io
    import types

    from verify import progress as progress_module
    from verify.simulate import checks as checks_module

    clock = iter(range(10**6))
    monkeypatch.setattr(
        progress_module, "time", types.SimpleNamespace(monotonic=lambda: next(clock))
    )
    stream = io.StringIO()
    shown = progress_module.Progress(stream, terminal=True)
    seen = []  # the stage shown while the work after the last trial runs
    for cls, name in ((checks_module.HalfStep, "finish"), (checks_module.CvodesChecks, "results")):
        original = getattr(cls, name)

        def spy(self, *args, _original=original, **kwargs):
            seen.append(shown.current)
            return _original(self, *args, **kwargs)

        monkeypatch.setattr(cls, name, spy)
    shown.stage("simulate ailc-1")
    simulate(
        case("tayebi-thm1"),
        3,
        constants=sampled_constants("tayebi-thm1"),
        progress=shown.trials,
        stage=lambda what: shown.stage(f"simulate ailc-1: {what}"),
        parallel=parallel,
    )
    drawn = stream.getvalue().split("\r")
    full = max(i for i, text in enumerate(drawn) if "100.0%" in text)
    assert "trial 3/3" in drawn[full]
    after = "simulate ailc-1: check the integration: half-step run, CVODES on trials 1 and 3"
    assert seen == [after, after]
    assert drawn[full + 1].startswith(after)
