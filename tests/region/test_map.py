"""verify.region.map: hand-computed boundaries, a pixel of each colour, ranges, arguments, JSON."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from verify.case import load_case
from verify.check import case_constants, evaluate_case
from verify.cli import main
from verify.errors import ArgumentError
from verify.region import FAILS, HOLDS, UNDECIDED, Mark, plot_region, region_map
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
    assert (r.conditions_verdict == expected).all()
    # A1 fails on the friction case: every cell fails, whatever the conditions say
    assert r.assumptions["A1"] == "fails" and (r.verdict == FAILS).all()
    assert r.depends["kv_sigma_eta"] == ("x", "y") and r.depends["sigma2_ge_2psi"] == ("x",)
    assert r.ties == ("K_p = sigma K_v", "eta = mu K_v, mu = 4/27 (the case's eta[1,1] / K_v[1,1])")


def test_doilc_pixels_of_each_colour(still_map):
    r = still_map
    assert set(r.assumptions.values()) == {"holds"}
    assert r.verdict_at(5, 10) == "holds"
    assert r.verdict_at(5, 5) == "fails"  # 27 * 5 > 25 * 5
    assert r.verdict_at(4, 10) == "undecided"
    assert r.verdict_at(3, 10) == "fails"
    # the case's own gains sit exactly on the line (27 - 25 = 4 / 2): equality holds, exactly
    assert r.verdict_at(25, 27, "kv_sigma_eta") == "holds"
    assert r.verdict_at(26, 27, "kv_sigma_eta") == "fails"
    assert r.marks["case"] == Mark((25.0, 27.0), "holds")


def test_an_undecided_assumption_leaves_no_cell_holding(still, doilc_constants, monkeypatch):
    checked = evaluate_case(still, doilc_constants, [get_theorem("doilc")])[0]
    undecided = dataclasses.replace(checked.assumptions[0], verdict="undecided")
    checked = dataclasses.replace(checked, assumptions=(undecided, *checked.assumptions[1:]))
    r = region_map(
        still, "doilc", doilc_constants, ranges="0.5,50.5,0.5,50.5", size=50, checked=checked
    )
    both = r.conditions_verdict
    assert (both == HOLDS).any() and (r.verdict == np.minimum(both, UNDECIDED)).all()


def test_tuned_gains_are_marked(still, doilc_constants):
    # on the ties (K_p = 20 x 27, eta = 4/27 x 27): a point of the map, decided by the checker
    tuned = {
        "sigma": np.array(20.0),
        "K_v": np.array(27.0),
        "K_p": np.array(540.0),
        "eta": np.array(4.0),
    }
    r = region_map(still, "doilc", doilc_constants, ranges="0,50,0,50", size=10, tuned=tuned)
    assert r.marks["case"] == Mark((25.0, 27.0), "holds")
    assert r.marks["tuned"] == Mark((20.0, 27.0), "holds")
    assert r.to_json()["marks"]["tuned"] == {"at": [20.0, 27.0], "verdict": "holds", "off_map": []}
    # eta = 6 at K_v = 40 is a law's controller (mu = 3/20) but not the map's (mu = 4/27)
    tuned |= {"sigma": np.array(30.0), "K_v": np.array(40.0), "K_p": np.array(1200.0)}
    tuned["eta"] = np.array(6.0)
    r = region_map(still, "doilc", doilc_constants, ranges="0,50,0,50", size=10, tuned=tuned)
    assert r.marks["tuned"] == Mark(
        (30.0, 40.0),
        "holds",
        ("breaks the tie eta = mu K_v, mu = 4/27 (the case's eta[1,1] / K_v[1,1])",),
    )


UNTIED = """
[case]
name = "doilc-untied"
title = "DO-ILC gains that break the law's ties (issue 25, item 2)"
source = "test"
model = "planar2"
theorems = ["doilc"]

[gains]
sigma = 1
K_v = 4
K_p = 5
eta = [2, 7]

[trajectory]
T = 1
q_d = ["sin(2*pi*t)", "cos(2*pi*t)"]

[initial]
policy = "resetting"
"""


@pytest.fixture(scope="module")
def untied(tmp_path_factory):
    path = tmp_path_factory.mktemp("untied") / "untied.toml"
    path.write_text(UNTIED, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def untied_constants(given_bound):
    # psi = g_m / beta1 = 1/4: sigma = 1 meets sigma^2 >= 2 psi, so the cell at the case's
    # coordinates (the ties imposed: K_p = 4, eta = 2 I) holds; the case's own gains do not
    values = {"beta1": 1.0, "beta2": 2.0, "g_m": 0.25, "l_m": 0.0, "l_d": 0.0, "l_g": 0.0}
    return {k: given_bound(k, v) for k, v in values.items()}


def test_case_breaking_the_ties_is_off_the_map(untied, untied_constants):
    case = load_case(untied)
    theorem = get_theorem("doilc")
    checked = evaluate_case(case, untied_constants, [theorem])[0]
    failing = {c.id for c in checked.conditions if c.verdict == "fails"}
    assert failing == {"kv_sigma_eta", "kp_sigma_kv", "eta_mu_kv"}
    r = region_map(case, "doilc", untied_constants, ranges="0.5,2.5,3.5,4.5", size=2)
    assert r.verdict_at(1, 4) == "holds"  # the cell: K_p := sigma K_v, eta := mu K_v
    mark = r.marks["case"]
    assert mark.at == (1.0, 4.0) and mark.verdict == checked.verdict == "fails"
    assert mark.off_map == (
        "breaks the tie K_p = sigma K_v",
        "breaks the tie eta = mu K_v, mu = 1/2 (the case's eta[1,1] / K_v[1,1])",
    )
    assert r.mark_text("case").startswith("fails (the checker's verdict at these gains); off")
    data = r.to_json()
    assert data["marks"]["case"]["verdict"] == "fails" and data["marks"]["case"]["off_map"]
    assert data["ties"] == list(r.ties) and len(r.ties) == 2


def test_figure_footnote_names_ties_and_the_case(untied, untied_constants):
    r = region_map(load_case(untied), "doilc", untied_constants, size=4)
    figure = plot_region(r)
    note = figure.get_supxlabel()
    assert "ties of the law imposed at every cell: K_p = sigma K_v; eta = mu K_v" in note
    assert "case gains: fails (the checker's verdict at these gains); off the map" in note
    # the case's marker is not drawn at the cell that is not its controller
    labels = [t.get_text() for t in figure.axes[0].get_legend().get_texts()]
    assert not any(label.startswith("case gains") for label in labels)


def test_cli_region_decides_the_case_with_its_own_gains(untied, capsys, tmp_path):
    code = main(
        [
            "region",
            str(untied),
            "--theorem",
            "doilc",
            "--size",
            "4",
            "--quiet",
            "--out",
            str(tmp_path / "r.svg"),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "tie of the law the map imposes at every cell: K_p = sigma K_v" in out
    assert (
        "case gains at (1, 4): fails (the checker's verdict at these gains); off the map: "
        "breaks the tie K_p = sigma K_v; breaks the tie eta = mu K_v" in out
    )
    assert "case gains at (1, 4): holds" not in out


def test_cli_region_folds_a_failing_assumption(capsys, tmp_path):
    code = main(
        [
            "region",
            "bouakrif-puma560",
            "--theorem",
            "doilc",
            "--size",
            "6",
            "--quiet",
            "--out",
            str(tmp_path / "r.svg"),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0 and "cells: 0 holds, 0 undecided, 36 fails" in out
    assert "A1 fails, in the verdict of every cell" in out


def test_doilc_axes_swapped(still, doilc_constants):
    r = region_map(
        still, "doilc", doilc_constants, x="K_v", y="sigma", ranges="0.5,50.5,0.5,50.5", size=50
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
    # each assumption's reason, as the checker states it (the notebook view shows it too)
    assert set(data["reasons"]) == set(data["assumptions"])
    assert "not the same function of t on every trial" in data["reasons"]["A1"]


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


@pytest.fixture(scope="module")
def scara_23000(tmp_path_factory, shared_cache):
    """sadegh-scara at F_v = 23 000, sigma_n = 15 with its dcal constants."""
    text = load_case("sadegh-scara").path.read_text(encoding="utf-8")
    text = text.replace("F_v = 40\n", "F_v = 23000\n").replace("sigma_n = 10\n", "sigma_n = 15\n")
    path = tmp_path_factory.mktemp("scara") / "scara-23000.toml"
    path.write_text(text, encoding="utf-8")
    case = load_case(path)
    with shared_cache():  # certified once: the region command of the test below reads them
        constants, _, _ = case_constants(case, set(get_theorem("dcal").constants))
    return case, constants


def test_region_decides_under_the_reading_of_record(scara_23000, capsys, shared_cache):
    case, constants = scara_23000
    # cells at F_v = 22 500, 23 500 and sigma_n = 14.5, 15.5 (sigma_n >= 14.34 holds)
    grid = {"ranges": "22000,24000,14,16", "size": 2}
    printed = region_map(case, "dcal", constants, **grid)
    derived = region_map(case, "dcal", constants, **grid, reading="derived")
    assert printed.reading == "printed" and derived.reading == "derived"
    assert printed.marks["case"].verdict == "undecided"
    assert derived.marks["case"].verdict == "holds"
    assert (derived.verdict == HOLDS).all()
    assert (printed.conditions["split_exists"] == UNDECIDED).all()
    assert (printed.verdict == UNDECIDED).all()
    assert derived.to_json()["reading"] == "derived"
    assert "reading of record: derived" in plot_region(derived).get_supxlabel()
    with pytest.raises(ArgumentError, match="reading"):
        region_map(case, "dcal", constants, size=8, reading="loose")
    with shared_cache():
        code = main(
            [
                "region",
                str(case.path),
                "--theorem",
                "dcal",
                "--size",
                "4",
                "--quiet",
                "--reading",
                "derived",
                "--json",
            ]
        )
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["reading"] == "derived"
    assert data["marks"]["case"]["verdict"] == "holds"


def test_a_notebook_shows_the_map_its_verdicts_and_their_reasons(doilc_map):
    """A notebook printed a 2-11 kB dataclass dump of a map (issue 28): now the figure and
    tables of the marked gains, each condition's cells by verdict, each assumption's reason."""
    import base64
    import html
    import re

    r = doilc_map
    page = r._repr_html_()
    picture = re.search(r'src="data:image/png;base64,([^"]+)"', page)
    assert picture and base64.b64decode(picture.group(1))[:4] == b"\x89PNG"
    rows = [
        [html.unescape(c) for c in re.findall(r"<t[dh]>(.*?)</t[dh]>", row)]
        for row in re.findall(r"<tr>(.*?)</tr>", page)
    ]
    assert ["case", "25, 27", "fails", r.mark_text("case")] in rows
    cells = len(r.x.values) * len(r.y.values)
    for cid, grid in r.conditions.items():
        row = next(row for row in rows if row[0] == cid)
        assert row[2:5] == [str(int((grid == c).sum())) for c in (HOLDS, UNDECIDED, FAILS)]
        assert sum(int(n) for n in row[2:5]) == cells and row[5] == r.how[cid]
    (a1,) = [row for row in rows if row[0] == "A1"]
    assert a1[1] == "fails" and a1[2] == r.reasons["A1"] and len(a1[2]) > 20
    assert f"fails in {cells}" in page and "does not hold" not in page
    assert "K_p = sigma K_v" in page
