"""verify.region.plot: the figure of a map, as PNG and as SVG."""

from __future__ import annotations

import pytest

from verify.errors import ArgumentError
from verify.region import plot_region, region_map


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
