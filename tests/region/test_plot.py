"""verify.region.plot: the figure of a map, as PNG and as SVG."""

from __future__ import annotations

import functools

import pytest

from verify.case import load_case
from verify.check import case_constants
from verify.errors import ArgumentError
from verify.region import plot_region, region_map
from verify.report.sections import REGION_SIZE
from verify.theorems import get_theorem


def test_figures(puma, doilc_constants, tmp_path):
    r = region_map(puma, "doilc", doilc_constants, ranges="0,60,0,60", size=12, tuned=None)
    for suffix in ("png", "svg"):
        path = tmp_path / f"map.{suffix}"
        plot_region(r, path)
        assert path.stat().st_size > 1000
    assert (tmp_path / "map.png").read_bytes()[:4] == b"\x89PNG"
    assert "kv_sigma_eta" in (tmp_path / "map.svg").read_text()
    with pytest.raises(ArgumentError, match="path"):
        plot_region(r, tmp_path / "map.pdf")


def _texts(figure):
    """Each drawn text of a figure with its box (tick labels only where their tick is shown)."""
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    shown = []
    for ax in figure.axes:
        for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            for tick in axis.get_major_ticks():
                if min(lo, hi) <= tick.get_loc() <= max(lo, hi) and tick.label1.get_visible():
                    shown.append(tick.label1)
        shown += [ax.title, ax.xaxis.label, ax.yaxis.label, *ax.texts]
        if ax.get_legend() is not None:
            shown += ax.get_legend().get_texts()
    shown += figure.texts  # the suptitle and the footnote (supxlabel) among them
    return [(t.get_text(), t.get_window_extent(renderer)) for t in shown if t.get_text().strip()]


def test_no_label_overprints_another_or_leaves_the_figure(sadegh_hrcl_map):
    """HRCL's three coinciding boundaries printed their labels over each other (issue 28)."""
    import itertools

    figure = plot_region(sadegh_hrcl_map)
    texts = _texts(figure)
    assert sum(1 for _, b in texts) > 10
    for (a, box_a), (b, box_b) in itertools.combinations(texts, 2):
        assert not box_a.overlaps(box_b), (a, b)
    width, height = figure.bbox.width, figure.bbox.height
    for text, box in texts:
        assert box.x0 >= 0 and box.y0 >= 0 and box.x1 <= width and box.y1 <= height, text
    legend = figure.axes[0].get_legend()
    boundaries = [
        (line.get_color(), line.get_linestyle())
        for line, text in zip(legend.legend_handles, legend.get_texts(), strict=True)
        if text.get_text().startswith("boundary")
    ]
    assert len(set(boundaries)) == len(boundaries) > 1, "each boundary its own line"


_CLOSED_FORM = [
    (name, theorem)
    for name in ("bouakrif-puma560", "sadegh-scara", *(f"tayebi-thm{k}" for k in range(1, 5)))
    for theorem in load_case(name).theorems
]
"""Every bundled map over a closed-form model (the URDF cases' constants take minutes)."""


@functools.cache
def _constants(name: str):
    """The case and the constants of all its theorems, computed once."""
    case = load_case(name)
    needed = set().union(*(get_theorem(t, base_law=case.base_law).constants for t in case.theorems))
    return case, case_constants(case, needed)[0]


def _default_map(name: str, theorem_id: str, size: int):
    case, constants = _constants(name)
    return region_map(case, theorem_id, constants, size=size)


def _marker_boxes(figure):
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    (ax,) = figure.axes
    lines = [line for line in ax.get_lines() if line.get_marker() not in (None, "None", "")]
    return ax.bbox, [line.get_window_extent(renderer) for line in lines]


@pytest.mark.parametrize(("name", "theorem_id"), _CLOSED_FORM)
def test_the_case_marker_is_drawn_whole_inside_the_axes(name, theorem_id):
    """HRCL's default F_v range [0, 51200] put the case's F_v = 40 on the left axis, half
    of its marker cut off (issue 28): the default range keeps it off the edges."""
    region = _default_map(name, theorem_id, 30)
    assert not region.marks["case"].off_map or theorem_id == "doilc"
    axes, markers = _marker_boxes(plot_region(region))
    assert len(markers) == (not region.marks["case"].off_map)
    for box in markers:
        assert axes.x0 < box.x0 and box.x1 < axes.x1 and axes.y0 < box.y0 and box.y1 < axes.y1


def test_no_boundary_label_sits_on_the_doilc_case_marker(monkeypatch):
    """The PUMA's DO-ILC map, as the report draws it, printed kv_sigma_eta's label over the
    case's marker (issue 28): that label is dropped, the legend still names the boundary."""
    import verify.region.plot as plot

    region = _default_map("bouakrif-puma560", "doilc", REGION_SIZE)

    def covered(figure) -> list[str]:
        _, markers = _marker_boxes(figure)
        renderer = figure.canvas.get_renderer()
        return [
            t.get_text()
            for t in figure.axes[0].texts
            if any(t.get_window_extent(renderer).overlaps(m) for m in markers)
        ]

    assert covered(plot_region(region)) == []
    monkeypatch.setattr(plot, "_drop_overprinted", lambda figure, texts: None)
    assert covered(plot_region(region)) != [], "the map no longer puts a label on the marker"


def test_no_boundary_label_hides_under_the_legend(sadegh_hrcl_map):
    """The legend is drawn over the cells: a label beneath it (HRCL's F_v_pd, at F_v = 0 in
    the legend's corner) cannot be read, so it is dropped like an overprinted one."""
    figure = plot_region(sadegh_hrcl_map)
    renderer = figure.canvas.get_renderer()
    (ax,) = figure.axes
    legend = ax.get_legend().get_window_extent(renderer)
    assert ax.texts
    for text in ax.texts:
        assert not text.get_window_extent(renderer).overlaps(legend), text.get_text()
