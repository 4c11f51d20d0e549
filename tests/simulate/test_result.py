"""The result object, its JSON, the figures, the progress callback and the constants."""

from __future__ import annotations

import json

import pytest

from verify.errors import ComputationError, InputError
from verify.simulate import constants as constants_module
from verify.simulate import model_constants, plot, simulate


@pytest.fixture(scope="module")
def rcl(case, sampled_constants):
    calls = []
    result = simulate(
        case("sadegh-scara"),
        2,
        lambda k, total: calls.append((k, total)),
        sampled_constants("sadegh-scara"),
        scheme="rcl",
    )
    return result, calls


def test_json_has_exactly_the_documented_keys(rcl):
    result, _ = rcl
    document = json.loads(json.dumps(result.to_json()))
    assert set(document) == {
        "case",
        "scheme",
        "sign_law",
        "reading",
        "iterations",
        "lyapunov",
        "resolution",
        "lyapunov_reason",
        "max_increase",
        "envelope",
        "integrator",
        "seconds",
    }
    assert document["case"] == "sadegh-scara" and document["scheme"] == "rcl"
    assert document["sign_law"] is None  # RCL has no sign terms
    assert document["reading"] == "printed"
    assert [set(item) for item in document["iterations"]] == [
        {"k", "error_sup", "velocity_error_sup", "lyapunov"}
    ] * 2
    assert [item["k"] for item in document["iterations"]] == [1, 2]
    integrator = document["integrator"]
    for key in ("method", "step", "eps", "cvodes_deviation", "tolerance"):
        assert key in integrator
    assert integrator["step"] == 0.001


def test_progress_is_called_after_every_trial(rcl):
    _, calls = rcl
    assert calls == [(1, 2), (2, 2)]


def test_plots_are_written(rcl, tmp_path):
    result, _ = rcl
    paths = plot(result, tmp_path / "figures")
    names = {p.name for p in paths}
    for figure in ("positions", "velocities", "position-errors", "error-sup", "lyapunov"):
        assert f"sadegh-scara-rcl-{figure}.png" in names
        assert f"sadegh-scara-rcl-{figure}.svg" in names
    assert "sadegh-scara-rcl-errors-over-time.svg" in names
    assert all(p.stat().st_size > 1000 for p in paths)
    assert (tmp_path / "figures" / "sadegh-scara-rcl-positions.png").read_bytes()[:4] == b"\x89PNG"


def test_figures_over_time_label_the_shared_time_axis_once_and_have_one_legend(rcl):
    from verify.simulate.plots import figures

    result, _ = rcl
    drawn = figures(result)
    for name in ("positions", "velocities", "position-errors", "errors-over-time"):
        axes = drawn[name].axes
        drawn[name].canvas.draw()
        grid = axes[0].get_subplotspec().get_gridspec()
        rows = grid.nrows
        bottom = [ax for ax in axes if ax.get_subplotspec().is_last_row()]
        assert len(bottom) == grid.ncols and rows > 1
        for ax in axes:
            labelled = [t for t in ax.get_xticklabels() if t.get_visible() and t.get_text()]
            assert bool(labelled) == (ax in bottom), (name, ax.get_title())
            assert (ax.get_xlabel() == "time t [s]") == (ax in bottom)
            assert ax.get_shared_x_axes().joined(ax, axes[0])
        legends = [ax for ax in axes if ax.get_legend() is not None]
        assert legends == ([] if name == "errors-over-time" else [axes[0]])
    assert drawn["positions"].axes[0].get_title() == "position of joint q1, trial k = 1"


@pytest.mark.parametrize(
    ("values", "scale"), [((5.3037551e-18, 5.3037547e-18), "linear"), ((120.0, 3.0), "log")]
)
def test_the_lyapunov_axis_is_logarithmic_over_a_decade_and_more_only(rcl, values, scale):
    import dataclasses

    import numpy as np

    from verify.simulate.plots import figures
    from verify.simulate.result import TrialSequence

    result, _ = rcl
    trials = result.trials
    sequence = TrialSequence(
        trials.error_sup, trials.velocity_error_sup, np.array(values), trials.signals
    )
    figure = figures(dataclasses.replace(result, trials=sequence))["lyapunov"]
    figure.canvas.draw()
    (ax,) = figure.axes
    assert ax.get_yscale() == scale
    low, high = ax.get_ylim()
    labels = [
        t.get_text()
        for t, y in zip(ax.get_yticklabels(), ax.get_yticks(), strict=True)
        if low <= y <= high and t.get_text()
    ]
    # every label says another number: the values can be told apart
    assert len(labels) >= 2 and len(set(labels)) == len(labels)


def test_a_lyapunov_axis_of_close_values_has_no_offset_in_its_corner(rcl):
    """Values near 5.3e-18 J were labelled "1e-24+5.3037e-18" in the axis's corner (issue
    28): the differences from V_1 are drawn, V_1 is in the label, the corner is a scale."""
    import dataclasses

    import numpy as np

    from verify.simulate.plots import figures
    from verify.simulate.result import TrialSequence

    result, _ = rcl
    trials = result.trials
    values = np.array([5.3037551e-18, 5.3037547e-18])
    sequence = TrialSequence(trials.error_sup, trials.velocity_error_sup, values, trials.signals)
    figure = figures(dataclasses.replace(result, trials=sequence))["lyapunov"]
    figure.canvas.draw()
    (ax,) = figure.axes
    corner = ax.yaxis.get_offset_text().get_text()
    assert "+" not in corner and "-18" not in corner, corner
    assert ax.get_ylabel().endswith("V_1 = 5.30376e-18")
    (line, *_) = ax.get_lines()
    assert np.array_equal(line.get_ydata(), values - values[0])


def test_no_suptitle_touches_a_title_below_it(rcl):
    """A figure's suptitle stood on the first axes' title (issue 28): text extents apart."""
    from verify.simulate.plots import figures

    result, _ = rcl
    for name, figure in figures(result).items():
        figure.canvas.draw()
        renderer = figure.canvas.get_renderer()
        top = figure._suptitle.get_window_extent(renderer)
        for ax in figure.axes:
            title = ax.title.get_window_extent(renderer)
            assert title.y1 + 2 <= top.y0, (name, ax.get_title(), title.y1, top.y0)


def test_position_errors_at_the_integrators_accuracy_are_called_noise(rcl):
    """SCARA errors of about 1e-11 rad were plotted as if they were the law's (issue 28)."""
    import dataclasses

    import numpy as np

    from verify.simulate.plots import figures

    result, _ = rcl
    largest = max(np.abs(t.signals["q_d"] - t.signals["q"]).max() for t in result.trials)
    estimate = 10 * largest
    noisy = dataclasses.replace(
        result, integrator={**result.integrator, "half_step_position_deviation": estimate}
    )
    drawn = figures(noisy)
    for name in ("position-errors", "errors-over-time"):
        assert "numerical noise" in drawn[name]._suptitle.get_text(), name
        assert f"{estimate:.3g} rad" in " ".join(drawn[name]._suptitle.get_text().split())
    resolved = dataclasses.replace(
        result,
        integrator={
            **result.integrator,
            "half_step_position_deviation": largest / 100,
            "cvodes_position_deviation": None,
        },
    )
    drawn = figures(resolved)
    for name in ("position-errors", "errors-over-time"):
        assert "noise" not in drawn[name]._suptitle.get_text(), name


def test_the_error_sup_legend_covers_no_curve(rcl):
    """The legend of the sup-norms covered two of the curves (issue 28): seven joints whose
    curves cross the whole axes leave "best" no free corner."""
    import dataclasses

    import numpy as np

    from verify.simulate.plots import _error_sup
    from verify.simulate.result import TrialSequence

    result, _ = rcl
    # 20 trials of seven joints whose sup-norms zigzag over six decades (seeded)
    sup = 10.0 ** np.random.default_rng(0).uniform(-6, 0, (20, 7))
    sequence = TrialSequence(sup, sup, np.linspace(2, 1, 20), {})
    seven = dataclasses.replace(result, trials=sequence, joints=[f"q{i}" for i in range(1, 8)])
    figure = _error_sup(seven)  # this figure alone: the trials keep no signals
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    (ax,) = figure.axes
    legend = ax.get_legend().get_window_extent(renderer)
    for line in ax.get_lines():
        points = ax.transData.transform(np.column_stack(line.get_data()))
        inside = (
            (points[:, 0] >= legend.x0)
            & (points[:, 0] <= legend.x1)
            & (points[:, 1] >= legend.y0)
            & (points[:, 1] <= legend.y1)
        )
        assert not inside.any(), line.get_label()


def test_a_joint_named_joint_is_not_called_joint_twice():
    from verify.simulate.plots import _joint

    assert [_joint(n) for n in ("q1", "3", "joint4", "elbow_joint", "Joint_A")] == [
        "joint q1",
        "joint 3",
        "joint4",
        "elbow_joint",
        "Joint_A",
    ]


def test_scheme_must_be_one_of_the_case(case):
    with pytest.raises(InputError, match="not among the case's theorems"):
        simulate(case("bouakrif-puma560"), 1, scheme="rcl")


def test_missing_constants_are_named(case):
    with pytest.raises(ValueError, match="beta"):
        simulate(case("tayebi-thm3"), 1, constants={})


def test_a_scheme_needing_no_constant_computes_none(case):
    assert model_constants(case("bouakrif-puma560"), []) == {}


def test_beta_needs_a_friction_bound(case):
    with pytest.raises(ComputationError, match="friction"):
        constants_module._sup_disturbance(case("bouakrif-puma560"))
