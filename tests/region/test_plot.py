"""verify.region.plot: the figure of a map, as PNG and as SVG."""

from __future__ import annotations

import pytest

from verify.errors import ArgumentError
from verify.region import plot_region, region_map


def test_figures(puma, doilc_constants, tmp_path):
    r = region_map(puma, "doilc", doilc_constants, ranges="0,60,0,60", size=12, tuned=None)
    for suffix in ("png", "svg"):
        path = tmp_path / f"map.{suffix}"
        plot_region(r, path)
        assert path.stat().st_size > 1000
    assert (tmp_path / "map.png").read_bytes()[:4] == b"\x89PNG"
    assert "kv_sigma_eta" in (tmp_path / "map.svg").read_text()
    with pytest.raises(ArgumentError, match="path"):
        plot_region(r, tmp_path / "map.pdf")
