"""The figure of a region map: cells coloured by verdict, each condition's boundary, marks.

The cells are drawn as rectangles (runs of equal cells merged), vector shapes without an
embedded image, so the report's inline SVG fetches and embeds nothing.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from verify.atomic import SHARED, atomic_write
from verify.errors import ArgumentError
from verify.region.codes import FAILS, HOLDS, UNDECIDED
from verify.region.map import RegionMap

__all__ = ["plot_region"]

_COLOURS = {HOLDS: "#b8e0b0", UNDECIDED: "#f5d58a", FAILS: "#f2b5b0"}
_NOTE_WIDTH = 140
"""Characters per line of the footnote (6.5 pt on the 7 in wide figure)."""
_LINES = (
    "#1b5e20",
    "#0d47a1",
    "#6a1b9a",
    "#b71c1c",
    "#e65100",
    "#004d40",
    "#37474f",
    "#827717",
    "#880e4f",
    "#01579b",
    "#3e2723",
    "#33691e",
)
"""A colour per drawn boundary (HRCL draws up to 9); more boundaries than colours are
told apart by their dash pattern."""

_DASHES = ("solid", "dashed", "dotted")

_WHOLE = {HOLDS: "holds", FAILS: "fails", UNDECIDED: "is undecided"}
"""How a condition constant over the whole map is said, by its one verdict."""


def _cell_patches(region: RegionMap):
    """A PatchCollection of the map's cells: rectangles of equal runs, equal rows stacked."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle

    x, y = region.x, region.y
    nx, ny = len(x.values), len(y.values)
    dx, dy = (x.hi - x.lo) / nx, (y.hi - y.lo) / ny

    def runs(row: np.ndarray) -> list[tuple[int, int, int]]:
        edges = np.flatnonzero(np.diff(row)) + 1
        starts, ends = np.r_[0, edges], np.r_[edges, len(row)]
        return [(int(a), int(b), int(row[a])) for a, b in zip(starts, ends, strict=True)]

    patches, colours = [], []
    j = 0
    while j < ny:
        k = j + 1
        while k < ny and np.array_equal(region.verdict[k], region.verdict[j]):
            k += 1
        for a, b, code in runs(region.verdict[j]):
            patches.append(Rectangle((x.lo + a * dx, y.lo + j * dy), (b - a) * dx, (k - j) * dy))
            colours.append(_COLOURS[code])
        j = k
    return PatchCollection(patches, facecolors=colours, edgecolors=colours, linewidths=0.3)


def _drop_overprinted(figure, texts) -> None:
    """Remove each boundary label that would print over an earlier one, a marker or the legend.

    Boundaries of several conditions often coincide (HRCL's split_exists, F_v1_positive and
    lambda_v_positive switch together) and their inline labels then overprint; the legend
    names every boundary by its colour, so a label that cannot be read is dropped instead.
    """
    figure.canvas.draw()  # the constrained layout settles the axes first
    renderer = figure.canvas.get_renderer()
    markers = [
        line.get_window_extent(renderer)
        for ax in figure.axes
        for line in ax.get_lines()
        if line.get_marker() not in (None, "None", "")
    ]
    # the legend is drawn over the cells, so a label under it is hidden as well
    markers += [
        ax.get_legend().get_window_extent(renderer) for ax in figure.axes if ax.get_legend()
    ]
    kept = []
    for text in texts:
        box = text.get_window_extent(renderer)
        if any(box.overlaps(other) for other in [*kept, *markers]):
            text.remove()
        else:
            kept.append(box)


def plot_region(
    region: RegionMap, path: str | Path | None = None, *, dpi: int = 120, replace: bool = True
):
    """Draw a map: cells coloured by verdict, each condition's boundary labelled, marks.

    Parameters
    ----------
    region : RegionMap
    path : str or Path, optional
        ``.svg`` or ``.png``; without it the matplotlib Figure is returned unsaved.
        Missing folders are created.
    dpi : int
    replace : bool
        Replace an existing file (default); without, an existing one is refused.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    figure = Figure(figsize=(7.0, 5.2), layout="constrained")
    FigureCanvasAgg(figure)
    ax = figure.subplots()
    x, y = region.x, region.y
    # the cells as rectangles (runs of equal cells merged), vector shapes without an embedded
    # image, so the report's inline SVG fetches and embeds nothing
    ax.add_collection(_cell_patches(region))
    handles = [
        Patch(color=_COLOURS[HOLDS], label="the theorem holds"),
        Patch(color=_COLOURS[UNDECIDED], label="undecided"),
        Patch(color=_COLOURS[FAILS], label="a condition or assumption fails"),
    ]
    xx, yy = np.meshgrid(x.floats, y.floats)
    constant = []
    labels = []
    for cid, grid in region.conditions.items():
        mask = (grid == HOLDS).astype(float)
        if mask.min() == mask.max():
            verdicts = set(np.unique(grid).tolist())
            said = _WHOLE[verdicts.pop()] if len(verdicts) == 1 else "fails or is undecided"
            constant.append(f"{cid} {said}")
            continue
        k = len(labels)
        colour, dash = _LINES[k % len(_LINES)], _DASHES[k // len(_LINES) % len(_DASHES)]
        lines = ax.contour(
            xx, yy, mask, levels=[0.5], colors=[colour], linewidths=1.4, linestyles=[dash]
        )
        labels.append(ax.clabel(lines, fmt={0.5: cid}, fontsize=7, inline=True))
        handles.append(Line2D([], [], color=colour, ls=dash, label=f"boundary of {cid}"))
    notes = []
    for name, marker in (("case", "X"), ("tuned", "*")):
        if name not in region.marks:
            continue
        mark = region.marks[name]
        notes.append(f"{name} gains: {region.mark_text(name)}")
        if mark.off_map:
            continue  # the cell at their coordinates is not their controller
        ax.plot(*([v] for v in mark.at), marker=marker, color="black", markersize=10, ls="none")
        handles.append(
            Line2D(
                [],
                [],
                marker=marker,
                color="black",
                linestyle="none",
                label=f"{name} gains ({mark.verdict})",
            )
        )
    ax.set_xlim(x.lo, x.hi)
    ax.set_ylim(y.lo, y.hi)
    ax.set_xlabel(x.label)
    ax.set_ylabel(y.label)
    ax.set_title(f"{region.theorem} on {region.case}", fontsize=9)
    failing = [f"{a} {v}" for a, v in region.assumptions.items() if v != "holds"]
    if region.ties:
        notes.append(f"ties of the law imposed at every cell: {'; '.join(region.ties)}")
    if region.reading:
        notes.append(f"reading of record: {region.reading}")
    if failing:
        notes.append(
            f"assumptions not holding (independent of the gains, in every cell's verdict): "
            f"{', '.join(failing)}"
        )
    if constant:
        notes.append("over the whole map: " + "; ".join(constant))
    if notes:
        # wrapped: a line the figure's width cuts is lost (the off-map reasons are long)
        lines = [textwrap.fill(n, _NOTE_WIDTH, subsequent_indent="  ") for n in notes]
        figure.supxlabel("\n".join(lines), fontsize=6.5, x=0.01, ha="left")
    ax.legend(handles=handles, fontsize=7, loc="upper left", framealpha=0.85)
    _drop_overprinted(figure, [t for texts in labels for t in texts])
    if path is not None:
        target = Path(path)
        if target.suffix not in (".svg", ".png"):
            raise ArgumentError("path", "the figure must be a .svg or .png file")
        metadata = {"Date": None} if target.suffix == ".svg" else None
        atomic_write(
            target,
            lambda stream: figure.savefig(
                stream, format=target.suffix[1:], dpi=dpi, metadata=metadata
            ),
            mode=SHARED,
            field="path",
            parents=True,
            replace=replace,
        )
    return figure
