"""The half-step run and the CVODES checks beside the main run: the same numbers, no leftovers."""

from __future__ import annotations

import dataclasses
import json
import threading

import numpy as np
import pytest

from verify.errors import ArgumentError
from verify.simulate import simulate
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
