"""What makes a report fast: equations kept in the user's cache, pictures printed as images."""

from __future__ import annotations

import base64
import re
import stat
import xml.etree.ElementTree as ET

import pytest

import verify.report.cached as cached
from verify.report.write import flat_equation, printable_html


@pytest.fixture
def drawings(user_cache):
    """The equation cache on, in a temporary folder; returns the list of formulas drawn."""
    return user_cache.count(cached, "render_svg")


def test_an_equation_is_drawn_once_then_read_from_the_cache(drawings, tmp_path):
    first = cached.cached_equation(r"\beta_1 \le \frac{1}{2}")
    second = cached.cached_equation(r"\beta_1 \le \frac{1}{2}")
    assert drawings == [r"\beta_1 \le \frac{1}{2}"] and first == second
    assert second[0].startswith("<?xml") and second[1] > 0
    folder = tmp_path / "xdg" / "verify" / cached.EQUATION_FOLDER
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700
    (entry,) = folder.glob("*.json")
    assert stat.S_IMODE(entry.stat().st_mode) == 0o600
    cached.cached_equation(r"\beta_2")  # another formula, another entry
    assert len(drawings) == 2


def test_a_tampered_entry_is_drawn_again(drawings, tmp_path):
    good = cached.cached_equation("x^2")
    (entry,) = (tmp_path / "xdg" / "verify" / cached.EQUATION_FOLDER).glob("*.json")
    entry.write_bytes(entry.read_bytes().replace(b"<svg", b"<svg onload='x'"))
    assert cached.cached_equation("x^2") == good
    assert drawings == ["x^2", "x^2"]
    assert cached.cached_equation("x^2") == good and len(drawings) == 2  # rewritten


def test_no_cache_reads_and_writes_nothing(drawings, tmp_path, monkeypatch):
    monkeypatch.setenv("VERIFY_NO_CACHE", "1")
    cached.cached_equation("y")
    cached.cached_equation("y")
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


def test_a_flat_equation_places_each_glyph_by_its_transforms():
    body = (
        '<g transform="translate(0 9) scale(0.5 -0.5)"><defs>'
        '<path id="m0-a" d="M 0 0 L 64 0 L 64 64 z" transform="scale(0.015625)"/></defs>'
        '<use href="#m0-a" transform="translate(10 0)"/>'
        '<use href="#m0-a" transform="translate(10.5 0) scale(2)"/>'
        '<path d="M 0 4 L 30 4 L 30 6 L 0 6 z"/></g>'
    )
    flat = flat_equation(body)
    # the glyph (a unit triangle) at x = 10 and, doubled, at x = 10.5; then the rule, each
    # scaled by 0.5 and flipped about y = 9
    first = "M 5.00 9.00 L 5.50 9.00 L 5.50 8.50 z"
    second = "M 5.25 9.00 L 6.25 9.00 L 6.25 8.00 z"
    rule = "M 0.00 7.00 L 15.00 7.00 L 15.00 6.00 L 0.00 6.00 z"
    # the second glyph's box meets the first's: it gets a path of its own (so that no
    # winding of one cancels the other's); the rule, clear of the first, shares its path
    assert flat == f'<path d="{first} {rule}"/><path d="{second}"/>'
    assert flat_equation(body.replace('href="#m0-a"', 'href="#m0-b"', 1)) is None  # no such glyph
    assert flat_equation(body.replace("scale(2)", "rotate(30)")) is None
    assert flat_equation(body.replace("L 30 4", "H 30")) is None
    assert flat_equation(body.replace("<g ", '<g style="fill: red" ')) is None


def test_disjoint_pieces_share_a_path():
    body = (
        '<defs><path id="g" d="M 0 0 L 1 0 L 1 1 z"/></defs>'
        '<use href="#g" transform="translate(0 0)"/><use href="#g" transform="translate(3 0)"/>'
    )
    assert (
        flat_equation(body)
        == '<path d="M 0.00 0.00 L 1.00 0.00 L 1.00 1.00 z M 3.00 0.00 L 4.00 0.00 L 4.00 1.00 z"/>'
    )


def test_the_printed_equations_are_flat(reports, case_name):
    printable = printable_html(reports[case_name].html)
    sources = re.findall(
        r'<img class="math" [^>]*src="data:image/svg\+xml;base64,([^"]*)"', printable
    )
    assert sources
    for data in sources:
        document = base64.b64decode(data).decode()
        assert "<use" not in document and "transform" not in document
        assert "<path d=" in document


def test_property_checks_are_read_back_whole_from_the_cache(tmp_path, monkeypatch):
    import dataclasses

    from verify.model import load_model
    from verify.properties import check_properties

    model = load_model("planar2")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("VERIFY_NO_CACHE")
    first, read_first = cached.cached_properties(model)
    second, read_second = cached.cached_properties(model)
    assert (read_first, read_second) == (False, True)
    direct = check_properties(model)
    for report in (first, second):
        assert report.to_json() == direct.to_json()
        assert [dataclasses.asdict(r) for r in report.properties.values()] == [
            dataclasses.asdict(r) for r in direct.properties.values()
        ]
    (entry,) = (tmp_path / "xdg" / "verify" / cached.PROPERTY_FOLDER).glob("*.json")
    entry.write_bytes(entry.read_bytes().replace(b'"holds": true', b'"holds": false', 1))
    assert cached.cached_properties(model) == (first, False)  # tampered: checked again
