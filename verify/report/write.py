"""Write reports to disk, atomically, as HTML and as PDF.

Every file goes through the project's one atomic writer
(:func:`verify.atomic.atomic_write`, mode 0644: reports are meant to be
shared), so a run that fails (an exception while rendering, a full disk,
an interrupt) leaves the previous report, or nothing, but never a
truncated one, and an unwritable target is one InputError naming it.

The PDF is printed from the same document with each inline picture (the
equations and figures, ``<svg class="math">`` and ``<svg class="figure">``)
handed to WeasyPrint as an image of the same SVG (:func:`printable_html`):
inline, every element of every picture is part of the page's DOM and goes
through the CSS cascade, which took half of the layout time of a PUMA
report; as images they are parsed as SVG only and drawn the same.  WeasyPrint
fetches each image's SVG document from a table (:func:`printable_document`)
rather than reading it out of a ``data:`` URL in the HTML: the same bytes, the
same PDF, without its HTML parser reading them base64-encoded first.

An equation is handed over flattened (:func:`flat_equation`): matplotlib
writes each glyph once as a path and places it with a ``<use>`` and a
transform, and WeasyPrint resolves, cascades and transforms every such
use, which was most of the time it spent painting a PUMA report's
equations (6.7 of 15.6 s).  The flat form is the same outlines with the
transforms applied, gathered into a few paths whose pieces never overlap,
so that it fills exactly the same area under any fill rule; it stays
vector.  A figure is handed over lean (:func:`lean_figure`): the same
drawing without the id-only groups matplotlib wraps around every tick and
label, and with its tick marks as paths rather than uses (5,548 groups and
1,157 uses in a SCARA report's 28 figures; the same pixels).  In print, the
facts tables are laid out fixed (the stylesheet), which gives them the
columns the automatic layout would, without measuring every value.

What the pictures cost now is WeasyPrint's own drawing, in proportion to what
they show (``benchmarks/bench_pdf.py --pictures``): about 10 us of CPU per
path segment, and, as it lays out and places each letter of an SVG text
alone, about 0.06 ms per letter and 0.3 ms per text element.  There is little
left to remove without changing the drawing: matplotlib already drops the
vertices of a line that move it by less than 1/9 of the figure's unit (a
point), so that dropping those that move it by less than 0.01 would remove 376
of the 21,144 segments of a UR5 report's figures, and writing their
coordinates to three decimals instead of six saves 3% of a figure's time.
"""

from __future__ import annotations

import base64
import functools
import gc
import hashlib
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from verify.atomic import OUTPUT_FOLDER, SHARED, atomic_write
from verify.report.build import Report
from verify.report.cached import cached_value

if TYPE_CHECKING:
    import xml.etree.ElementTree as ET

__all__ = [
    "DEFAULT_FOLDER",
    "printable_document",
    "printable_html",
    "report_paths",
    "write_html",
    "write_pdf",
]

DEFAULT_FOLDER = OUTPUT_FOLDER
"""Where reports go when no file is named, relative to the current directory."""


_PICTURE = re.compile(r'<svg class="(math|figure)"([^>]*)>(.*?)</svg>', re.DOTALL)
_ATTRIBUTE = re.compile(r'\s([A-Za-z:-]+)="([^"]*)"')


_TRANSFORM = re.compile(r"\s*(translate|scale)\(([^)]*)\)")
_SEGMENT = re.compile(r"([MLQCz])([^MLQCz]*)")
_PATH_DATA = re.compile(r"[MLQCz0-9eE.+\-\s]*")
_FLAT_TAGS = {"g", "defs", "path", "use"}
_FLAT_ATTRIBUTES = {"id", "d", "href", "transform"}
_IDENTITY = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)
Affine = tuple[float, float, float, float, float, float]


def _compose(p: Affine, q: Affine) -> Affine:
    """The affine map ``p`` after ``q`` (SVG's ``matrix(a b c d e f)`` order)."""
    a, b, c, d, e, f = p
    qa, qb, qc, qd, qe, qf = q
    return (
        a * qa + c * qb,
        b * qa + d * qb,
        a * qc + c * qd,
        b * qc + d * qd,
        a * qe + c * qf + e,
        b * qe + d * qf + f,
    )


def _affine(text: str | None) -> Affine | None:
    """An SVG transform list of translations and scalings; None for anything else."""
    matrix = _IDENTITY
    rest = text or ""
    while rest.strip():
        match = _TRANSFORM.match(rest)
        if match is None:
            return None
        values = [float(v) for v in match.group(2).replace(",", " ").split()]
        if not 1 <= len(values) <= 2:
            return None
        if match.group(1) == "translate":
            step = (1.0, 0.0, 0.0, 1.0, values[0], values[1] if len(values) == 2 else 0.0)
        else:
            step = (values[0], 0.0, 0.0, values[-1], 0.0, 0.0)
        matrix = _compose(matrix, step)
        rest = rest[match.end() :]
    return matrix


def _outline(
    d: str, m: Affine, digits: int = 2
) -> tuple[str, tuple[float, float, float, float]] | None:
    """Path data with ``m`` applied, and the box of its points; None for other commands."""
    if not _PATH_DATA.fullmatch(d):
        return None  # a command other than M, L, Q, C, z
    a, b, c, dd, e, f = m
    parts, xs, ys = [], [], []
    for letter, args in _SEGMENT.findall(d):
        values = [float(v) for v in args.split()]
        if len(values) % 2 or (letter == "z") != (not values):
            return None
        parts.append(letter)
        for x, y in zip(values[::2], values[1::2], strict=True):
            px, py = a * x + c * y + e, b * x + dd * y + f
            xs.append(px)
            ys.append(py)
            parts.append(f"{px:.{digits}f} {py:.{digits}f}")
    if not xs:
        return "", (0.0, 0.0, 0.0, 0.0)
    return " ".join(parts), (min(xs), min(ys), max(xs), max(ys))


def flat_equation(body: str) -> str | None:
    """An equation's SVG content (as :func:`verify.report.equations.render_svg` draws it)
    with every glyph placed: ``<path>`` elements only, no ``<use>`` and no transform.

    Each glyph outline and rule of the formula becomes path data with its
    transforms applied (to 0.01 of the picture's unit, a hundredth of a
    point), and they are gathered greedily into paths in which no two pieces'
    boxes of control points intersect: pieces that cannot touch fill the same
    area together as apart, whatever the winding of their contours.

    Parameters
    ----------
    body : str
        The children of the ``<svg class="math">`` element.

    Returns
    -------
    str or None
        The flat content, or None when the picture holds anything other than
        groups, glyph definitions, uses and paths of M, L, Q, C, z placed by
        translations and scalings (it is then printed as it is).
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(f"<g>{body}</g>")
    except ET.ParseError:
        return None
    glyphs: dict[str, tuple[str, Affine]] = {}
    for element in root.iter():
        if element.tag not in _FLAT_TAGS or set(element.attrib) - _FLAT_ATTRIBUTES:
            return None
        if element.tag == "path" and element.get("id"):
            own = _affine(element.get("transform"))
            if own is None:
                return None
            glyphs[element.get("id")] = (element.get("d") or "", own)
    pieces: list[tuple[str, tuple[float, float, float, float]]] = []

    def place(element, outer: Affine, in_defs: bool) -> bool:
        own = _affine(element.get("transform"))
        if own is None:
            return False
        m = _compose(outer, own)
        in_defs = in_defs or element.tag == "defs"
        if element.tag == "use":
            glyph = glyphs.get((element.get("href") or "").removeprefix("#"))
            if glyph is None:
                return False
            piece = _outline(glyph[0], _compose(m, glyph[1]))
        elif element.tag == "path" and not in_defs:
            piece = _outline(element.get("d") or "", m)
        else:
            return all(place(child, m, in_defs) for child in element)
        if piece is None:
            return False
        if piece[0]:
            pieces.append(piece)
        return True

    if not place(root, _IDENTITY, False):
        return None
    paths: list[tuple[list[str], list[tuple[float, float, float, float]]]] = []
    for data, box in pieces:
        for datas, boxes in paths:
            if not any(_meet(box, other) for other in boxes):
                datas.append(data)
                boxes.append(box)
                break
        else:
            paths.append(([data], [box]))
    return "".join(f'<path d="{" ".join(datas)}"/>' for datas, _ in paths)


# presentation properties that a <use> hands down to what it references (all inherited ones),
# so that the use can become the referenced path itself; anything else (opacity, clip-path,
# transform, width...) keeps the <use>
_INHERITED = {
    "fill",
    "fill-opacity",
    "fill-rule",
    "stroke",
    "stroke-width",
    "stroke-opacity",
    "stroke-linecap",
    "stroke-linejoin",
    "stroke-miterlimit",
    "stroke-dasharray",
    "stroke-dashoffset",
}
_REFERENCE = re.compile(r'(?:href="#|url\(#)([^")]+)')
_NO_ROTATION = re.compile(r"rotate\(-?0(?:\.0*)?(?:[ ,][^)]*)?\)")
_SEGMENT_ONLY = re.compile(r"M [^A-Za-z]+ L [^A-Za-z]+")
# what a path of several subpaths paints as its subpaths would one after the other, given the
# same values: properties of the whole path (a transform, a clip) or of each stroke and fill
_JOINABLE = (_INHERITED - {"fill-opacity", "stroke-opacity", "fill-rule"}) | {
    "transform",
    "clip-path",
}


def _paints_alike(a: ET.Element, b: ET.Element) -> bool:
    """Whether two sibling paths, drawn one after the other, paint what one path of both
    paints: the same properties, opaque, and no stroke of one that the other's fill could
    cover (no stroke, no fill, the same colour for both, or two straight segments, which
    have no inside to fill).  A property a path does not set is inherited, so unknown."""
    if a.tag != "path" or b.tag != "path" or len(a) or len(b):
        return False
    keys = set(a.attrib) - {"d"}
    if keys != set(b.attrib) - {"d"} or not keys <= _JOINABLE:
        return False
    if any(a.get(k) != b.get(k) for k in keys):
        return False
    fill, stroke = a.get("fill"), a.get("stroke")
    return (
        fill == "none"
        or stroke == "none"
        or (fill is not None and fill == stroke)
        or all(_SEGMENT_ONLY.fullmatch((e.get("d") or "").strip()) for e in (a, b))
    )


def _joined(elements: list[ET.Element], copies: set[int]) -> list[ET.Element]:
    """Runs of sibling copies of a path (``copies``: the ``id()`` of each inlined ``<use>``)
    that paint alike (:func:`_paints_alike`), as one path each: WeasyPrint's cost is per
    element, and a figure's tick marks and markers are hundreds.  Copies only: where the
    strokes of two lines cross, one path of both paints its anti-aliased edge once, two
    paths twice (4 SCARA pages differed by up to 81 of 255 in 50 pixels at 150 dpi)."""
    out: list[ET.Element] = []
    for element in elements:
        joins = out and id(out[-1]) in copies and id(element) in copies
        if joins and _paints_alike(out[-1], element):
            out[-1].set("d", f"{out[-1].get('d')} {element.get('d')}")
        else:
            out.append(element)
    return out


def lean_figure(body: str) -> str | None:
    """A figure's SVG content (as matplotlib writes it) with the same drawing in fewer nodes.

    WeasyPrint handles every element of a picture, a group included, with a
    saved and restored graphics state, a transform, a cascade of attributes
    and a selector match; matplotlib wraps each tick, label and line in
    groups of their own (5,500 groups in the 28 figures of a SCARA report),
    that carry nothing but an id.  Here:

    * ids nothing refers to are dropped, and a group left without attributes
      is replaced by its children (it sets nothing they could inherit);
    * a ``<use>`` of a path (the tick marks, markers) that sets only ``x``,
      ``y`` and inherited presentation properties becomes that path, moved by
      ``x, y`` (to six decimals, as matplotlib writes its coordinates: at two,
      as :func:`flat_equation` rounds, 1-4 pixels of 5 SCARA pages differed at
      60 dpi),
      with the use's properties under the path's own, as SVG inherits them;
    * definitions nothing refers to any more are dropped, and the identity
      rotation ``rotate(-0 x y)`` matplotlib puts on every label;
    * sibling copies of a path that paint the same as one path
      (:func:`_paints_alike`: a line's markers, an axis's tick marks) become
      one path;
    * whitespace between elements, outside text, is dropped.

    ``body`` is the children of the ``<svg class="figure">`` element; the
    result is the lean content, or None when it does not parse as XML (it is
    then printed as it is).
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(f"<g>{body}</g>")
    except ET.ParseError:
        return None
    paths = {e.get("id"): e for e in root.iter("path") if e.get("id")}
    copies: set[int] = set()

    def inlined(use: ET.Element) -> ET.Element | None:
        target = paths.get((use.get("href") or "").removeprefix("#"))
        if target is None or "transform" in target.attrib or len(target):
            return None
        own = set(use.attrib) - {"href", "x", "y", "id"}
        if own - _INHERITED:
            return None
        try:
            x, y = float(use.get("x") or 0), float(use.get("y") or 0)
        except ValueError:
            return None
        moved = _outline(target.get("d") or "", (1.0, 0.0, 0.0, 1.0, x, y), 6)
        if moved is None:
            return None
        attributes = {k: use.get(k) for k in own}
        attributes |= {k: v for k, v in target.attrib.items() if k != "id"}
        attributes["d"] = moved[0]
        copy = ET.Element("path", attributes)
        copies.add(id(copy))
        return copy

    def lean(element: ET.Element) -> None:
        children = []
        for child in element:
            if child.tag == "use" and (path := inlined(child)) is not None:
                child = path
            if child.tag != "text":
                lean(child)
            children.append(child)
        element[:] = children

    lean(root)
    referenced = set(_REFERENCE.findall(ET.tostring(root, encoding="unicode")))

    def prune(element: ET.Element, defined: bool) -> list[ET.Element]:
        """What ``element`` becomes: itself, its children, or nothing (``defined``: it is a
        child of ``<defs>``, drawn only where it is referenced)."""
        if element.get("id") not in referenced:
            element.attrib.pop("id", None)
            if defined:
                return []
        if element.tag == "text":
            if _NO_ROTATION.fullmatch(element.get("transform", "")):
                del element.attrib["transform"]
            element.tail = None
            return [element]
        kept = [e for child in element for e in prune(child, element.tag == "defs")]
        element[:] = _joined(kept, copies)
        element.text = element.tail = None
        if element.tag == "defs" and not len(element):
            return []
        if element.tag == "g" and not element.attrib:
            return list(element)
        return [element]

    return "".join(ET.tostring(e, encoding="unicode") for e in _joined(prune(root, False), copies))


def _meet(p: tuple[float, ...], q: tuple[float, ...]) -> bool:
    """Whether two boxes (x0, y0, x1, y1) intersect or touch."""
    return p[0] <= q[2] and q[0] <= p[2] and p[1] <= q[3] and q[1] <= p[3]


PRINTABLE_FOLDER = "printable"
"""Subfolder of the user's cache keeping the pictures as they are printed (flat or lean)."""


@functools.cache
def _printer_fingerprint() -> str:
    from verify.cache import source_digest

    return source_digest([Path(__file__)])


def _printable(kind: str, body: str) -> str:
    """A picture's content as it is printed (:func:`flat_equation`, :func:`lean_figure`), kept
    in the user's cache by the hash of the content and of this module (half a second of a
    SCARA report's 237 pictures; :func:`verify.report.cached.cached_value`)."""
    lean = flat_equation if kind == "math" else lean_figure
    parts = {
        "kind": kind,
        "body": hashlib.sha256(body.encode()).hexdigest(),
        "code": _printer_fingerprint(),
    }
    return cached_value(PRINTABLE_FOLDER, parts, lambda: lean(body)) or body


def _as_image(match: re.Match[str], source: Callable[[bytes], str]) -> str:
    """The ``<img>`` that prints a picture; ``source(document)`` is the URL of its SVG bytes."""
    kind, head, body = match.groups()
    body = _printable(kind, body)
    attributes = dict(_ATTRIBUTE.findall(head))
    width, height = attributes.pop("width"), attributes.pop("height")
    style = attributes.pop("style", "")
    label = attributes.pop("aria-label", "")
    attributes.pop("role", None)
    # the picture's own size in points (its viewBox), its size on the page set on the image
    _, _, box_width, box_height = attributes["viewBox"].split()
    rest = "".join(f' {k}="{v}"' for k, v in attributes.items())
    document = (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{box_width}pt" '
        f'height="{box_height}pt"{rest}>{body}</svg>'
    ).encode()
    if kind == "math":
        style = f"width: {width}; height: {height}; {style}"
    return f'<img class="{kind}" style="{style}" alt="{label}" src="{source(document)}">'


def _data_url(document: bytes) -> str:
    return "data:image/svg+xml;base64," + base64.b64encode(document).decode("ascii")


def printable_html(html: str) -> str:
    """The report's document as WeasyPrint prints it: inline pictures become SVG images.

    Parameters
    ----------
    html : str
        :attr:`Report.html`, whose pictures :func:`verify.report.svg.inline_svg`
        wrote (attributes double-quoted, no nested ``<svg>``).

    Returns
    -------
    str
        The same document with each ``<svg class="math">`` and
        ``<svg class="figure">`` an ``<img>`` of a ``data:`` URL holding that
        picture as a standalone SVG document (nothing is fetched), of the
        same size and baseline, its accessible name as the ``alt`` text.
        :func:`write_pdf` prints the same images, handed over by
        :func:`printable_document` instead of in ``data:`` URLs.
    """
    return _PICTURE.sub(lambda match: _as_image(match, _data_url), html)


PICTURE_SCHEME = "verify-picture"
"""The URL scheme of the pictures :func:`printable_document` hands to WeasyPrint."""


def printable_document(html: str) -> tuple[str, dict[str, bytes]]:
    """:func:`printable_html` with each picture's SVG document kept apart, named by a URL.

    A ``data:`` URL puts the picture's bytes, base64-encoded, in the HTML
    that WeasyPrint's parser reads character by character: 1.3 of the 1.4 MB
    of a UR5 report, a twentieth of the CPU time of its print.  Here each
    image's ``src`` is ``verify-picture:N`` instead, and WeasyPrint fetches
    the document from the returned table (:func:`write_pdf`); the same bytes
    are drawn, so the PDF is the same, byte for byte.  Identical pictures
    share one URL, which WeasyPrint loads once.

    Parameters
    ----------
    html : str
        As for :func:`printable_html`.

    Returns
    -------
    (str, dict of str to bytes)
        The document, and the SVG document of each picture URL in it.
    """
    pictures: dict[bytes, str] = {}

    def source(document: bytes) -> str:
        return pictures.setdefault(document, f"{PICTURE_SCHEME}:{len(pictures)}")

    document = _PICTURE.sub(lambda match: _as_image(match, source), html)
    return document, {url: picture for picture, url in pictures.items()}


def _picture_fetcher(pictures: dict[str, bytes]):
    """A WeasyPrint URL fetcher that serves ``pictures`` and nothing else.

    A report is self-contained: its pictures are all it refers to.  Any other
    URL (one a case's text might smuggle in) is refused rather than fetched
    from the network or the file system; WeasyPrint then leaves it out.
    """
    from weasyprint.urls import URLFetcher, URLFetcherResponse

    class Fetcher(URLFetcher):
        def fetch(self, url, headers=None):
            picture = pictures.get(url)
            if picture is None:
                raise ValueError(f"a report fetches nothing but its own pictures, not {url[:80]}")
            return URLFetcherResponse(url, picture, {"Content-Type": "image/svg+xml"})

    return Fetcher()


def write_html(report: Report, path: str | os.PathLike[str], *, replace: bool = True) -> Path:
    """Write the report's self-contained HTML document, creating missing folders.

    Parameters
    ----------
    report : Report
    path : path
    replace : bool
        Replace an existing file (default); without, an existing one is refused.

    Returns
    -------
    pathlib.Path
    """
    data = report.html.encode("utf-8")
    return atomic_write(path, data, mode=SHARED, field="--html", parents=True, replace=replace)


def write_pdf(report: Report, path: str | os.PathLike[str], *, replace: bool = True) -> Path:
    """Print the report's HTML document to PDF with WeasyPrint (arguments as :func:`write_html`).

    Returns
    -------
    pathlib.Path
    """
    # imported here: WeasyPrint loads Pango when imported, which only the PDF needs
    import weasyprint

    # WeasyPrint makes a few hundred thousand objects that live until the PDF is written
    # (boxes, styles, text layouts), and Python's cyclic collector scans them again and again
    # as they pile up: a tenth of the CPU of a 34-page report.  It is paused while printing
    # (the garbage it would find meanwhile is a few MB) and resumed after.
    collecting = gc.isenabled()
    gc.disable()
    try:
        html, pictures = printable_document(report.html)
        fetcher = _picture_fetcher(pictures)
        document = weasyprint.HTML(string=html, url_fetcher=fetcher).render()
        return atomic_write(
            path,
            lambda stream: document.write_pdf(stream),
            mode=SHARED,
            field="--pdf",
            parents=True,
            replace=replace,
        )
    finally:
        if collecting:
            gc.enable()


def report_paths(
    case_name: str,
    html: str | os.PathLike[str] | None = None,
    pdf: str | os.PathLike[str] | None = None,
) -> tuple[Path | None, Path | None]:
    """Where ``verify report`` writes: the files named, or both under ``reports/``.

    Parameters
    ----------
    case_name : str
    html, pdf : path, optional
        ``--html FILE`` and ``--pdf FILE``.

    Returns
    -------
    (html_path, pdf_path)
        With neither given, ``reports/CASE.html`` and ``reports/CASE.pdf``
        (relative to the current directory); otherwise the given ones, the
        other None.
    """
    if html is None and pdf is None:
        return DEFAULT_FOLDER / f"{case_name}.html", DEFAULT_FOLDER / f"{case_name}.pdf"
    return (
        Path(html) if html is not None else None,
        Path(pdf) if pdf is not None else None,
    )
