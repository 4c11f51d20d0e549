"""verify.region.map: hand-computed boundaries, a pixel of each colour, ranges, arguments, JSON."""

from __future__ import annotations

import json

import numpy as np
import pytest

from verify.cli import main
from verify.errors import ArgumentError
from verify.region import FAILS, HOLDS, UNDECIDED, region_map
from verify.theorems import get_theorem


def test_doilc_boundaries_by_hand(doilc_map):
    r = doilc_map
    sigma = np.arange(1, 51)[None, :]
    kv = np.arange(1, 51)[:, None]
    assert r.x.floats.tolist() == list(range(1, 51)) and r.y.gain == "K_v"
    line = np.where(27 * sigma <= 25 * kv, HOLDS, FAILS)
    assert (r.conditions["kv_sigma_eta"] == line).all()
    # psi = 8 is known only as an interval (a constant), so sigma = 4 itself is undecided
    psi_line = np.where(sigma > 4, HOLDS, np.where(sigma < 4, FAILS, UNDECIDED))
    assert (r.conditions["sigma2_ge_2psi"] == np.broadcast_to(psi_line, (50, 50))).all()
    # the corner: sigma = 4 (undecided) meets 27 sigma = 25 k_v
    expected = np.where(
        (line == HOLDS) & (psi_line == HOLDS),
        HOLDS,
        np.where((line == FAILS) | (psi_line == FAILS), FAILS, UNDECIDED),
    )
    assert (r.verdict == expected).all()
    assert r.depends["kv_sigma_eta"] == ("x", "y") and r.depends["sigma2_ge_2psi"] == ("x",)
    assert r.ties == ("K_p = sigma K_v", "eta = mu K_v, mu = 4/27")


def test_doilc_pixels_of_each_colour(doilc_map):
    r = doilc_map
    assert r.verdict_at(5, 10) == "holds"
    assert r.verdict_at(5, 5) == "fails"  # 27 * 5 > 25 * 5
    assert r.verdict_at(4, 10) == "undecided"
    assert r.verdict_at(3, 10) == "fails"
    # the case's own gains sit exactly on the line (27 - 25 = 4 / 2): equality holds, exactly
    assert r.verdict_at(25, 27, "kv_sigma_eta") == "holds"
    assert r.verdict_at(26, 27, "kv_sigma_eta") == "fails"
    assert r.marks["case"] == (25.0, 27.0)


def test_tuned_gains_are_marked(puma, doilc_constants):
    tuned = {"sigma": np.array(30.0), "K_v": np.array(40.0), "K_p": np.array(1200.0)}
    r = region_map(puma, "doilc", doilc_constants, ranges="0,50,0,50", size=10, tuned=tuned)
    assert r.marks == {"case": (25.0, 27.0), "tuned": (30.0, 40.0)}
    assert r.to_json()["marks"]["tuned"] == [30.0, 40.0]


def test_doilc_axes_swapped(puma, doilc_constants):
    r = region_map(
        puma, "doilc", doilc_constants, x="K_v", y="sigma", ranges="0.5,50.5,0.5,50.5", size=50
    )
    assert r.verdict_at(10, 5) == "holds" and r.verdict_at(5, 5) == "fails"


def test_default_range_reaches_the_switch(puma, doilc_constants, given_bound):
    # sigma >= 4 switches inside [0, 2 * 25]; the map keeps the default [0, 50]
    r = region_map(puma, "doilc", doilc_constants, size=10)
    assert (r.x.lo, r.x.hi) == (0.0, 50.0)
    psi = {**doilc_constants, "g_m": given_bound("g_m", 5000.0)}  # sigma >= 100
    r = region_map(puma, "doilc", psi, size=10)
    assert r.x.hi > 100 and (r.conditions["sigma2_ge_2psi"] == HOLDS).any()


def test_bad_arguments(puma, doilc_constants, coupled):
    # the library names its parameters (the command line maps them to flags)
    with pytest.raises(ArgumentError, match="x: 'nope' is not a gain") as caught:
        region_map(puma, "doilc", doilc_constants, x="nope")
    assert caught.value.parameter == "x"
    with pytest.raises(ArgumentError, match="ranges"):
        region_map(puma, "doilc", doilc_constants, ranges="1,0,0,1")
    with pytest.raises(ArgumentError, match="size"):
        region_map(puma, "doilc", doilc_constants, size=1)
    with pytest.raises(ArgumentError, match="y: the two axes"):
        region_map(puma, "doilc", doilc_constants, x="sigma", y="sigma")
    # a two-gain condition without an exact form (an interval constant times both axes)
    # is decided cell by cell, counted against the limit
    with pytest.raises(ArgumentError, match="max_cells"):
        region_map(puma, coupled, doilc_constants, size=60)


@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["--x", "nope"], "--x: 'nope' is not a gain"),
        (["--y", "K_P"], "--y: the two axes must be different"),
        (["--range", "1,0,0,1"], "--range: each minimum"),
        (["--range", "a,b"], "--range: expected XMIN,XMAX,YMIN,YMAX"),
    ],
)
def test_cli_bad_arguments_one_line(argv, flag, capsys):
    code = main(["region", "tayebi-thm3", "--theorem", "ailc-3", "--json", *argv])
    err = capsys.readouterr().err
    assert code == 2 and flag in err and len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_json_shape(puma, doilc_constants):
    r = region_map(puma, "doilc", doilc_constants, ranges="0,60,0,60", size=12, tuned=None)
    data = json.loads(json.dumps(r.to_json()))
    assert len(data["x"]["values"]) == 12 and len(data["verdict"]) == 12
    assert {len(row) for row in data["verdict"]} == {12}
    assert set(data["conditions"]) == {c.id for c in get_theorem("doilc").all_conditions}
    assert {len(c["verdict"]) for c in data["conditions"].values()} == {12}
    assert data["assumptions"]["A1"] == "fails"


def test_cli_region(tmp_path, capsys):
    out = tmp_path / "r.svg"
    code = main(["region", "tayebi-thm3", "--theorem", "ailc-3", "--size", "5", "--out", str(out)])
    assert code == 0 and out.exists()
    assert "case gains at (10, 10): holds" in capsys.readouterr().out
    code = main(["region", "tayebi-thm3", "--theorem", "ailc-3", "--size", "4", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["x"]["gain"] == "K_P" and len(data["verdict"]) == 4
    code = main(["region", "tayebi-thm3", "--theorem", "doilc", "--json"])
    assert code == 2 and "--theorem" in capsys.readouterr().err
