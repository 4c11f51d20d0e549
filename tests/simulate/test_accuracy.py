"""Accuracy of the fast path: the sign terms, convergence with the step, compiled vs interpreted."""

from __future__ import annotations

import numpy as np
import pytest

from verify.simulate import simulate, simulate_reference

TRIALS = 2


@pytest.fixture(scope="module")
def thm3(case, sampled_constants):
    return case("tayebi-thm3"), sampled_constants("tayebi-thm3")


def _positions(result) -> np.ndarray:
    return np.array([t.signals["q"] for t in result.trials])


def test_saturated_sign_converges_as_the_step_shrinks(thm3):
    """Remark 7's saturation with eps = 0.05: fixed-step RK4 converges to CVODES.

    Tayebi's law (22)-(23) has deltahat_k(t) sgn(qtildedot), whose estimate
    grows over the trials; with the saturation of width eps the right-hand
    side is Lipschitz (slope deltahat / eps), so RK4 converges to the CVODES
    run of the same two trials (at tolerance 1e-12, so that its own error,
    about 3e-11 here, stays below the smallest gap).  The saturation of the
    vector, x / max(eps, ||x||), has a corner on the sphere ||x|| = eps, which
    costs RK4 its fourth order: a step across the corner errs by O(h^2),
    with a constant that depends on where in the step the crossing falls, so
    the gap falls irregularly from one halving to the next (by 7.4, 3.1 and
    1.4 here) but by more than 2^4 over the three, an order above 4/3.
    """
    case, constants = thm3
    saturation = "remark7-vector"
    reference = simulate_reference(
        case, TRIALS, constants=constants, sign=saturation, tolerance=1e-12
    )
    gaps = []
    for m in (4, 8, 16, 32):
        result = simulate(
            case, TRIALS, constants=constants, sign=saturation, substeps=m, check=False
        )
        assert list(result.integrator["substeps"]) == [m] * TRIALS
        gaps.append(np.abs(_positions(result) - _positions(reference)).max())
    ratios = np.array(gaps[:-1]) / np.array(gaps[1:])
    assert np.all(ratios > 1)
    assert gaps[0] / gaps[-1] > 2**4
    assert gaps[-1] < 1e-9


def test_a_narrow_saturation_makes_fixed_steps_chatter(thm3):
    """With eps = 1e-4 (close to a true sign) fixed steps err far more, and the checks say so.

    Remark 7's f(x) = x / max(eps, ||x||) has the Jacobian I / eps inside the
    ball ||qtildedot|| < eps and one of norm 1 / ||qtildedot|| outside it, so
    the sign term's slope deltahat / max(eps, ||qtildedot||) reaches about
    5e5 1/s near the ball at eps = 1e-4, far beyond what RK4 at 1 ms
    tolerates.  The first trial (small deltahat) keeps one step per
    interval; on the second the sampled stiffness sees the steep region and
    takes more, yet the steps that cross it still err: the half-step run and
    CVODES expose deviations dozens of times those of the default eps (36
    and 46 times here), and the verdict's tolerance grows with them.
    """
    case, constants = thm3
    wide = simulate(case, TRIALS, constants=constants, sign="remark7-vector")
    narrow = simulate(case, TRIALS, constants=constants, sign="remark7-vector", eps=1e-4)
    assert narrow.integrator["eps"] == 1e-4
    assert narrow.integrator["substeps"][-1] > wide.integrator["substeps"][-1]
    assert narrow.integrator["half_step_deviation"] > 10 * wide.integrator["half_step_deviation"]
    assert narrow.integrator["cvodes_deviation"] > 10 * wide.integrator["cvodes_deviation"]
    assert narrow.integrator["tolerance"] > 10 * wide.integrator["tolerance"]


def test_compiled_and_interpreted_paths_agree(case, sampled_constants):
    thm2 = case("tayebi-thm2")
    constants = sampled_constants("tayebi-thm2")
    compiled = simulate(thm2, 1, constants=constants, check=False)
    interpreted = simulate(thm2, 1, constants=constants, check=False, compiled=False)
    assert "compiled C" in compiled.integrator["method"]
    assert "virtual machine" in interpreted.integrator["method"]
    np.testing.assert_allclose(_positions(compiled), _positions(interpreted), rtol=0, atol=1e-12)
    assert compiled.lyapunov[0] == pytest.approx(interpreted.lyapunov[0], rel=1e-12)


def test_the_dead_zone_of_remark_2_is_a_discontinuity(case, sampled_constants):
    """RCL with Remark 2's dead zone (eps = 0.05 rad/s) switches the torque by K_L eps.

    The Lyapunov-like sequence still falls, but fixed steps chatter along the
    switching surface: the half-step run differs a hundred times more than
    without the dead zone, and CVODES gives up there, which the run records.
    """
    scara = case("sadegh-scara")
    constants = sampled_constants("sadegh-scara")
    plain = simulate(scara, 3, constants=constants, scheme="rcl")
    zoned = simulate(scara, 3, constants=constants, scheme="rcl", dead_zone=0.05)
    assert zoned.settings["dead_zone"] == 0.05
    assert zoned.verdict == "non-increasing" and np.all(np.diff(zoned.lyapunov) < 0)
    ratio = zoned.integrator["half_step_deviation"] / plain.integrator["half_step_deviation"]
    assert ratio > 100
    assert "CV_TOO_MUCH_WORK" in zoned.integrator["cvodes_error"]
