"""Property residuals: a short LaTeX table of the largest entries, the full text in an appendix."""

from __future__ import annotations

import re

import pytest

from verify.report.sections import (
    LINES_PER_ENTRY,
    RESIDUAL_ENTRIES,
    TERMS_PER_LINE,
    _residual_lines,
)
from verify.report.write import printable_html


def _section(html: str, section_id: str) -> str:
    start = html.index(f'<section id="{section_id}"')
    return html[start : html.index("</section>", start)]


def test_largest_entries_are_sorted_with_their_witness(checked):
    _, _, properties = checked("bouakrif-puma560")
    for result in properties.properties.values():
        if result.holds is not False or not result.residual:
            continue
        magnitudes = [e.magnitude for e in result.largest]
        assert magnitudes == sorted(magnitudes, reverse=True)
        assert {e.label for e in result.largest} == set(result.residual)
        # the largest entry is the property's maximum, attained at its witness
        assert result.largest[0].magnitude == result.max_residual
        assert result.largest[0].witness == result.witness


def test_puma_gravity_entries_are_the_unmatched_quarter_term(checked):
    # dG_2/dq_3 - dG_3/dq_2 = -sin(q2 + q3)/4 as printed: at most 1/4 in magnitude
    _, _, properties = checked("bouakrif-puma560")
    entries = properties.properties["gravity_is_gradient"].largest
    assert [e.label for e in entries] == ["dG/dq-(dG/dq)^T[2,3]", "dG/dq-(dG/dq)^T[3,2]"]
    for e in entries:
        assert e.magnitude == pytest.approx(0.25, abs=2e-3) and e.magnitude <= 0.25
        assert len(e.terms) == 2 and r"\sin" in e.latex


def test_the_report_shows_a_short_table_and_the_full_text_on_screen_only(reports):
    html = reports["bouakrif-puma560"].html
    properties = _section(html, "properties")
    tables = re.findall(r'<table class="residuals fixed" data-property="([^"]+)"', properties)
    assert "skew_symmetric" in tables and "gravity_is_gradient" in tables
    rows = re.findall(r'<tr class="residual-entry"', properties)
    assert 0 < len(rows) <= RESIDUAL_ENTRIES * len(tables)
    assert "<code>" not in properties, "no raw expression in the printed section"
    appendix = _section(html, "appendix")
    assert 'class="screen-only"' in html[html.index('<section id="appendix"') - 5 :][:60]
    assert appendix.count("<code>") >= len(rows)
    # the PDF's document hides it: the print stylesheet does not display .screen-only
    assert re.search(r"@media print \{[^@]*\.screen-only \{ display: none; \}", html)
    assert 'id="appendix"' in printable_html(html)


def test_a_long_entry_is_cut_into_lines_of_terms():
    terms = tuple(f"-{k}x" if k % 2 else f"{k}x" for k in range(1, 14))
    lines, more = _residual_lines(terms)
    assert len(lines) == LINES_PER_ENTRY and more == len(terms) - TERMS_PER_LINE * LINES_PER_ENTRY
    assert lines[0] == "-1x + 2x -3x"
    assert lines[1] == "+ 4x -5x + 6x"
    assert _residual_lines(("a", "-b")) == (["a -b"], 0)
