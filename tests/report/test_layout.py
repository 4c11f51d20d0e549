"""The printed pages: no table, picture or line of text runs past its page's content box.

A defect of this kind is seen only on the page (the UR5 PDF's trials table ran off the right
edge, its velocity, Lyapunov and rise columns missing; the constants table's last heading
stood 12 pt into the margin on every report).  WeasyPrint's layout tree gives every box's
place, so each printed page is checked box by box: the report of every bundled case, and
one with its simulation, whose trials table is the widest.
"""

from __future__ import annotations

import functools
import itertools
import re
from collections import defaultdict

import pytest

from verify.case import bundled_cases, load_case
from verify.check import check_case
from verify.properties import check_properties
from verify.report import build_report
from verify.report.write import _picture_fetcher, printable_document

SLACK = 0.5
"""Points a box may pass its page's content edge by: below the rounding of the layout."""


@functools.lru_cache(maxsize=4)
def _pages(html: str) -> list:
    """The laid-out pages of a report's HTML, as the PDF prints them (the last few kept)."""
    import weasyprint

    printable, pictures = printable_document(html)
    document = weasyprint.HTML(string=printable, url_fetcher=_picture_fetcher(pictures)).render()
    return document.pages


def overflows(html: str) -> list[str]:
    """Each main-flow table, picture or text line that leaves its page's content box."""
    found = []
    for number, page in enumerate(_pages(html), 1):
        box = page._page_box
        right = box.content_box_x() + box.width
        bottom = box.content_box_y() + box.height
        for root in box.children:
            if type(root).__name__ == "MarginBox":  # the footer's own lines
                continue
            for child in root.descendants():
                if type(child).__name__ not in (
                    "TableBox",
                    "LineBox",
                    "InlineReplacedBox",
                    "BlockReplacedBox",
                ):
                    continue
                past_right = child.position_x + child.margin_width() - right
                past_bottom = child.position_y + child.margin_height() - bottom
                if past_right > SLACK or past_bottom > SLACK:
                    text = " ".join(d.text for d in child.descendants() if getattr(d, "text", None))
                    found.append(
                        f"page {number}: {type(child).__name__} {text[:50]!r} passes the right "
                        f"edge by {past_right:.1f} pt, the foot by {past_bottom:.1f} pt"
                    )
    return found


def lone_rows(html: str) -> list[str]:
    """Each page that holds a single body row of a table that has more than one.

    Widows and orphans count lines, not table rows: tayebi-thm2's last page held one row of
    its trials table, under the repeated heading (issue 28).
    """
    rows = defaultdict(list)  # a table's element -> (page, body rows there), page by page
    for number, page in enumerate(_pages(html), 1):
        for root in page._page_box.children:
            for table in root.descendants():
                if type(table).__name__ == "TableBox":
                    body = [
                        r for group in table.children if not group.is_header for r in group.children
                    ]
                    rows[table.element].append((number, len(body), table.element.get("class")))
    return [
        f"page {number}: 1 of the {sum(n for _, n, _ in pages)} rows of a table ({kind})"
        for pages in rows.values()
        if sum(n for _, n, _ in pages) > 1
        for number, count, kind in pages
        if count == 1
    ]


def _text(box) -> str:
    return " ".join(d.text for d in box.descendants() if getattr(d, "text", None))


def cell_defects(html: str) -> list[str]:
    """Each line of a table cell that runs past the cell, and each number broken mid-digit.

    A long id in a fixed column ran into the next cell's badge ("inertia_positive_definite_
    sampled" by 48 pt) and numbers broke inside ("0.0002" over "44"), issue 28; a list of
    numbers may break after its commas.
    """
    found = []
    for number, page in enumerate(_pages(html), 1):
        for root in page._page_box.children:
            for cell in root.descendants():
                if type(cell).__name__ != "TableCellBox":
                    continue
                right = cell.content_box_x() + cell.width
                lines = [d for d in cell.descendants() if type(d).__name__ == "LineBox"]
                texts = [_text(line) for line in lines]
                for line, text in zip(lines, texts, strict=True):
                    end = max(d.position_x + d.margin_width() for d in line.descendants())
                    if end - right > SLACK:
                        found.append(
                            f"page {number}: {text[:40]!r} passes its cell by {end - right:.1f} pt"
                        )
                if "num" in (cell.element.get("class") or "").split():
                    for before, after in itertools.pairwise(texts):
                        if before[-1:].isdigit() and after[:1] in set("0123456789."):
                            found.append(
                                f"page {number}: {before[-12:]!r} / {after[:12]!r} breaks a number"
                            )
    return found


REPORTS = [("tayebi-thm2", None)]
"""A report with its simulation (trials table and figures); every bundled case's report
without one is checked below."""


@pytest.fixture(scope="module")
def printed(report_of):
    """Function: (case name, simulate) -> the report's HTML, built once for this module."""
    return functools.cache(lambda name, simulate: report_of(name, simulate=simulate).html)


@pytest.mark.parametrize(("name", "simulate"), REPORTS)
def test_every_printed_box_stays_on_its_page(pdf_tools, printed, name, simulate):
    assert overflows(printed(name, simulate)) == []


@pytest.mark.parametrize(("name", "simulate"), REPORTS)
def test_no_page_holds_a_lone_row_of_a_table(pdf_tools, printed, name, simulate):
    assert lone_rows(printed(name, simulate)) == []


@pytest.mark.parametrize(("name", "simulate"), REPORTS)
def test_every_cell_holds_its_text(pdf_tools, printed, name, simulate):
    assert cell_defects(printed(name, simulate)) == []


def test_a_seven_joint_trials_table_fits_the_page(pdf_tools, printed):
    """The trials table of a seven-joint arm: per-joint sups of 7 numbers in two columns."""
    html = printed("tayebi-thm2", None)
    seven = ", ".join(["1.23457e-05"] * 7)
    widened, count = re.subn(
        r'(<tr class="trial[^"]*"><td class="num">\d+</td>)<td class="num">[^<]*</td>'
        r'<td class="num">[^<]*</td>',
        rf'\1<td class="num">{seven}</td><td class="num">{seven}</td>',
        html,
    )
    assert count >= 2
    assert overflows(widened) == []


def _small_check(name: str, checked, shared_cache):
    """A bundled case checked for its report's pages: a URDF arm's constants at the least
    budget (one box each: seconds, not minutes; the pages hold the same tables and figures,
    other digits), a closed-form model's as the other report tests check it.  The URDF
    arms' are the constants tests/test_cli_output.py prints, certified once in the shared
    cache."""
    case = load_case(name)
    if case.model.dynamics is None:
        return checked(name)
    with shared_cache():
        check = check_case(case, budget=1)
    return case, check, check_properties(case.model)


@pytest.mark.parametrize("name", sorted(bundled_cases()))
def test_every_bundled_report_prints_within_its_pages(pdf_tools, checked, shared_cache, name):
    """Each bundled case's report, without its simulation (REPORTS and the trials tables
    above cover the simulation's pages): no box past its page or its cell, no lone row."""
    case, check, properties = _small_check(name, checked, shared_cache)
    html = build_report(case, check=check, properties=properties, simulate=False).html
    assert overflows(html) == []
    assert lone_rows(html) == []
    assert cell_defects(html) == []
