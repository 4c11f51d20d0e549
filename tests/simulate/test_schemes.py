"""Every scheme on its bundled case for a few trials: what actually happens.

Tayebi's and Sadegh's Lyapunov-like quantities need model constants; they
are the densely sampled ones of ``conftest.py`` (the two-link arms are
small enough for that).  The assertions state the outcome the simulation
finds, with the reason where it is not the obvious one.
"""

from __future__ import annotations

import functools
import subprocess
import sys

import numpy as np
import pytest

from verify.case import bundled_cases, load_case
from verify.simulate import required_constants, simulate
from verify.theorems import catalogue, tayebi

LONGER = {"dcal": 4, "rcl": 4, "hrcl": 4}
"""Periods of the Sadegh laws that learn, whose tests below follow the error over three periods
after the first; every other theorem runs three trials."""

TAYEBI_LAWS = [t.id for t in catalogue() if t.paper == tayebi.PAPER and t.alignment is None]
"""Tayebi's Theorems 1-3, one law each (Theorem 4 runs one of them with alignment)."""


def trials(theorem: str) -> int:
    return LONGER.get(theorem, 3)


BUNDLED_CASES = [load_case(name) for name in sorted(bundled_cases())]
"""Every bundled case, loaded once (loading all fourteen again for each theorem was a minute)."""


@functools.cache
def smallest_case(theorem: str) -> str:
    """The bundled case of the theorem with the fewest joints (the first by name on a tie)."""
    return min((c for c in BUNDLED_CASES if theorem in c.theorems), key=lambda c: c.model.n).name


BUNDLED_THEOREMS = sorted({t for c in BUNDLED_CASES for t in c.theorems})
"""The theorems the bundled cases name: other tests register theorems of their own at import,
so ``theorem_ids()`` within a test run depends on which test modules were collected."""


def test_every_theorem_has_a_bundled_case():
    # the package's own catalogue, read in a process no test module has registered into
    listing = "from verify.theorems import theorem_ids; print(' '.join(theorem_ids()))"
    done = subprocess.run([sys.executable, "-c", listing], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert set(done.stdout.split()) <= set(BUNDLED_THEOREMS)
    for theorem in BUNDLED_THEOREMS:
        assert smallest_case(theorem)


@pytest.fixture(scope="module")
def run(case, sampled_constants):
    @functools.cache
    def result(scheme: str, sign: str | None = None):
        name = smallest_case(scheme)
        needed = required_constants(case(name), scheme)
        constants = sampled_constants(name) if needed else {}
        return simulate(
            case(name), iterations=trials(scheme), scheme=scheme, constants=constants, sign=sign
        )

    return result


@pytest.mark.parametrize("scheme", BUNDLED_THEOREMS)
def test_runs_to_the_end_and_the_sequence_does_not_rise(run, scheme):
    result = run(scheme)
    assert result.finished
    assert result.scheme == scheme
    assert len(result.trials) == trials(scheme)
    # Every scheme's Lyapunov-like sequence strictly decreases on its case, resolved
    # to 1e-3 of its values, but DCCL's: constant at rounding level (below), where the
    # error estimates are as large as V itself, so that no verdict is resolved.
    if scheme == "dccl":
        assert result.verdict == "not resolved"
        assert result.resolution > 1.0
        assert result.verdict_reason == f"the error is as large as V (r = {result.resolution:.3g})"
    else:
        assert result.verdict == "non-increasing", result.verdict_reason
        # Tayebi's laws run the theorems' own sgn, integrated to first order at the switches
        # (verify/simulate/sliding.py): its measured error is 1e-5 to 1e-4 of V, within the
        # verdict's 1e-3; the smooth loops are resolved a hundred times finer than that
        smooth = result.settings.get("sign_law") is None
        assert result.resolution <= (1e-6 if smooth else 1e-3)
        assert np.all(np.diff(result.lyapunov) < 0)
        assert result.max_increase == 0.0
    assert result.envelope_exit is None


@pytest.mark.parametrize("scheme", BUNDLED_THEOREMS)
def test_fast_path_agrees_with_cvodes(run, scheme):
    """Two estimates of the fast path's error agree: CVODES and the half-step run.

    For a method of order p >= 1 the half-step difference is at least half
    the error, so the CVODES deviation is at most twice it, plus CVODES's
    own error: below 1e-7 (HRCL's reference restarts 300 times per period
    at tolerance 1e-10, on states of order one).

    That presumes an error expanding in powers of the step, which holds for
    a Lipschitz loop: Tayebi's laws run here with Remark 7's saturation.
    Under the theorems' sgn the error of a step that meets a switching
    surface depends on where in the step the switch falls, and the half-step
    estimate can fall short of CVODES's (tayebi-thm3: 3.3e-5 against 4.0e-4),
    so the verdict's tolerance takes the larger of the two;
    ``tests/simulate/test_sliding.py`` checks that the sgn law converges to
    the CVODES reference instead.
    """
    sign = "remark7-vector" if scheme.startswith("ailc") else None
    integrator = run(scheme, sign).integrator
    assert integrator["cvodes_trials"] == [1, trials(scheme)]
    assert integrator["cvodes_deviation"] <= 2 * integrator["half_step_deviation"] + 1e-7
    assert integrator["cvodes_position_deviation"] <= integrator["cvodes_deviation"]


def test_doilc_reduces_every_joint_error_every_trial(run):
    sup = run("doilc").error_sup()
    assert np.all(np.diff(sup, axis=0) < 0)
    # Friction dominates the first trial (no estimate yet): joint 3 is 0.48 rad off.
    assert 0.4 < sup[0, 2] < 0.6
    assert run("doilc").integrator["eps"] is None  # the revised friction (33) is continuous


@pytest.mark.parametrize("scheme", TAYEBI_LAWS)
def test_tayebi_laws_reduce_the_error(run, scheme):
    result = run(scheme)
    sup = result.error_sup()
    assert np.all(np.diff(sup, axis=0) < 0)
    # The theorems' own sgn ran, nothing was smoothed, and the run says so.
    assert result.settings["sign_law"]["name"] == "sgn"
    assert result.settings["sign_law"]["law"].startswith("sgn (Theorem ")
    assert result.integrator["eps"] is None
    assert not result.integrator["smoothed"]


def test_alignment_starts_each_trial_where_the_last_ended(run):
    result = run("ailc-4")
    first, second = result.trials[0], result.trials[1]
    np.testing.assert_allclose(second.signals["q"][0], first.signals["q"][-1])
    np.testing.assert_allclose(second.signals["qd"][0], first.signals["qd"][-1])
    # The first trial starts at rest at the origin, 1 rad from q_d2(0) = 1.
    assert first.error_sup[1] == pytest.approx(1.0, abs=1e-3)
    # Three trials later both joints are within 0.08 rad (0.073 and 0.023 rad; with the
    # sign vector saturated as Remark 7 writes it, whose norm is at most 1, not sqrt(2)).
    assert np.all(result.error_sup()[-1] < 0.08)


def test_dccl_compensates_exactly(run):
    """With nominal W Theta and a start on the trajectory the error stays at rounding level.

    There is no disturbance in the case, so DCCL's feedforward is exact and
    V of (3.17) stays at about 5e-18, of the size of its own error
    estimates: the sequence is not resolved (above).
    """
    result = run("dccl")
    assert np.all(result.error_sup() < 1e-9)
    assert np.all(result.lyapunov < 1e-15)


def test_dcal_adaptation_reduces_the_error(run):
    sup = run("dcal").error_sup()
    # Theta_hat starts from zero; the error falls by half or more every period.
    assert np.all(sup[1:] < 0.65 * sup[:-1])


def test_rcl_reduces_the_error_over_the_periods(run):
    result = run("rcl")
    sup = result.error_sup()
    # Axis 1's sup error is about the same in periods 1 and 2 (0.255 and 0.256:
    # the second period starts off the trajectory, where the first ended),
    # then it halves period by period; V of (5.10) decreases throughout.
    assert sup[1, 0] == pytest.approx(sup[0, 0], rel=0.01)
    assert np.all(np.diff(sup[1:], axis=0) < 0)
    assert np.all(sup[-1] < 0.3 * sup[0])
    assert result.settings["dead_zone"] == 0.0


def test_hrcl_learns_slowly(run):
    """HRCL updates what_d by K_L int e_v over dt_L = 10 ms, 0.4 e_v per sample.

    That is a hundredth of RCL's K_L e_v, against a feedforward w_r of up to
    about 100 N m, so the error falls by about one percent per period; the
    second period, which starts off the trajectory where the first ended,
    has the largest error.  The Lyapunov sequence (6.11) decreases all along.
    """
    result = run("hrcl")
    sup = result.error_sup()
    assert np.all(sup[1] > sup[0])
    assert np.all(np.diff(sup[1:], axis=0) < 0)
    assert np.all(sup[-1] > 0.95 * sup[1])
    settings = result.settings
    assert settings["split"].startswith("limit")
    assert settings["dead_zone"] == pytest.approx(
        settings["w_r_discretisation"] / settings["lambda_v"]
    )
