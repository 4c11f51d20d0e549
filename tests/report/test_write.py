"""What the PDF is printed from: figures with fewer nodes, drawn the same."""

from __future__ import annotations

import re
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from matplotlib import image

from verify.report.cached import svg_document
from verify.report.svg import inline_svg
from verify.report.write import lean_figure


def test_a_lean_figure_keeps_what_is_drawn_and_referenced():
    body = (
        "<defs>\n <path id='f-m' d='M 0 0 L 0 3.5' stroke='#000'/>\n"
        "<clipPath id='f-c'><rect x='0' y='0' width='9' height='9'/></clipPath>"
        "<path id='f-unused' d='M 0 0 L 1 1'/></defs>\n"
        "<g id='f-figure'><g id='f-tick'><g><use href='#f-m' x='2.5' y='4' stroke-width='0.8'/>"
        "</g></g><g id='f-line' clip-path='url(#f-c)'><path d='M 0 0 L 9 9'/></g>"
        "<use href='#f-m' x='1' y='1' opacity='0.5'/>"
        "<text x='1' y='2' transform='rotate(-0 1 2)'>a<tspan> b</tspan> c</text>"
        "<text x='1' y='2' transform='rotate(-90 1 2)'>d</text></g>"
    )
    lean = lean_figure(body)
    assert lean is not None
    root = ET.fromstring(f"<g>{lean}</g>")
    # the first tick's groups are gone, its use is the marker's path moved by (2.5, 4), the
    # use's stroke-width under the path's own stroke
    tick = root[1]
    assert tick.tag == "path" and tick.attrib == {
        "stroke-width": "0.8",
        "stroke": "#000",
        "d": "M 2.500000 4.000000 L 2.500000 7.500000",
    }
    # the definitions left: the marker (the half-opaque use keeps it) and the clip
    defs = root[0]
    assert defs.tag == "defs" and [e.get("id") for e in defs] == ["f-m", "f-c"]
    assert defs[1][0].tag == "rect"  # a clip's shape has no id and stays
    assert root[2].tag == "g" and root[2].attrib == {"clip-path": "url(#f-c)"}
    assert root[3].tag == "use" and root[3].get("opacity") == "0.5"
    # the identity rotation is dropped, any other kept; text and its spaces untouched
    first, second = root[4], root[5]
    assert "transform" not in first.attrib and second.get("transform") == "rotate(-90 1 2)"
    assert ET.tostring(first, encoding="unicode") == '<text x="1" y="2">a<tspan> b</tspan> c</text>'
    assert not any(e.get("id") == "f-figure" or e.get("id") == "f-unused" for e in root.iter())
    assert lean_figure("<g>") is None


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    figure = Figure(figsize=(4, 3))
    axes = figure.add_subplot()
    t = np.linspace(0, 3, 50)
    axes.plot(t, np.sin(3 * t), label="sin 3t")
    axes.plot(t[::5], np.cos(t[::5]), "o", label="cos t")
    axes.axhline(0.2, color="tab:red", alpha=0.5)
    axes.set_xlabel("time t [s]")
    axes.set_ylabel("e")
    axes.set_ylim(-0.8, 0.8)  # the sine is clipped
    axes.legend()
    return figure


def _printed_pixels(svg: str, pdftoppm: str, folder, name: str) -> np.ndarray:
    import weasyprint

    pdf = folder / f"{name}.pdf"
    weasyprint.HTML(string=f"<body style='margin: 0'>{svg}</body>").write_pdf(pdf)
    subprocess.run([pdftoppm, "-png", "-r", "90", str(pdf), str(folder / name)], check=True)
    (png,) = folder.glob(f"{name}*.png")
    return image.imread(png)


def test_a_lean_figure_prints_the_same_pixels(pdf_tools, tmp_path):
    svg = inline_svg(svg_document(_figure()), "f0-")
    head, body = svg.split(">", 1)
    body = body.removesuffix("</svg>")
    lean = lean_figure(body)
    assert lean is not None
    before = ET.fromstring(svg)
    after = ET.fromstring(f"{head}>{lean}</svg>")
    count = lambda root, tag: sum(1 for e in root.iter(tag))  # noqa: E731
    assert count(after, "g") < count(before, "g") / 5
    assert count(before, "use") > 0 and count(after, "use") == 0
    assert count(after, "text") == count(before, "text")
    # the ten markers of the cosine, one path
    assert count(after, "path") <= count(before, "path") + count(before, "use") - 9
    pdftoppm = pdf_tools[1]
    original = _printed_pixels(svg, pdftoppm, tmp_path, "original")
    printed = _printed_pixels(f"{head}>{lean}</svg>", pdftoppm, tmp_path, "lean")
    assert original.shape == printed.shape
    assert (original[..., :3] < 0.9).any(axis=-1).mean() > 0.003  # the figure is drawn
    assert np.array_equal(original, printed)


def test_copies_of_a_path_that_paint_alike_become_one_path():
    dot = "M 0 1 C 1 1 1 0 0 0 z"
    body = (
        f"<defs><path id='m' d='{dot}'/><path id='t' d='M 0 0 L 0 2'/></defs>"
        # a line's markers, filled and stroked in one colour: one path of three dots
        "<g clip-path='url(#c)'>"
        + "".join(f"<use href='#m' x='{x}' y='0' fill='#1f77b4' stroke='#1f77b4'/>" for x in "123")
        + "</g>"
        # tick marks: straight segments, whatever the inherited fill; a text ends the run
        + "".join(f"<use href='#t' x='{x}' y='5' stroke='#000'/>" for x in "12")
        + "<text x='0' y='0'>a</text><use href='#t' x='3' y='5' stroke='#000'/>"
        # outlined in another colour: a dot's stroke under the next one's fill, kept apart
        + "".join(f"<use href='#m' x='{x}' y='9' fill='red' stroke='#000'/>" for x in "12")
        # a fill of unknown colour (inherited) under a stroke: kept apart
        + "".join(f"<use href='#m' x='{x}' y='7' stroke='#000'/>" for x in "12")
        # a path of the figure's own, not a copy: kept apart even where it paints alike
        + "<path d='M 0 0 L 1 1' fill='none' stroke='#000'/>"
        + "<path d='M 0 2 L 1 3' fill='none' stroke='#000'/>"
    )
    lean = lean_figure(body)
    assert lean is not None
    root = ET.fromstring(f"<g>{lean}</g>")
    markers = root[0]
    assert markers.tag == "g" and len(markers) == 1
    assert markers[0].get("fill") == "#1f77b4" and markers[0].get("d") == " ".join(
        f"M {x}.000000 1.000000 C {x + 1}.000000 1.000000 {x + 1}.000000 0.000000 "
        f"{x}.000000 0.000000 z"
        for x in (1, 2, 3)
    )
    ticks, text, tick = root[1], root[2], root[3]
    assert ticks.get("d") == (
        "M 1.000000 5.000000 L 1.000000 7.000000 M 2.000000 5.000000 L 2.000000 7.000000"
    )
    assert text.tag == "text" and tick.get("d").count("M") == 1
    apart = [e for e in root[4:] if e.tag == "path"]
    assert len(apart) == 6 and all(e.get("d").count("M") == 1 for e in apart)


@pytest.mark.parametrize("attribute", ["transform", "opacity", "clip-path"])
def test_a_use_that_is_more_than_a_move_stays_a_use(attribute):
    value = "scale(2)" if attribute == "transform" else "0.5"
    body = f"<defs><path id='m' d='M 0 0 L 1 0'/></defs><use href='#m' {attribute}='{value}'/>"
    lean = lean_figure(body)
    assert lean is not None and re.search(r"<use [^>]*href=\"#m\"", lean)
    assert '<path id="m"' in lean


def test_printed_facts_tables_have_the_columns_of_the_automatic_layout(pdf_tools, tmp_path):
    from importlib.resources import files

    css = files("verify.report").joinpath("templates/report.css").read_text()
    assert "table.facts { table-layout: fixed; }" in css
    rows = [
        ("paper", "N. Sadegh, R. Horowitz, W.-W. Kao, M. Tomizuka, A unified approach " * 3),
        ("integrator", "RK4, compiled C (gcc -O3 -march=native -fPIC -shared), cached"),
        ("k", "1"),
    ]
    table = "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows)
    page = f"<table class='facts'>{table}</table><p>after</p>"
    automatic = "@media print { table.facts { table-layout: auto; } }"
    pixels = [
        _printed_pixels(f"<style>{css}{extra}</style>{page}", pdf_tools[1], tmp_path, name)
        for name, extra in (("fixed", ""), ("automatic", automatic))
    ]
    assert (pixels[0][..., :3] < 0.9).any(axis=-1).mean() > 0.003
    assert np.array_equal(*pixels)


def test_the_collector_runs_again_after_printing(pdf_tools, tmp_path):
    import gc
    import types

    from verify.errors import InputError
    from verify.report import write_pdf

    report = types.SimpleNamespace(html="<p>x</p>")
    assert write_pdf(report, tmp_path / "x.pdf").read_bytes().startswith(b"%PDF-")
    assert gc.isenabled()
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError):
        write_pdf(report, tmp_path / "file" / "x.pdf")  # a file where a folder should be
    assert gc.isenabled()
    gc.disable()
    try:
        write_pdf(report, tmp_path / "y.pdf")
        assert not gc.isenabled()  # left as it was found
    finally:
        gc.enable()


def test_printed_pictures_are_made_once_then_read_from_the_cache(report_of, request):
    from verify.report import write

    html = report_of("tayebi-thm1").html
    expected = write.printable_html(html)  # the cache off
    user_cache = request.getfixturevalue("user_cache")
    equations = user_cache.count(write, "flat_equation")
    figures = user_cache.count(write, "lean_figure")
    made = lambda: equations + figures  # noqa: E731
    assert write.printable_html(html) == expected
    # each distinct picture made once (one that appears twice is read back the second time)
    pictures = len(made())
    assert 0 < pictures <= html.count('<svg class="math"') + html.count('<svg class="figure"')
    assert len(list((user_cache.root / write.PRINTABLE_FOLDER).glob("*.json"))) == pictures
    assert write.printable_html(html) == expected and len(made()) == pictures


def test_the_pdf_is_printed_from_the_pictures_themselves(report_of, pdf_tools, tmp_path):
    import base64
    import types

    import weasyprint

    from verify.report import write

    figure = inline_svg(svg_document(_figure()), "t0-", label="a test figure")
    figure = figure.replace("<svg ", '<svg class="figure" ', 1)
    # the figure twice: identical pictures share one URL
    html = report_of("tayebi-thm1").html.replace("</body>", f"{figure}{figure}</body>")
    document, pictures = write.printable_document(html)
    sources = re.findall(r'<img class="(?:math|figure)" [^>]*src="([^"]*)">', document)
    assert set(sources) == set(pictures) and len(sources) == len(re.findall(r"<img ", document))
    assert len(set(pictures.values())) == len(pictures) < len(sources)
    assert all(url.startswith(f"{write.PICTURE_SCHEME}:") for url in pictures)
    # the same document as the self-contained one, but for where each picture's bytes are
    data = {url: base64.b64encode(p).decode("ascii") for url, p in pictures.items()}
    inlined = re.sub(
        r'src="(verify-picture:[0-9]+)"',
        lambda m: f'src="data:image/svg+xml;base64,{data[m.group(1)]}"',
        document,
    )
    assert inlined == write.printable_html(html)
    # and the same PDF, byte for byte, as WeasyPrint prints from the data: URLs
    printed = write.write_pdf(types.SimpleNamespace(html=html), tmp_path / "x.pdf")
    assert printed.read_bytes() == weasyprint.HTML(string=inlined).write_pdf()


def test_printing_fetches_nothing_but_the_reports_own_pictures(tmp_path, pdf_tools, monkeypatch):
    """An image that points elsewhere (a local file here) is left out: WeasyPrint's own fetcher,
    which would read it, is never called."""
    import types

    from weasyprint.urls import URLFetcher

    from verify.report import write

    elsewhere = tmp_path / "elsewhere.svg"
    elsewhere.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="9" height="9"/>')
    reads = []
    monkeypatch.setattr(URLFetcher, "fetch", lambda self, url, headers=None: reads.append(url))
    html = f'<html><body><p>text</p><img src="{elsewhere.as_uri()}"></body></html>'
    printed = write.write_pdf(types.SimpleNamespace(html=html), tmp_path / "x.pdf")
    assert printed.read_bytes().startswith(b"%PDF") and reads == []
    with pytest.raises(ValueError, match="nothing but its own pictures"):
        write._picture_fetcher({}).fetch(elsewhere.as_uri())


def test_a_figure_taller_than_a_page_is_printed_whole_at_its_own_ratio(pdf_tools, tmp_path):
    # six joints in one column: 8 x 16 in, which at the page's width would run 1.6 pages
    # down and be cut at the foot of the first (a picture does not break across pages)
    from importlib.resources import files

    import weasyprint

    from verify.report.write import _picture_fetcher, printable_document

    css = files("verify.report").joinpath("templates/report.css").read_text()
    svg = (
        '<svg class="figure" width="576pt" height="1152pt" viewBox="0 0 576 1152">'
        "<rect x='0' y='0' width='576' height='1152' fill='#ff0000'/></svg>"
    )
    page = f"<style>{css}</style><h2>Simulation</h2><figure class='plot'>{svg}</figure>"
    html, pictures = printable_document(page)
    assert '<img class="figure"' in html  # printed as the report prints its figures
    pdf = tmp_path / "tall.pdf"
    weasyprint.HTML(string=html, url_fetcher=_picture_fetcher(pictures)).write_pdf(pdf)
    done = subprocess.run(
        [pdf_tools[1], "-png", "-r", "30", str(pdf), str(tmp_path / "tall")], check=True
    )
    assert done.returncode == 0
    pages = sorted(tmp_path.glob("tall*.png"))
    red = [(p[..., 0] > 0.8) & (p[..., 1] < 0.2) for p in (image.imread(f) for f in pages)]
    # the whole figure on one page: on a fresh page if need be, the page before left empty
    (drawn,) = [r for r in red if r.any()]
    rows, columns = np.nonzero(drawn)
    height, width = rows.max() - rows.min() + 1, columns.max() - columns.min() + 1
    assert abs(height / width - 2.0) < 0.05  # its ratio kept, to a pixel of 30 dpi
    # inside the page's margins (16 mm above, 18 mm below: 19 and 21 pixels at 30 dpi)
    assert rows.min() >= 18 and rows.max() < drawn.shape[0] - 20
