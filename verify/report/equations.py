r"""Equations of the report: LaTeX rendered to inline SVG by matplotlib's mathtext.

The report is read without a browser-side script and printed by WeasyPrint,
which runs none either, so every formula is drawn here, once, as an SVG
picture whose glyphs are paths (no font to load).

mathtext implements a subset of TeX.  The catalogue's statements use a
few constructs outside it (sympy's output does not); :func:`to_mathtext` is
the one place where they are rewritten, so the theorem files keep the
paper's notation:

==========================================  =====================================
written                                     drawn as
==========================================  =====================================
``\le``, ``\ge``                            ``\leq``, ``\geq``
``\tfrac``                                  ``\frac`` (mathtext has one size)
``\frac12``, ``\frac ab`` (TeX shorthand)   ``\frac{1}{2}``, ``\frac{a}{b}``
``\big(``, ``\Bigl[`` ... (sizing)          the bare delimiter
``\displaystyle``, ``\textstyle``           dropped
``\iff``, ``\implies``                      ``\Leftrightarrow``, ``\Rightarrow``
``\lVert``, ``\rVert``                      ``\Vert``
``\coloneqq``                               ``:=``
``\textrm{...}``, ``\mbox{...}``            ``\text{...}``
==========================================  =====================================

Matrix environments are not supported by mathtext: the report writes
matrices entry by entry.  A string mathtext still cannot parse raises
:class:`MathError` naming it, so an unsupported construct fails the report
rather than printing garbage.
"""

from __future__ import annotations

import functools
import io
import re
from collections.abc import Callable, Mapping
from decimal import Decimal
from pathlib import Path

import sympy as sp
from markupsafe import Markup

from verify.model.symbolic import RobotModel
from verify.report.svg import inline_svg

__all__ = ["MathError", "MathRenderer", "expression_latex", "render_svg", "to_mathtext"]

MATH_SIZE = 12.0
"""Font size at which the equations are drawn, pt."""

EM = 10.5
"""Points per em of the page's text: pictures are sized in em so that they follow the text's
size (10.5 pt on screen, smaller in print) at the ratio MATH_SIZE / EM."""

_SIZE_ATTRIBUTE = re.compile(r'\s(width|height)="([0-9.]+)pt"')

_RENAMES = {
    "le": r"\leq",
    "ge": r"\geq",
    "tfrac": r"\frac",
    "iff": r"\Leftrightarrow",
    "implies": r"\Rightarrow",
    "lVert": r"\Vert",
    "rVert": r"\Vert",
    "coloneqq": ":=",
    "textrm": r"\text",
    "mbox": r"\text",
}
_COMMAND = re.compile(r"\\([A-Za-z]+)")
_SIZING = re.compile(r"\\(?:(?:big|Big|bigg|Bigg)[lrm]?|displaystyle|textstyle)(?![A-Za-z])\s*")


class MathError(ValueError):
    """A LaTeX string that mathtext cannot draw even after :func:`to_mathtext`."""


def _argument(text: str, start: int) -> tuple[str, int]:
    """The TeX argument starting at ``start``: a braced group, a command or one character."""
    i = start
    while i < len(text) and text[i] == " ":
        i += 1
    if i >= len(text):
        raise MathError(f"\\frac without its arguments in {text!r}")
    if text[i] == "{":
        depth = 0
        for j in range(i, len(text)):
            depth += {"{": 1, "}": -1}.get(text[j], 0)
            if depth == 0:
                return text[i + 1 : j], j + 1
        raise MathError(f"unbalanced braces in {text!r}")
    if text[i] == "\\":
        match = _COMMAND.match(text, i)
        end = match.end() if match else i + 2
        return text[i:end], end
    return text[i], i + 1


def _brace_fractions(text: str) -> str:
    """``\\frac12`` -> ``\\frac{1}{2}``: mathtext requires braced arguments."""
    out = []
    i = 0
    while (k := text.find(r"\frac", i)) >= 0:
        head = k + len(r"\frac")
        if head < len(text) and text[head].isalpha():
            # \fracture-like names are other commands
            out.append(text[i:head])
            i = head
            continue
        numerator, after = _argument(text, head)
        denominator, end = _argument(text, after)
        out.append(f"{text[i:k]}\\frac{{{_brace_fractions(numerator)}}}")
        out.append(f"{{{_brace_fractions(denominator)}}}")
        i = end
    out.append(text[i:])
    return "".join(out)


def to_mathtext(latex: str) -> str:
    """Rewrite LaTeX into the subset mathtext draws (see the module docstring).

    Parameters
    ----------
    latex : str
        Math-mode LaTeX, without dollar signs.

    Returns
    -------
    str
        Equivalent math-mode text that mathtext parses.
    """
    text = _SIZING.sub("", latex)
    text = _COMMAND.sub(lambda m: _RENAMES.get(m.group(1), m.group(0)), text)
    return _brace_fractions(text)


@functools.cache
def own_fonts() -> None:
    """Make matplotlib's own fonts (STIX, Computer Modern, DejaVu) known to its font manager.

    The font manager reads its list of fonts from a file in the user's cache
    directory, shared by every installation of the same matplotlib version.
    A list written without the package's own fonts (found on a development
    machine: only the system's fonts were listed) makes mathtext draw the
    STIX formulas in DejaVu Sans, with a "findfont" warning per family, so
    the drawings would depend on that file.  Each of the package's font
    files not listed (by file name) is added for this process.
    """
    import matplotlib
    from matplotlib import font_manager

    manager = font_manager.fontManager
    listed = {Path(font.fname).name for font in manager.ttflist}
    for path in sorted(Path(matplotlib.get_data_path(), "fonts", "ttf").glob("*.ttf")):
        if path.name not in listed:
            manager.addfont(path)


@functools.lru_cache(maxsize=4096)
def render_svg(latex: str, size: float = MATH_SIZE) -> tuple[str, float]:
    """Draw one formula as a standalone SVG document.

    Parameters
    ----------
    latex : str
        Math-mode LaTeX (converted with :func:`to_mathtext`).
    size : float
        Font size, pt.

    Returns
    -------
    svg : str
        The SVG document (glyphs as paths, transparent background).
    depth : float
        Distance of the baseline above the picture's bottom edge, pt.

    Raises
    ------
    MathError
        When mathtext cannot parse the converted string.
    """
    # imported here: a report whose equations are all in the user's cache draws none, and
    # matplotlib's import (0.3 s) would delay the simulations it forks
    import matplotlib
    from matplotlib import mathtext
    from matplotlib.font_manager import FontProperties
    from matplotlib.mathtext import MathTextParser

    own_fonts()
    text = f"${to_mathtext(latex)}$"
    # STIX, a Times-like math font: mathtext's Computer Modern draws \left( ... \right) around
    # a single symbol too small; the font set is taken from the properties, not from rcParams
    prop = FontProperties(size=size, math_fontfamily="stix")
    settings = {"svg.fonttype": "path", "savefig.transparent": True}
    buffer = io.BytesIO()
    try:
        with matplotlib.rc_context(settings):
            _, _, depth = MathTextParser("path").parse(text, dpi=72, prop=prop)[:3]
            mathtext.math_to_image(text, buffer, prop=prop, dpi=72, format="svg")
    except ValueError as exc:
        raise MathError(f"mathtext cannot draw {latex!r} (as {text!r}): {exc}") from None
    return buffer.getvalue().decode("utf-8"), float(depth)


class MathRenderer:
    """Formulas for one page: each drawing gets ids no other picture of the page has.

    ``render`` draws one formula as :func:`render_svg` does (the report passes
    one that keeps the drawings in the user's cache).
    """

    def __init__(
        self, prefix: str = "m", render: Callable[[str, float], tuple[str, float]] = render_svg
    ) -> None:
        self.prefix = prefix
        self.count = 0
        self.render = render

    def next_prefix(self) -> str:
        """A fresh id prefix for one picture of the page."""
        self.count += 1
        return f"{self.prefix}{self.count}-"

    def __call__(self, latex: str, size: float = MATH_SIZE) -> Markup:
        """Inline SVG of ``latex``, aligned on the text's baseline.

        Raises
        ------
        MathError
            When mathtext cannot parse the converted string.
        """
        document, depth = self.render(latex, size)
        svg = inline_svg(document, self.next_prefix(), label=latex)
        head, rest = svg.split(">", 1)
        head = _SIZE_ATTRIBUTE.sub(lambda m: f' {m.group(1)}="{_em(float(m.group(2)))}"', head)
        # the picture's bottom edge sits on the baseline unless lowered by the descent
        head = head.replace("<svg ", f'<svg class="math" style="vertical-align: -{_em(depth)}" ', 1)
        return Markup(f"{head}>{rest}")


def _em(points: float) -> str:
    return f"{points / EM:.4g}em"


def _decimal(r: sp.Rational) -> sp.Expr:
    """A terminating rational as the exact decimal it is (1.38, not 69/50); others unchanged."""
    q = r.q
    for factor in (2, 5):
        while q % factor == 0:
            q //= factor
    if q != 1:
        return r
    digits = format(Decimal(r.p) / Decimal(r.q), "f")
    significant = len(digits.lstrip("-").replace(".", "").strip("0")) or 1
    return sp.Float(digits, significant)


def _dotted(position: str) -> str:
    """``q_{2}`` -> ``\\dot{q}_{2}``: the dot over the letter, not over the subscript."""
    base, sep, index = position.partition("_")
    return rf"\dot{{{base}}}{sep}{index}"


def expression_latex(expr: sp.Expr, model: RobotModel | None = None) -> str:
    """LaTeX of a model or trajectory expression, as the paper would print it.

    Model files read decimals exactly as rationals; terminating ones are
    printed as the decimals they came from, which is exact.  Joint
    velocities are printed with a dot (``\\dot{q}_{2}`` for ``qd2``).

    Parameters
    ----------
    expr : sympy expression
    model : RobotModel, optional
        Names the joint velocity symbols.

    Returns
    -------
    str
    """
    names: Mapping[sp.Symbol, str] = {}
    if model is not None:
        names = {qd: _dotted(sp.latex(q)) for q, qd in zip(model.q, model.qd, strict=True)}
    rationals = {r: _decimal(r) for r in expr.atoms(sp.Rational) if not r.is_Integer}
    shown = expr.xreplace(rationals) if rationals else expr
    return sp.latex(shown, symbol_names=dict(names))
