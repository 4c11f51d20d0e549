"""The sign terms: the theorems' sgn, Remark 7's saturations and the per-joint friction ramp."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from verify.simulate.loop import Context, Signals
from verify.simulate.plant import Plant, saturate, smooth_sign
from verify.simulate.schemes import make_scheme


def _evaluate(function, x, eps: float) -> np.ndarray:
    sym = ca.SX.sym("x", len(x))
    return np.asarray(ca.Function("f", [sym], [function(sym, eps)])(np.asarray(x))).ravel()


def test_saturation_of_a_vector_is_x_over_max_eps_norm():
    # Outside the ball of radius eps: the unit vector x / ||x||, here (3, 4) / 5.
    np.testing.assert_allclose(_evaluate(saturate, [3.0, 4.0], 1.0), [0.6, 0.8], rtol=1e-15)
    # Inside it: x / eps, although each component alone is below eps or not.
    np.testing.assert_allclose(_evaluate(saturate, [0.3, 0.4], 1.0), [0.3, 0.4], rtol=1e-15)
    np.testing.assert_allclose(_evaluate(saturate, [0.3, 0.4], 2.0), [0.15, 0.2], rtol=1e-15)
    # |x_1| = 3 > eps = 1 yet the vector form gives 0.6, not the componentwise sign 1.
    assert _evaluate(saturate, [3.0, 4.0], 1.0)[0] != 1.0


def test_friction_ramp_is_per_joint():
    # Each joint's own velocity decides its sign: sgn(3) = 1, and 0.5 / eps inside the ramp.
    np.testing.assert_allclose(_evaluate(smooth_sign, [3.0, 0.5], 1.0), [1.0, 0.5], rtol=1e-15)
    np.testing.assert_allclose(_evaluate(smooth_sign, [-4.0, 0.0], 1.0), [-1.0, 0.0], rtol=1e-15)


def _context(n: int, m: int) -> Context:
    t = ca.SX.sym("t")
    return Context(
        t=t,
        q=ca.SX.sym("q", n),
        qd=ca.SX.sym("qd", n),
        extra=ca.SX(0, 1),
        quad=ca.SX.sym("quad", 1),
        u=ca.SX.sym("u", m),
        draw=ca.SX.sym("draw"),
        q_d=ca.SX.sym("q_d", n),
        qd_d=ca.SX.sym("qd_d", n),
        qdd_d=ca.SX.sym("qdd_d", n),
        signals=Signals(t),
    )


@pytest.mark.parametrize("name", ["tayebi-thm2", "tayebi-thm3"])
def test_tayebi_laws_use_the_elementwise_sgn_by_default(case, sampled_constants, name):
    """Tayebi's torque with the signum of every element of qtildedot (Theorem 1's sgn).

    At the velocity error (0.3, -0.4) sgn is (1, -1), whose norm is sqrt(2),
    where Remark 7's vector saturation would give (0.6, -0.8); the learned
    parameters take ``sgn(qtildedot)^T qtildedot = ||qtildedot||_1 = 0.7``.
    """
    c = case(name)
    plant = Plant.from_case(c, 0.05)
    times = np.linspace(0.0, c.trajectory.T, 11)
    scheme = make_scheme(c, c.theorems[0], plant, times, sampled_constants(name))
    ctx = _context(scheme.n, scheme.n_input)
    tau = scheme.law(ctx).tau
    ((sigma, argument, _),) = plant.switches
    tau = ca.substitute(tau, sigma, ca.sign(argument))
    value = ca.Function("tau", [ctx.q, ctx.qd, ctx.u, ctx.q_d, ctx.qd_d], [tau])
    qt, qtd = np.array([0.1, -0.2]), np.array([0.3, -0.4])
    u = np.full(scheme.n_input, 2.0)
    got = np.asarray(value(np.zeros(2), -qtd, u, qt, np.zeros(2))).ravel()
    f = np.array([1.0, -1.0])
    phi = f[:, None] if scheme.n_input == 1 else np.column_stack([qtd, f])
    theta_hat = u + scheme.Gamma @ (phi.T @ qtd)
    expected = scheme.K_P @ qt + scheme.K_D @ qtd + phi @ theta_hat
    np.testing.assert_allclose(got, expected, rtol=1e-13)
    assert scheme.settings()["sign_law"]["law"] == f"sgn (Theorem {scheme.law_number}, elementwise)"


@pytest.mark.parametrize("name", ["tayebi-thm2", "tayebi-thm3"])
def test_tayebi_laws_use_the_vector_saturation(case, sampled_constants, name):
    """Tayebi's torque with f = Remark 7's saturation of qtildedot, at a state where it matters.

    Law 3 (22)-(23): ``tau = K_P qtilde + K_D qtildedot + deltahat_k f`` with
    ``deltahat_k = deltahat_{k-1} + gamma qtildedot^T f``; law 2 (15)-(16)
    the same with ``phi = [qtildedot, f]``.  The velocity error (0.3, 0.4)
    has norm 0.5 > eps = 0.05 and both components above eps, so the vector
    form (0.6, 0.8) and the componentwise sign (1, 1) differ.
    """
    c = case(name)
    eps = 0.05
    plant = Plant.from_case(c, eps, "remark7-vector")
    times = np.linspace(0.0, c.trajectory.T, 11)
    scheme = make_scheme(c, c.theorems[0], plant, times, sampled_constants(name))
    ctx = _context(scheme.n, scheme.n_input)
    tau = scheme.law(ctx).tau
    inputs = [ctx.q, ctx.qd, ctx.u, ctx.q_d, ctx.qd_d]
    value = ca.Function("tau", inputs, [tau])
    qt, qtd = np.array([0.1, -0.2]), np.array([0.3, 0.4])
    u = np.full(scheme.n_input, 2.0)
    got = np.asarray(value(np.zeros(2), -qtd, u, qt, np.zeros(2))).ravel()
    f = qtd / max(eps, np.linalg.norm(qtd))
    assert "Remark 7" in plant.smoothed[0]
    phi = f[:, None] if scheme.n_input == 1 else np.column_stack([qtd, f])
    theta_hat = u + scheme.Gamma @ (phi.T @ qtd)
    expected = scheme.K_P @ qt + scheme.K_D @ qtd + phi @ theta_hat
    np.testing.assert_allclose(got, expected, rtol=1e-13)
