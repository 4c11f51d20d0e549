"""Turn an SVG document written by matplotlib into markup that can sit inside an HTML page.

A standalone SVG file carries an XML prolog, a DOCTYPE and namespace
declarations (all URLs), an RDF metadata block with the matplotlib web
address and the date, and element ids that are unique only within the
file.  Inside one HTML page the ids of many such pictures would collide
(matplotlib names glyph definitions after the font and the character), and
a page meant to be opened without network access should not mention any
URL.  :func:`inline_svg` removes all of that: the HTML parser puts an
``<svg>`` element into the SVG namespace by itself, and every id is
prefixed so that it is unique in the page.

Styles become presentation attributes (``style="stroke: #000"`` ->
``stroke="#000"``, the same rendering): WeasyPrint reads the ``style``
attributes of an inline picture as page CSS as well, and warns about every
SVG property in them.  matplotlib's ``<style>`` block, one ``* {...}`` rule
of stroke defaults, would apply to the whole page; its declarations move
to the root element, whence they are inherited.  The invisible background
of a transparent figure is dropped.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

__all__ = ["inline_svg"]

_URL_REF = re.compile(r"url\(#([^)]+)\)")
_UNIVERSAL_RULE = re.compile(r"\*\s*\{([^}]*)\}")


def _local(name: str) -> str:
    return name.rsplit("}", 1)[-1]


def _declarations(text: str) -> dict[str, str]:
    """``"a: b; c: d"`` -> ``{"a": "b", "c": "d"}``."""
    pairs = (part.partition(":") for part in text.split(";"))
    return {k.strip(): v.strip() for k, _, v in pairs if k.strip()}


def _invisible(element: ET.Element) -> bool:
    """A childless shape styled ``fill: none`` with no stroke."""
    rules = _declarations(element.get("style", ""))
    return not len(element) and rules.get("fill") == "none" and "stroke" not in rules


def _prefixed(value: str, prefix: str) -> str:
    return _URL_REF.sub(lambda m: f"url(#{prefix}{m.group(1)})", value)


def inline_svg(document: str | bytes, prefix: str, *, label: str = "") -> str:
    """SVG markup for embedding in HTML, with ids made unique by ``prefix``.

    Parameters
    ----------
    document : str or bytes
        A complete SVG document (as matplotlib's ``savefig(format="svg")`` writes).
    prefix : str
        Prepended to every id and to every reference to one (``href="#id"``,
        ``url(#id)``); it must be unique among the pictures of the page.
    label : str, optional
        Accessible name of the picture (``role="img"`` and ``aria-label``).

    Returns
    -------
    str
        One ``<svg>`` element without XML prolog, comments, metadata,
        style sheet, ``style`` attributes or namespace declarations.
    """
    root = ET.fromstring(document)
    defaults: dict[str, str] = {}
    for parent in root.iter():
        for child in list(parent):
            name = _local(child.tag)
            if name == "style":
                for rule in _UNIVERSAL_RULE.findall(child.text or ""):
                    defaults |= _declarations(rule)
            if name in ("metadata", "style") or _invisible(child):
                parent.remove(child)
    for element in root.iter():
        element.tag = _local(element.tag)
        attributes = {}
        for key, value in element.attrib.items():
            key = _local(key)
            if key == "href" and value.startswith("#"):
                value = f"#{prefix}{value[1:]}"
            elif key == "id":
                value = f"{prefix}{value}"
            elif key != "style":
                value = _prefixed(value, prefix)
            attributes[key] = value
        # a style declaration outranks a presentation attribute of the same name
        attributes |= {
            k: _prefixed(v, prefix) for k, v in _declarations(attributes.pop("style", "")).items()
        }
        element.attrib.clear()
        element.attrib.update(attributes)
    for key, value in defaults.items():
        root.attrib.setdefault(key, value)
    if label:
        root.set("role", "img")
        root.set("aria-label", label)
    # ElementTree drops comments when parsing, and with the namespaces stripped above it
    # writes no declarations either
    return ET.tostring(root, encoding="unicode", short_empty_elements=True)
