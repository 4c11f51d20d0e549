"""What makes a report fast: equations kept in the user's cache, pictures printed as images."""

from __future__ import annotations

import base64
import re
import stat
import xml.etree.ElementTree as ET

import pytest

import verify.report.build as build
from verify.report.write import printable_html


@pytest.fixture
def drawings(tmp_path, monkeypatch):
    """The equation cache on, in a temporary folder; returns the list of formulas drawn."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("VERIFY_NO_CACHE")
    drawn = []
    original = build.render_svg

    def counting(latex, size):
        drawn.append(latex)
        return original(latex, size)

    monkeypatch.setattr(build, "render_svg", counting)
    return drawn


def test_an_equation_is_drawn_once_then_read_from_the_cache(drawings, tmp_path):
    first = build.cached_equation(r"\beta_1 \le \frac{1}{2}")
    second = build.cached_equation(r"\beta_1 \le \frac{1}{2}")
    assert drawings == [r"\beta_1 \le \frac{1}{2}"] and first == second
    assert second[0].startswith("<?xml") and second[1] > 0
    folder = tmp_path / "xdg" / "verify" / build.EQUATION_FOLDER
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700
    (entry,) = folder.glob("*.json")
    assert stat.S_IMODE(entry.stat().st_mode) == 0o600
    build.cached_equation(r"\beta_2")  # another formula, another entry
    assert len(drawings) == 2


def test_a_tampered_entry_is_drawn_again(drawings, tmp_path):
    good = build.cached_equation("x^2")
    (entry,) = (tmp_path / "xdg" / "verify" / build.EQUATION_FOLDER).glob("*.json")
    entry.write_bytes(entry.read_bytes().replace(b"<svg", b"<svg onload='x'"))
    assert build.cached_equation("x^2") == good
    assert drawings == ["x^2", "x^2"]
    assert build.cached_equation("x^2") == good and len(drawings) == 2  # rewritten


def test_no_cache_reads_and_writes_nothing(drawings, tmp_path, monkeypatch):
    monkeypatch.setenv("VERIFY_NO_CACHE", "1")
    build.cached_equation("y")
    build.cached_equation("y")
    assert drawings == ["y", "y"]
    assert not (tmp_path / "xdg").exists()


def test_the_printed_document_has_every_picture_as_an_svg_image(reports, case_name):
    html = reports[case_name].html
    pictures = re.findall(r'<svg class="(math|figure)"[^>]*aria-label="([^"]*)"', html)
    printable = printable_html(html)
    assert "<svg" not in printable
    image = r'<img class="(math|figure)" style="([^"]*)" alt="([^"]*)" src="([^"]*)">'
    images = re.findall(image, printable)
    assert [(kind, label) for kind, _, label, _ in images] == pictures
    for kind, style, _, source in images:
        head, _, data = source.partition(",")
        assert head == "data:image/svg+xml;base64"
        root = ET.fromstring(base64.b64decode(data))
        assert root.tag == "{http://www.w3.org/2000/svg}svg"
        assert root.get("width").endswith("pt") and root.get("viewBox")
        if kind == "math":
            assert re.match(r"width: [0-9.]+em; height: [0-9.]+em; vertical-align: -", style)
    # nothing but the pictures changed
    assert re.sub(r"<img [^>]*>", "", printable) == re.sub(
        r'<svg class="(?:math|figure)".*?</svg>', "", html, flags=re.DOTALL
    )
