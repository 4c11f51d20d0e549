"""Notebook tables: the result objects' ``_repr_html_`` (verify.tables)."""

from __future__ import annotations

import re
from html.parser import HTMLParser

from verify.bounds import Bound
from verify.bounds.value import Value
from verify.tables import html_table, number


class _Cells(HTMLParser):
    """The text of every cell of a page, row by row."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[list[str]] = []
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        if tag == "tr":
            self.rows.append([])
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.rows[-1].append("".join(self._cell))
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def _rows(page: str) -> list[list[str]]:
    parser = _Cells()
    parser.feed(page)
    return parser.rows


def test_cells_are_escaped_and_numbers_printed_as_the_cli_does():
    page = html_table(("a", "b<"), [("<script>", number(-0.0)), ("x", number(float("inf")))])
    assert "<script>" not in page and "&lt;script&gt;" in page
    assert _rows(page) == [["a", "b<"], ["<script>", "0"], ["x", "inf"]]


def test_a_bound_is_a_one_row_table():
    bound = Bound("beta1", Value(2.25, 2.75, 2.5), stopped_by="budget")  # gap 0.5 / 2.75
    assert _rows(bound._repr_html_()) == [
        ["constant", "lower", "estimate", "upper", "gap", "stopped by", "source"],
        ["beta1", "2.25", "2.5", "2.75", "1.8e-01", "budget", "computed"],
    ]


def test_a_check_report_shows_each_condition_from_its_ends():
    from verify.case import load_case
    from verify.check import check_case

    report = check_case(load_case("tayebi-thm2"))
    page = report._repr_html_()
    rows = _rows(page)
    (theorem,) = report.theorems
    for c in theorem.conditions:
        row = next(r for r in rows if r[0] == c.id)
        assert row[1] == number(c.lhs.lo) and row[3] == number(c.rhs.hi)
        assert row[4] == ("0 (exact)" if c.tight else number(c.margin.lo))
        assert row[5] == c.verdict
    for name, bound in report.constants.items():
        assert [name, number(bound.lower)] == next(r for r in rows if r[0] == name)[:2]
    assert "tayebi-thm2</b>: holds" in page
    for a in theorem.assumptions:  # an assumption's row gives its reason
        assert next(r for r in rows if r[0] == a.id)[5:] == [a.verdict, a.detail]
    assert theorem._repr_html_() in page


def test_a_failing_check_says_fails_as_the_command_line_does():
    from verify.case import load_case
    from verify.check import check_case

    report = check_case(load_case("bouakrif-puma560"))
    assert report.verdict == "fails"
    assert "bouakrif-puma560</b>: fails" in report._repr_html_()
    assert "does not hold" not in report._repr_html_()


def test_a_property_report_is_a_table_of_verdicts_and_reasons():
    from verify.model import load_model
    from verify.properties import check_properties

    report = check_properties(load_model("planar2"), samples=50)
    rows = _rows(report._repr_html_())
    assert rows[0] == ["property", "verdict", "how", "detail"]
    assert [r[0] for r in rows[1:]] == list(report.properties)
    for row in rows[1:]:
        result = report.properties[row[0]]
        assert row[1] in ("holds", "fails", "undecided", "n/a")
        assert row[1] == {True: "holds", False: "fails"}.get(result.holds, row[1])
        assert row[3] == result.detail


def test_a_simulation_shows_its_trials():
    from verify.case import load_case
    from verify.simulate import simulate

    result = simulate(load_case("tayebi-thm2"), 3)
    rows = _rows(result._repr_html_())
    assert rows[0][0] == "k" and [r[0] for r in rows[1:]] == ["1", "2", "3"]
    assert rows[3][3] == number(result.trials[2].lyapunov)
    assert re.search(r"3 of 3 trials", result._repr_html_())
