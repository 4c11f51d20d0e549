"""The simulation section, from a real run (the one report test that simulates)."""

from __future__ import annotations

import re
from html import escape as html_escape


def test_simulation_section(report_of):
    # simulate=None: on, because the case has a [simulation] table
    report = report_of("tayebi-thm2", simulate=None)
    (result,) = report.simulations
    assert result.scheme == "ailc-2" and result.finished
    assert report.data["simulation"] == [result.to_json()]
    html = report.html
    ids = re.findall(r'<section id="([^"]+)"', html)
    assert ids[-1] == "simulation"
    section = html[html.index('<section id="simulation"') :]
    figures = re.findall(r'<figure class="plot" data-figure="([^"]+)"><svg class="figure"', section)
    assert figures == ["positions", "velocities", "position-errors", "error-sup", "lyapunov"]
    assert f'data-lyapunov="{result.verdict}"' in section
    assert html_escape(result.verdict_reason, quote=False) in section
    for label in ("envelope: joint box", "envelope: first exit"):
        assert f'<th scope="row">{label}</th>' in section
    assert section.count('<tr class="trial') == len(result.trials) == result.requested
    for label in (
        "method",
        "step",
        "CVODES method",
        "CVODES deviation (state)",
        "half-step deviation (state)",
        "sign law",
        "which promise it confirms",
        "how the sign is integrated",
    ):
        assert f'<th scope="row">{label}</th>' in section
    # the theorem's own sgn ran, and the section says so and what it confirms
    assert "<td>sgn (Theorem 2, elementwise)</td>" in section
    assert "convergence of the tracking error to zero (Theorem 2)" in section
    assert report.data["simulation"][0]["sign_law"]["name"] == "sgn"
    assert "right-hand side and Jacobian compiled C" in result.integrator["cvodes_method"]
    assert f"{result.integrator['cvodes_deviation']:.6g}" in section
    assert "run for ailc-2" in report.data["provenance"]["simulation"]
    assert not re.search(r"[A-Za-z][A-Za-z0-9+.-]*://", html)


def test_figures_are_drawn_once_then_read_from_the_cache(report_of, request):
    import dataclasses

    import verify.simulate.plots as plots
    from verify.report import cached

    (result,) = report_of("tayebi-thm2", simulate=None).simulations
    user_cache = request.getfixturevalue("user_cache")  # on from here: the figures not kept yet
    original = plots.figures
    drawn = user_cache.count(plots, "figures")
    first = cached.cached_figures(result)
    second = cached.cached_figures(result)
    assert len(drawn) == 1 and first == second
    assert [name for name, _ in first] == list(original(result))
    assert all(svg.startswith("<?xml") for _, svg in first)
    # a result that would be drawn differently is another entry
    other = dataclasses.replace(result, title=result.title + " (other)")
    assert cached._result_digest(result) != cached._result_digest(other)


def test_figures_keep_every_text_on_the_canvas(report_of):
    """A case's long title is wrapped to the figure's width, and the saved canvas holds every
    artist: SCARA's title ran off both edges, and the tick labels of its log axis of errors of
    1e-11 ("6 x 10^-11") pushed the axis label off the left edge."""
    import dataclasses
    import re

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    import verify.simulate.plots as plots
    from verify.report import cached

    (result,) = report_of("tayebi-thm2", simulate=None).simulations
    title = "Desired compensation and repetitive laws on a SCARA arm (Sadegh et al., Sec. 7)"
    long = dataclasses.replace(result, title=title + ", again and again")
    for name, figure in plots.figures(long).items():
        renderer = FigureCanvasAgg(figure).get_renderer()
        assert max(map(len, figure.get_suptitle().splitlines())) <= 12 * figure.get_figwidth()
        extent = figure._suptitle.get_window_extent(renderer)
        assert 0 <= extent.x0 and extent.x1 <= figure.bbox.width, name
        needed = figure.get_tightbbox(renderer)  # inches, every artist
        svg = cached.svg_document(figure).decode()
        width, height = (
            float(v) for v in re.search(r'width="([\d.]+)pt" height="([\d.]+)pt"', svg).groups()
        )
        assert width / 72 >= needed.width and height / 72 >= needed.height, name


def test_the_substeps_read_as_one_number_or_a_range():
    from verify.report.simulation_section import _span

    assert (_span([4, 4, 4]), _span([1, 2, 8]), _span([])) == ("4", "1 to 8", "-")
