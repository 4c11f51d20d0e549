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
report; as images they are parsed as SVG only and drawn the same.
"""

from __future__ import annotations

import base64
import os
import re
from pathlib import Path

from verify.atomic import SHARED, atomic_write
from verify.case import bundled_cases, load_case
from verify.model.files import file_sha256
from verify.progress import Progress
from verify.properties import PropertyReport, check_properties
from verify.report.build import Report, build_report

__all__ = [
    "DEFAULT_FOLDER",
    "printable_html",
    "report_paths",
    "write_bundled_reports",
    "write_html",
    "write_pdf",
]

DEFAULT_FOLDER = Path("reports")
"""Where reports go when no file is named, relative to the current directory."""


_PICTURE = re.compile(r'<svg class="(math|figure)"([^>]*)>(.*?)</svg>', re.DOTALL)
_ATTRIBUTE = re.compile(r'\s([A-Za-z:-]+)="([^"]*)"')


def _as_image(match: re.Match[str]) -> str:
    kind, head, body = match.groups()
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
    )
    source = "data:image/svg+xml;base64," + base64.b64encode(document.encode()).decode("ascii")
    if kind == "math":
        style = f"width: {width}; height: {height}; {style}"
    return f'<img class="{kind}" style="{style}" alt="{label}" src="{source}">'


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
    """
    return _PICTURE.sub(_as_image, html)


def write_html(report: Report, path: str | os.PathLike[str]) -> Path:
    """Write the report's self-contained HTML document.

    Parameters
    ----------
    report : Report
    path : path

    Returns
    -------
    pathlib.Path
    """
    data = report.html.encode("utf-8")
    return atomic_write(path, data, mode=SHARED, field="--html", parents=True)


def write_pdf(report: Report, path: str | os.PathLike[str]) -> Path:
    """Print the report's HTML document to PDF with WeasyPrint.

    Parameters
    ----------
    report : Report
    path : path

    Returns
    -------
    pathlib.Path
    """
    # imported here: WeasyPrint loads Pango when imported, which only the PDF needs
    import weasyprint

    document = weasyprint.HTML(string=printable_html(report.html)).render()
    return atomic_write(
        path, lambda stream: document.write_pdf(stream), mode=SHARED, field="--pdf", parents=True
    )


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


def write_bundled_reports(
    folder: str | os.PathLike[str] = DEFAULT_FOLDER,
    *,
    simulate: bool | None = None,
    command: str | None = None,
    pdf: bool = True,
    progress: Progress | None = None,
) -> list[Path]:
    """Regenerate the reports of every bundled case.

    The cases of one model (the four Tayebi cases share ``planar2``) share
    its property checks, which depend on the model alone: they are run once
    per model file.

    Parameters
    ----------
    folder : path
        Default ``reports/`` of the current directory.
    simulate : bool, optional
        As for :func:`build_report` (default: the cases with a ``[simulation]`` table).
    command : str, optional
        The command line recorded in each report.
    pdf : bool
        Write the PDF beside the HTML (default True).
    progress : verify.progress.Progress, optional
        Where each case's stages are shown.

    Returns
    -------
    list of pathlib.Path
        The files written, HTML then PDF for each case in name order.
    """
    progress = Progress(quiet=True) if progress is None else progress
    folder = Path(folder)
    written = []
    checked: dict[tuple[str, str | None], PropertyReport] = {}
    for name in bundled_cases():
        case = load_case(name)
        model = case.model
        # the model file's bytes and name: a case cannot change what its model's properties are
        key = (model.name, file_sha256(Path(model.path)) if model.path is not None else None)
        if key not in checked:
            progress.stage(f"{name}: property checks of {model.name}")
            checked[key] = check_properties(model)
        report = build_report(
            case,
            simulate=simulate,
            command=command,
            properties=checked[key],
            progress=progress,
        )
        written.append(write_html(report, folder / f"{name}.html"))
        if pdf:
            progress.stage(f"{name}: print the PDF")
            written.append(write_pdf(report, folder / f"{name}.pdf"))
    return written
