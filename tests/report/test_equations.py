"""Equations: every LaTeX string of the catalogue and of the models renders with mathtext."""

from __future__ import annotations

import re

import pytest
import sympy as sp

from verify.case import bundled_cases, load_case
from verify.report.equations import (
    MathError,
    MathRenderer,
    expression_latex,
    own_fonts,
    render_svg,
    to_mathtext,
)
from verify.report.svg import inline_svg
from verify.theorems import THEOREM_IDS, Quantities, Value, get_theorem
from verify.theorems import symbolic as sy
from verify.theorems.tayebi import BASE_LAWS

MODELS = ("puma560-3", "planar2", "planar2-links", "scara2")


def _catalogue():
    theorems = [get_theorem(i) for i in THEOREM_IDS if i != "ailc-4"]
    theorems += [get_theorem("ailc-4", base_law=b) for b in BASE_LAWS]
    return theorems


def _statements():
    """Every LaTeX statement of the catalogue, the numbers templates filled with a number."""
    found = {}
    for t in _catalogue():
        found[f"{t.id}: conclusion"] = t.conclusion
        for g in t.gains:
            if g.latex:
                found[f"{t.id}: gain {g.name}"] = g.latex
        symbols = t.latex_symbols
        for q in t.quantities:
            found[f"{t.id}: quantity {q.id}"] = q.latex
            if q.expr is not None:
                found[f"{t.id}: derived {q.id}"] = sy.latex(q.expr, symbols)
        for a in t.assumptions:
            found[f"{t.id}: assumption {a.id}"] = a.latex
        derived = {q.id for q in t.quantities}
        for c in t.all_conditions:
            found[f"{t.id}: condition {c.id}"] = c.latex
            # every value the line shows filled with a negative number in exponent notation
            env = Quantities(
                {n: Value.exact(-1.25e-05) for n in t.needs(c.id) if n not in t.gain_names},
                {g.name: sp.eye(2) for g in t.gains if g.size != "scalar"},
            )
            for g in t.gains:
                if g.size == "scalar":
                    env[g.name] = Value.exact(-1.25e-05)
            found[f"{t.id}: numbers {c.id}"] = c.numbers(env, symbols, derived)
    return found


@pytest.mark.parametrize(
    ("latex", "expected"),
    [
        (r"a \le b \ge c", r"a \leq b \geq c"),
        (r"\leq \left( x \right)", r"\leq \left( x \right)"),
        (r"\tfrac12 x", r"\frac{1}{2} x"),
        (r"\frac ab + \frac{1}{\alpha}", r"\frac{a}{b} + \frac{1}{\alpha}"),
        (r"\frac{\frac12}{c}", r"\frac{\frac{1}{2}}{c}"),
        (r"\big((a)\big)", r"((a))"),
        (r"p \iff q \implies r", r"p \Leftrightarrow q \Rightarrow r"),
        (r"\lVert x \rVert", r"\Vert x \Vert"),
        (r"\textrm{a} \mbox{b}", r"\text{a} \text{b}"),
        (r"x \coloneqq \displaystyle y", r"x := y"),
    ],
)
def test_to_mathtext_rewrites(latex, expected):
    assert to_mathtext(latex) == expected


@pytest.mark.parametrize("key", sorted(_statements()))
def test_every_catalogue_statement_renders(key):
    document, depth = render_svg(_statements()[key])
    assert document.lstrip().startswith("<?xml") and "<path" in document
    assert depth >= 0


@pytest.mark.parametrize("name", MODELS)
def test_every_model_entry_renders(bundled, name):
    model = bundled(name)
    renderer = MathRenderer()
    for matrix in (model.M, model.C, model.G):
        for entry in matrix:
            assert renderer(expression_latex(entry, model)).startswith("<svg ")


@pytest.mark.parametrize("name", sorted(bundled_cases()))
def test_every_trajectory_renders(name):
    """Each q_d,i is printed with its functions and t, and drawn as glyphs; distinct entries
    draw distinct pictures (a renderer that drew nothing, or one formula for all, fails)."""
    case = load_case(name)
    pictures = {}
    for entry in case.trajectory.q:
        latex = expression_latex(entry)
        for function, command in ((sp.sin, r"\sin"), (sp.cos, r"\cos"), (sp.pi, r"\pi")):
            assert entry.has(function) == (command in latex), (entry, latex)
        # the variable t, not the letter t of a command such as \right or \sqrt
        assert entry.has(case.trajectory.t) == ("t" in re.sub(r"\\[A-Za-z]+", "", latex)), latex
        document, depth = render_svg(latex)
        assert document.lstrip().startswith("<?xml") and "<path" in document
        assert depth >= 0
        pictures[str(entry)] = document
    assert len(set(pictures.values())) == len(pictures)


def test_expression_latex_prints_the_decimals_of_the_file_exactly(bundled):
    model = bundled("puma560-3")
    text = expression_latex(model.M[0, 0], model)
    assert "1.38" in text and "2.57" in text and "0.744" in text
    x = sp.Symbol("x")
    assert r"\frac{x}{3}" in expression_latex(x / 3)  # 1/3 has no finite decimal
    assert "0.125" in expression_latex(sp.Rational(1, 8) * x)


def test_expression_latex_dots_the_velocities(bundled):
    model = bundled("planar2")
    text = expression_latex(model.C[0, 1], model)
    assert r"\dot{q}_{1}" in text and r"\dot{q}_{2}" in text and "qd" not in text


def test_unsupported_construct_fails_loudly():
    with pytest.raises(MathError, match="begin"):
        render_svg(r"\begin{matrix} a \end{matrix}")


def test_each_drawing_has_ids_of_its_own_and_no_url():
    renderer = MathRenderer()
    first, second = renderer(r"\sigma^2 \ge 2\psi"), renderer(r"\sigma^2 \ge 2\psi")
    ids = re.findall(r'\bid="([^"]+)"', first + second)
    assert ids and len(ids) == len(set(ids))
    for svg in (first, second):
        own = set(re.findall(r'\bid="([^"]+)"', svg))
        assert set(re.findall(r'href="#([^"]+)"', svg)) <= own
        assert "://" not in svg and "xmlns" not in svg and 'style="vertical-align' in svg
        assert re.search(r'width="[0-9.]+em"', svg)


def test_inline_svg_strips_what_a_page_must_not_carry():
    document = """<?xml version="1.0"?>
<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" "http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">
<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="10pt">
 <metadata><title>https://matplotlib.org/</title></metadata>
 <defs><style type="text/css">*{stroke-linejoin: round}</style>
  <clipPath id="c1"><rect width="1" height="1"/></clipPath><path id="g1" d="M 0 0"/></defs>
 <!-- a comment -->
 <path d="M 0 0 L 1 1" style="fill: none"/>
 <g clip-path="url(#c1)"><use xlink:href="#g1" style="fill: #ff0000; stroke: #000"/></g>
</svg>"""
    svg = inline_svg(document, "p7-", label="x")
    assert "://" not in svg and "xmlns" not in svg and "metadata" not in svg
    assert "<style" not in svg and "style=" not in svg and "comment" not in svg
    assert 'id="p7-c1"' in svg and 'id="p7-g1"' in svg
    assert 'clip-path="url(#p7-c1)"' in svg and 'href="#p7-g1"' in svg
    assert 'fill="#ff0000"' in svg and 'stroke="#000"' in svg
    assert 'stroke-linejoin="round"' in svg.split(">", 1)[0]
    assert svg.count("<path") == 1  # the invisible background is gone
    assert 'aria-label="x"' in svg


def test_the_math_fonts_are_matplotlibs_own_whatever_its_font_list_says(monkeypatch):
    """A cached font list without matplotlib's own fonts (as found on a development machine)
    would draw STIX formulas in DejaVu Sans: the drawing is the same as with a full list."""
    from pathlib import Path

    import matplotlib
    from matplotlib import font_manager

    latex = r"\lambda_{\min}(K_v) \geq \frac{\beta_2}{2} + \sqrt{k_c}"

    def drawing() -> tuple[str, float]:
        # the standalone document carries the date; the inlined picture does not
        document, depth = render_svg.__wrapped__(latex)
        return inline_svg(document, "p-"), depth

    expected = drawing()
    own = Path(matplotlib.get_data_path(), "fonts", "ttf")
    manager = font_manager.fontManager
    system_only = [f for f in manager.ttflist if Path(f.fname).parent != own]
    assert len(system_only) < len(manager.ttflist)
    monkeypatch.setattr(manager, "ttflist", system_only)
    manager._findfont_cached.cache_clear()
    with pytest.raises(ValueError):
        font_manager.findfont("STIXGeneral", fallback_to_default=False)
    own_fonts.cache_clear()
    try:
        assert drawing() == expected
        found = font_manager.findfont("STIXGeneral", fallback_to_default=False)
        assert Path(found).parent == own
    finally:
        manager._findfont_cached.cache_clear()
        own_fonts.cache_clear()
