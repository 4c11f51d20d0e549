"""The report's region figure: one per theorem, inline SVG, from the check's own constants."""

from __future__ import annotations

import html
import re

import numpy as np

from verify.region import Mark, region_map
from verify.report.sections import REGION_SIZE


def test_every_theorem_section_has_its_region_map(reports, case_name):
    report = reports[case_name]
    for index, t in enumerate(report.check.theorems):
        section = report.html.split(f'<section id="theorem-{t.id}"', 1)[1].split("</section>", 1)[0]
        figure = re.search(r'<figure class="plot region" data-figure="region-([^"]+)">', section)
        assert figure and figure.group(1) == t.id
        svg = section[figure.end() :].split("</figure>", 1)[0]
        assert svg.lstrip().startswith('<svg class="figure"') and f'id="r{index}-' in svg
        assert "http" not in svg  # nothing to fetch, no namespace URLs


def test_the_figure_counts_are_the_maps(reports, checked):
    report = reports["bouakrif-puma560"]
    case, check, _ = checked("bouakrif-puma560")
    region = region_map(case, "doilc", check.constants, size=REGION_SIZE)
    counts = {w: int((region.verdict == c).sum()) for w, c in (("holds", 1), ("fails", -1))}
    text = " ".join(report.html.split())
    assert f"{counts['holds']} cells hold" in text and f"{counts['fails']} fail" in text
    # the case itself fails (sigma^2 < 2 psi), as the check decides it; some gains on the map
    # meet every condition, but A1 fails (friction), so no cell holds
    assert region.marks["case"].verdict == "fails" == report.check.theorems[0].verdict
    assert "The case gains: fails (the checker's verdict at these gains)" in html.unescape(text)
    assert (region.conditions_verdict == 1).any() and (region.verdict == -1).all()
    assert np.array_equal(
        region.conditions["kv_sigma_eta"] == 1, region.conditions["kv_sigma_eta"] != -1
    )


def test_a_region_figure_is_drawn_once_then_read_from_the_cache(checked, user_cache):
    import dataclasses

    import verify.region.plot as regions
    from verify.report import cached

    case, check, _ = checked("tayebi-thm1")
    region = region_map(case, "ailc-1", check.constants, size=20)
    drawn = user_cache.count(regions, "plot_region")
    first = cached.cached_region_figure(region)
    again = cached.cached_region_figure(dataclasses.replace(region, seconds=region.seconds + 1))
    assert len(drawn) == 1 and first == again and first.startswith("<?xml")
    # a map that draws differently is drawn
    other = dataclasses.replace(region, marks={"case": Mark((1.0, 1.0), "holds")})
    assert cached.cached_region_figure(other) != first and len(drawn) == 2
