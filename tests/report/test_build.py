"""Building and writing reports: summary, provenance, self-containment, paths, atomic writes."""

from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

import pytest

import verify.report.write as write_module
from verify.atomic import atomic_write
from verify.errors import InputError
from verify.report import DEFAULT_FOLDER, build_report, report_paths, write_html


def _section(html: str, section_id: str) -> str:
    start = html.index(f'<section id="{section_id}"')
    return html[start : html.index("</section>", start)]


def test_a_failing_theorem_shows_in_the_summary_box(reports):
    report = reports["bouakrif-puma560"]
    summary = _section(report.html, "summary")
    assert 'class="summary fails"' in summary
    assert "doilc fails." in summary
    assert 'data-theorem="doilc" data-verdict="fails"' in summary
    assert "sigma2_ge_2psi fails: the left side 625 must reach the right side 2998.32" in summary
    assert "raise sigma to at least 54.9" in summary and "bring psi to at most 312" in summary
    assert "assumption A1 fails" in summary
    assert "1 valid, 3 invalid, 0 undecided" in summary
    assert report.data["summary"]["holds"] is False


def test_a_holding_theorem_shows_its_tightest_margin(reports):
    report = reports["tayebi-thm2"]
    summary = _section(report.html, "summary")
    assert 'class="summary holds"' in summary and "Every theorem holds" in summary
    assert "What to change" not in summary
    (theorem,) = report.data["summary"]["theorems"]
    assert theorem["verdict"] == "holds" and theorem["tightest"]["id"] == "K_P_pd"


def test_sections_in_reading_order(reports, case_name):
    html = reports[case_name].html
    ids = re.findall(r'<section id="([^"]+)"', html)
    theorems = [f"theorem-{t.id}" for t in reports[case_name].check.theorems]
    # the residuals' full text closes the page when an identity fails (PUMA's do)
    appendix = ["appendix"] if case_name == "bouakrif-puma560" else []
    expected = ["summary", "provenance", "model", "properties", "constants", *theorems]
    assert ids == [*expected, *appendix]


def test_the_html_is_self_contained(reports, case_name):
    html = reports[case_name].html
    assert not re.search(r"[A-Za-z][A-Za-z0-9+.-]*://", html), "a URL in the page"
    assert not re.search(r"<(script|link|img|iframe|object|embed)\b", html)
    assert not re.search(r"\bsrc\s*=", html)
    assert set(re.findall(r'href="([^"]*)"', html)) <= {
        f"#{i}" for i in re.findall(r'\bid="([^"]+)"', html)
    }
    assert not re.search(r"url\((?!#)", html) and "@import" not in html
    ids = re.findall(r'\bid="([^"]+)"', html)
    assert len(ids) == len(set(ids))


def test_provenance(reports, case_name):
    report = reports[case_name]
    provenance = report.data["provenance"]
    case = report.case
    files = {f["role"]: f for f in provenance["files"]}
    assert files["case"]["sha256"] == hashlib.sha256(case.path.read_bytes()).hexdigest()
    model_file = Path(files["model"]["path"])
    assert files["model"]["sha256"] == hashlib.sha256(model_file.read_bytes()).hexdigest()
    names = {v["name"] for v in provenance["versions"]}
    assert {"verify", "sympy", "matplotlib", "jinja2", "weasyprint"} <= names
    assert provenance["command"] == f"verify report {case.name}"
    assert re.fullmatch(r"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d UTC", provenance["date"])
    section = _section(report.html, "provenance")
    assert files["case"]["sha256"] in section and files["model"]["sha256"] in section
    assert "not run (switched off: --no-simulate)" in section


def test_every_condition_has_a_row_with_its_verdict(reports, case_name):
    report = reports[case_name]
    rows = re.findall(
        r'<tr class="condition" data-theorem="([^"]+)" data-condition="([^"]+)" '
        r'data-verdict="([^"]+)">',
        report.html,
    )
    assert rows == [(t.id, c.id, c.verdict) for t in report.check.theorems for c in t.conditions]


def test_model_constants_and_properties_are_shown(reports):
    html = reports["bouakrif-puma560"].html
    model = _section(html, "model")
    assert model.count('<div class="equation">') == 9 + 9 + 3 + 3  # M, C, G and q_d
    properties = _section(html, "properties")
    assert 'data-property="skew_symmetric" data-verdict="fails"' in properties
    assert "Largest residual entries of skew_symmetric" in properties
    constants = _section(html, "constants")
    for name in ("beta1", "beta2", "g_m", "l_m", "l_d", "l_g"):
        assert f'data-constant="{name}"' in constants
    assert 'data-constant="l_g" data-verdict="invalid"' in constants


def test_data_is_plain_json(reports, case_name):
    report = reports[case_name]
    data = json.loads(json.dumps(report.data))
    assert data["check"] == json.loads(json.dumps(report.check.to_json()))
    assert data["simulation"] is None and data["case"] == case_name


def test_build_report_refuses_another_cases_results(checked):
    case, check, _ = checked("tayebi-thm2")
    _, other, properties = checked("bouakrif-puma560")
    with pytest.raises(ValueError, match="another case"):
        build_report(case, check=other, simulate=False)
    with pytest.raises(ValueError, match="another model"):
        build_report(case, check=check, properties=properties, simulate=False)


def test_report_paths():
    assert DEFAULT_FOLDER == Path("reports")
    assert report_paths("c") == (Path("reports/c.html"), Path("reports/c.pdf"))
    assert report_paths("c", html="x.html") == (Path("x.html"), None)
    assert report_paths("c", pdf="y/z.pdf") == (None, Path("y/z.pdf"))
    assert report_paths("c", "a.html", "b.pdf") == (Path("a.html"), Path("b.pdf"))


def test_write_html_writes_the_document(reports, tmp_path):
    report = reports["tayebi-thm2"]
    path = write_html(report, tmp_path / "new" / "r.html")
    assert path.read_text(encoding="utf-8") == report.html
    assert os.stat(path).st_mode & 0o777 == 0o644
    assert sorted(p.name for p in path.parent.iterdir()) == ["r.html"]


def test_a_failed_write_leaves_no_file(tmp_path):
    target = tmp_path / "r.html"

    def half(stream):
        stream.write(b"<html>half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(target, half)
    assert list(tmp_path.iterdir()) == []


def test_a_failed_write_keeps_the_previous_report(reports, tmp_path, monkeypatch):
    target = write_html(reports["tayebi-thm2"], tmp_path / "r.html")
    before = target.read_bytes()

    def refuse(source, destination):
        raise OSError("interrupted")

    monkeypatch.setattr(write_module.os, "replace", refuse)
    with pytest.raises(InputError, match="--html: cannot write: interrupted"):
        write_html(reports["bouakrif-puma560"], target)
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.html"]


def test_a_second_report_reads_every_constant_from_the_cache(tmp_path, monkeypatch, capsys):
    from verify.bounds import branch
    from verify.cli import main

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("VERIFY_NO_CACHE")
    runs = []
    original = branch.maximize
    monkeypatch.setattr(
        "verify.bounds.problem.maximize", lambda *a, **k: runs.append(1) or original(*a, **k)
    )
    pages = []
    for name in ("first.html", "second.html"):
        runs.clear()
        target = tmp_path / name
        assert main(["report", "tayebi-thm2", "--no-simulate", "--html", str(target)]) == 0
        pages.append(_section(target.read_text(), "constants"))
    capsys.readouterr()
    assert not runs, "the second report ran no branch and bound"
    first, second = (re.findall(r'data-source="(\w+)"', page) for page in pages)
    assert first and set(first) == {"computed"} and len(second) == len(first)
    assert set(second) == {"cache"}
    assert "were computed for this report" in pages[0]
    assert f"All {len(second)} constants were read from the constants cache" in pages[1]
    assert pages[1].count("(cache)</td>") == len(second)


@pytest.mark.parametrize("printing", [True, False])
def test_the_parent_imports_weasyprint_while_the_simulations_run_only_when_printing(printing):
    """Run in a fresh interpreter: this one may have imported WeasyPrint already."""
    import subprocess
    import sys

    program = (
        "import sys\n"
        "from verify.report import build_report\n"
        "report = build_report('tayebi-thm1', simulate=True, parallel=True, "
        f"printing={printing})\n"
        "assert report.simulations\n"
        "print('weasyprint' in sys.modules)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", program], capture_output=True, text=True, check=True
    )
    assert done.stdout.split() == [str(printing)]


def test_the_report_shows_both_readings_where_they_differ(tmp_path):
    """sadegh-scara at F_v = 23 000, sigma_n = 15: the printed Q12 leaves dcal undecided, the
    derived one certifies it; the report gives the verdict of record and the other."""
    import html as markup

    from verify.case import load_case

    text = load_case("sadegh-scara").path.read_text(encoding="utf-8")
    text = text.replace("F_v = 40\n", "F_v = 23000\n").replace("sigma_n = 10\n", "sigma_n = 15\n")
    text = text.replace('theorems = ["dccl", "dcal", "rcl", "hrcl"]', 'theorems = ["dcal"]')
    path = tmp_path / "scara-23000.toml"
    path.write_text(text, encoding="utf-8")
    report = build_report(path, simulate=False)
    page = " ".join(markup.unescape(report.html).split())
    section = _section(page, "theorem-dcal")
    assert "reading of record: printed (undecided); the derived reading: holds" in section
    assert 'data-readings="split_exists">readings differ: printed: undecided, derived: holds' in (
        section
    )
    assert "undecided (printed reading; derived reading: holds)" in _section(page, "summary")
    (dcal,) = report.data["check"]["theorems"]
    assert dcal["verdicts_by_reading"] == {"printed": "undecided", "derived": "holds"}
    derived = build_report(path, simulate=False, reading="derived")
    page = " ".join(markup.unescape(derived.html).split())
    assert "reading of record: derived (--reading derived) (holds)" in page
    assert derived.check.theorems[0].verdict == "holds"


def test_an_undecided_assumption_is_not_told_the_case_must_change():
    """The summary gave an undecided P1 both "the case must change" and its detail's "refine
    beta1" (issue 28): only a failed assumption makes the case change."""
    from types import SimpleNamespace

    from verify.report.sections import summary

    detail = "beta1's certified interval reaches 0 (refine beta1 if it is not)"
    assumptions = [
        SimpleNamespace(id="P1", verdict="undecided", detail=detail),
        SimpleNamespace(id="A1", verdict="fails", detail="d depends on the trial"),
    ]
    theorem = SimpleNamespace(
        id="ailc-2",
        theorem=SimpleNamespace(title="t"),
        verdict="fails",
        readings={},
        tightest=None,
        assumptions=assumptions,
    )
    check = SimpleNamespace(theorems=[theorem], audit=[], holds=False)
    items = {a["id"]: a["consequence"] for a in summary(check, [])["assumptions"]}
    assert "must change" not in items["P1"] and "not known to fail" in items["P1"]
    assert "the case (model, disturbance, trials) must change" in items["A1"]
    template = (Path(write_module.__file__).parent / "templates" / "report.html.j2").read_text()
    assert "{{ a.consequence }}" in template and "must change." not in template
