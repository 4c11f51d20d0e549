"""What a report keeps in the user's cache: drawn equations and figures, property checks.

Each entry is named by the SHA-256 of everything its drawing (or check)
depends on (:func:`cached_value`): the equations by their LaTeX and the
drawing code (:func:`cached_equation`), the simulation figures by the hash of
the result they draw (:func:`cached_figures`; SVG only, with their text as
text: :func:`svg_document`), the region figures by the hash of the map
(:func:`cached_region_figure`) and the property checks by the model file
(:func:`cached_properties`).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import io
import json
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from verify.model.files import file_sha256
from verify.properties import (
    PropertyReport,
    PropertyResult,
    ResidualEntry,
    check_properties,
)
from verify.properties import fingerprint as properties_fingerprint
from verify.report.equations import MATH_SIZE, render_svg

if TYPE_CHECKING:
    from verify.model.symbolic import RobotModel
    from verify.region import RegionMap
    from verify.simulate import SimulationResult

__all__ = [
    "EQUATION_FOLDER",
    "FIGURE_FOLDER",
    "PROPERTY_FOLDER",
    "TOOLKIT",
    "cached_equation",
    "cached_figures",
    "cached_properties",
    "cached_region_figure",
    "cached_value",
    "svg_document",
]

TOOLKIT = "verify"

EQUATION_FOLDER = "equations"
"""Subfolder of the user's cache (:func:`verify.cache.cache_dir`) keeping drawn equations."""


@functools.cache
def _renderer_fingerprint() -> str:
    """What a drawing depends on besides its LaTeX: the drawing code and matplotlib's version."""
    import matplotlib

    from verify.cache import source_digest
    from verify.report import equations

    return source_digest([Path(equations.__file__)], matplotlib.__version__)


def cached_value(folder: str, parts: dict[str, Any], draw: Callable[[], Any]) -> Any:
    """``draw()``'s JSON-typed result, kept in the user's cache under the hash of ``parts``.

    Each entry is named by the SHA-256 of ``parts`` (everything the drawing
    depends on), with its digest recorded beside it and compared before it is
    read, and is stored only when it reads back equal
    (:func:`verify.cache.stored_value`); a missing or mismatching entry is
    drawn again and rewritten.  With the cache off (``--no-cache``,
    ``VERIFY_NO_CACHE=1``) nothing is read or written.
    """
    from verify.cache import stored_value

    # as JSON reads it back (tuples become lists), so that a stored value compares equal
    return stored_value(folder, parts, lambda: json.loads(json.dumps(draw())), _same, _same)


def _same(value: Any) -> Any:
    return value


def cached_equation(latex: str, size: float = MATH_SIZE) -> tuple[str, float]:
    """:func:`verify.report.equations.render_svg`, kept in the user's cache between runs.

    mathtext parses each formula with pyparsing, a tenth of a second for a
    PUMA inertia entry, and a report draws the same formulas every time.
    Each drawing is an entry named by the SHA-256 of the LaTeX, the size and
    :func:`_renderer_fingerprint` (:func:`cached_value`).

    Parameters
    ----------
    latex : str
    size : float

    Returns
    -------
    (svg, depth)
        As :func:`render_svg`.
    """
    parts = {"latex": latex, "size": float(size), "renderer": _renderer_fingerprint()}
    svg, depth = cached_value(EQUATION_FOLDER, parts, lambda: list(render_svg(latex, size)))
    return svg, float(depth)


FIGURE_FOLDER = "figures"
"""Subfolder of the user's cache keeping the drawn simulation figures."""


@functools.cache
def _drawing_fingerprint(drawing: str) -> str:
    """What a figure depends on besides what it draws: the drawing code (the source file
    ``drawing``), the SVG writer and matplotlib's version."""
    import matplotlib

    from verify.cache import source_digest

    return source_digest([Path(drawing), Path(__file__)], matplotlib.__version__)


def _result_digest(result: SimulationResult) -> str:
    """SHA-256 of everything of a simulation result a figure may show (not its seconds)."""
    digest = hashlib.sha256()
    parts = result.to_json()
    parts.pop("seconds", None)
    head = {"json": parts, "title": result.title, "joints": list(result.joints)}
    digest.update(json.dumps(head, sort_keys=True, default=str).encode())
    digest.update(np.ascontiguousarray(result.times, dtype=float).tobytes())
    for trial in result.trials:
        digest.update(f"trial {trial.k}".encode())
        for name in sorted(trial.signals):
            array = np.ascontiguousarray(trial.signals[name], dtype=float)
            digest.update(f"{name} {array.shape}".encode() + array.tobytes())
    return digest.hexdigest()


def cached_figures(result: SimulationResult) -> list[tuple[str, str]]:
    """The simulation's figures as SVG documents, ``(name, svg)`` in plot's order, kept in the
    user's cache between runs (:func:`cached_value`, keyed by :func:`_result_digest`).

    matplotlib takes seconds to draw and write a report's figures, and a
    simulation gives the same numbers every time its inputs are the same.
    """
    from verify.simulate import plots

    def draw() -> list[list[str]]:
        return [[n, svg_document(f).decode()] for n, f in plots.figures(result).items()]

    parts = {"result": _result_digest(result), "renderer": _drawing_fingerprint(plots.__file__)}
    return [(name, svg) for name, svg in cached_value(FIGURE_FOLDER, parts, draw)]


def cached_region_figure(region: RegionMap) -> str:
    """:func:`verify.region.plot_region` as an SVG document (:func:`svg_document`), kept in the
    user's cache by the hash of the map's JSON (what it draws; not its seconds) and of the
    drawing code: a report draws its theorems' maps again each time, half a second for
    sadegh-scara's four."""
    from verify.region import plot as regions

    data = region.to_json()
    data.pop("seconds")
    drawn = hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()
    parts = {"region": drawn, "renderer": _drawing_fingerprint(regions.__file__)}
    return cached_value(
        FIGURE_FOLDER, parts, lambda: svg_document(regions.plot_region(region)).decode()
    )


def svg_document(figure) -> bytes:
    """A matplotlib figure as an SVG document with its text kept as text.

    With ``svg.fonttype: none`` a label is one ``<text>`` element set in the
    page's fonts (DejaVu Sans, matplotlib's default, or the reader's sans-serif)
    instead of one outline per glyph: WeasyPrint lays out and paints a
    figure several times faster, and the text stays selectable.  The
    equations keep their outlines: mathtext's STIX fonts are not installed
    system-wide, and the formulas must look the same everywhere.
    """
    import matplotlib

    from verify.simulate.plots import SAVE_OPTIONS

    buffer = io.BytesIO()
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": TOOLKIT}):
        figure.savefig(buffer, format="svg", metadata={"Date": None}, **SAVE_OPTIONS)
    return buffer.getvalue()


PROPERTY_FOLDER = "properties"
"""Subfolder of the user's cache keeping the property checks of model files."""


def cached_properties(model: RobotModel) -> tuple[PropertyReport, bool]:
    """:func:`verify.properties.check_properties` of a model file, kept in the user's cache.

    sympy takes seconds to decide a model's identities (the regressor alone
    is 3 s for the planar arm), and they depend on the model file alone: an
    entry is named by the file's SHA-256, its name, the sampling and
    :func:`verify.properties.fingerprint` (:func:`cached_value`).  A model built in code
    (no file) or from a URDF graph is checked every time.

    Returns
    -------
    (PropertyReport, bool)
        The checks and whether they were read from the cache.
    """
    samples, seed = 2000, 0  # check_properties' defaults, which a report uses
    if model.path is None or model.dynamics is not None:
        return check_properties(model, samples=samples, seed=seed), False
    computed = []

    def check() -> dict[str, Any]:
        computed.append(True)
        report = check_properties(model, samples=samples, seed=seed)
        return {pid: dataclasses.asdict(r) for pid, r in report.properties.items()}

    parts = {
        "model": model.name,
        "file": file_sha256(Path(model.path)),
        "samples": samples,
        "seed": seed,
        "code": properties_fingerprint(),
    }
    stored = cached_value(PROPERTY_FOLDER, parts, check)
    results = {}
    for pid, fields in stored.items():
        largest = tuple(
            ResidualEntry(**{**e, "terms": tuple(e["terms"])}) for e in fields["largest"]
        )
        results[pid] = PropertyResult(**{**fields, "largest": largest})
    return PropertyReport(model.name, results, samples, seed), not computed
