"""Reading model files: the bundled robots and every kind of bad input."""

from __future__ import annotations

import contextlib
import hashlib
import json
import textwrap
import tomllib

import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from verify.errors import InputError
from verify.model import bundled_models, load_model
from verify.model.algebra import is_zero
from verify.model.files import model_from_data

MINIMAL = """
[model]
name = "one"
[[joints]]
name = "q1"
[parameters]
m = { value = 2.0, interval = [1.0, 3.0] }
[closed_form]
M = [["m"]]
C = "christoffel"
G = ["m*9.81*cos(q1)"]
"""


def write(tmp_path, text):
    path = tmp_path / "model.toml"
    path.write_text(textwrap.dedent(text))
    return path


def test_bundled_models_are_listed():
    assert set(bundled_models()) >= {"puma560-3", "planar2", "planar2-links", "scara2"}


def test_minimal_model(tmp_path):
    model = load_model(write(tmp_path, MINIMAL))
    assert model.n == 1 and model.c_origin == "christoffel"
    assert model.C == sp.ImmutableMatrix([[0]])
    assert model.parameters[0].lower == 1 and model.parameters[0].upper == 3
    assert model.joints[0].velocity == "qd1"


def test_planar2_links_equal_closed_form_exactly(bundled):
    closed, links = bundled("planar2"), bundled("planar2-links")
    assert closed.q == links.q and closed.parameter_symbols == links.parameter_symbols
    for name in ("M", "C", "G"):
        difference = getattr(closed, name) - getattr(links, name)
        for entry in difference:
            test = is_zero(entry, closed.q)
            assert test.zero and test.exact, (name, entry)


def test_puma_is_transcribed_as_printed(bundled):
    puma = bundled("puma560-3")
    q2 = puma.q[1]
    qd1, qd2, qd3 = puma.qd
    assert puma.M[2, 2] == sp.Rational(116, 100)
    assert puma.M[1, 0] == puma.M[0, 1]
    assert puma.G[0] == 0
    # the printed c32 multiplies qd3, and c11 and c21 carry 2.76 and 2.67
    assert puma.C[2, 1].free_symbols & {qd1, qd2, qd3} == {qd3}
    assert puma.C[0, 0].coeff(qd2).expand().coeff(sp.sin(q2) * sp.cos(q2)) == sp.Rational(-276, 100)
    assert puma.C[1, 0].coeff(qd1).expand().coeff(sp.sin(q2) * sp.cos(q2)) == sp.Rational(267, 200)


def test_scara_has_no_gravity_and_published_inertia(bundled):
    scara = bundled("scara2")
    assert scara.G == sp.zeros(2, 1)
    q2 = scara.q[1]
    values = scara.nominal_values()
    m11 = scara.M[0, 0].xreplace(values)
    # Slotine and Li, Example 9.2: a1 + 2 a3 cos q2 + 2 a4 sin q2 with
    # a1 = 0.12 + 0.25 + 0.25 + 2*0.36 + 2, a3 = 1.2 cos 30deg, a4 = 1.2 sin 30deg
    a3, a4 = sp.Rational(12, 10) * sp.sqrt(3) / 2, sp.Rational(12, 10) / 2
    expected = sp.Rational(334, 100) + 2 * a3 * sp.cos(q2) + 2 * a4 * sp.sin(q2)
    assert is_zero(m11 - expected, [q2]).zero


def test_christoffel_variant_is_separate_and_named(bundled):
    puma = bundled("puma560-3")
    variant = puma.christoffel_variant()
    assert variant.name == "puma560-3-christoffel" and variant.c_origin == "christoffel"
    assert puma.c_origin == "given" and variant.M == puma.M and variant.C != puma.C


BAD = [
    ("[model\nname=1", "file", "malformed TOML"),
    (MINIMAL.replace('M = [["m"]]', 'M = [["m", "1"]]'), "closed_form.M[1]", "expected 1"),
    (MINIMAL.replace('M = [["m"]]', 'M = [["m"], ["m"]]'), "closed_form.M", "rows"),
    (MINIMAL.replace('"m*9.81*cos(q1)"', '"k*cos(q1)"'), "closed_form.G[1]", "undeclared name 'k'"),
    (MINIMAL.replace('"m*9.81*cos(q1)"', '"qd1"'), "closed_form.G[1]", "velocities"),
    (MINIMAL.replace('"m*9.81*cos(q1)"', '"().__class__"'), "closed_form.G[1]", "attribute"),
    (MINIMAL.replace("value = 2.0,", "value = nan,"), "parameters.m.value", "not finite"),
    (MINIMAL.replace("[1.0, 3.0]", "[3.0, 1.0]"), "parameters.m.interval", "does not contain"),
    (MINIMAL.replace('C = "christoffel"', 'C = [["qd1**2"]]'), "closed_form.C[1,1]", "linear"),
    (MINIMAL.replace('C = "christoffel"', 'C = "magic"'), "closed_form.C", "christoffel"),
    (MINIMAL.replace('C = "christoffel"\n', ""), "closed_form.C", "missing"),
    (MINIMAL.replace('name = "q1"', 'name = "sin"'), "joints[1].name", "reserved"),
    (MINIMAL.replace('name = "q1"', 'name = "q1"\nrange = [2, 1]'), "joints[1].range", "below"),
    (MINIMAL.replace('name = "q1"', 'name = "q1"\ncolour = 1'), "joints[1].colour", "unknown key"),
    (MINIMAL + "\n[extra]\n", "extra", "unknown key"),
    (MINIMAL.replace('[[joints]]\nname = "q1"', ""), "joints", "non-empty"),
]


@pytest.mark.parametrize(("text", "field", "reason"), BAD)
def test_bad_model_files_name_file_field_and_reason(tmp_path, text, field, reason):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_model(path)
    assert info.value.file == str(path)
    assert info.value.field == field
    assert reason in info.value.reason


ASYMMETRIC = """
[[joints]]
name = "q1"
[[joints]]
name = "q2"
[closed_form]
C = "christoffel"
G = ["0", "0"]
"""


def test_asymmetric_rows_are_rejected(tmp_path):
    text = ASYMMETRIC + 'M = [["2", "cos(q2)"], ["sin(q2)", "1"]]\n'
    with pytest.raises(InputError, match="not symmetric"):
        load_model(write(tmp_path, text))


def test_conflicting_duplicate_entries_are_rejected(tmp_path):
    text = (
        ASYMMETRIC + '[closed_form.M]\n11 = "2"\n12 = "cos(q2)"\n21 = "cos(q2) + 0.001"\n22 = "1"\n'
    )
    with pytest.raises(InputError, match="conflicting duplicate entries"):
        load_model(write(tmp_path, text))


def test_agreeing_duplicate_entries_are_accepted(tmp_path):
    text = (
        ASYMMETRIC
        + '[closed_form.M]\n11 = "2"\n12 = "2*cos(q2/2)**2 - 1"\n21 = "cos(q2)"\n22 = "1"\n'
    )
    model = load_model(write(tmp_path, text))
    assert model.M[0, 1] == model.M[1, 0] or is_zero(model.M[0, 1] - model.M[1, 0], model.q).zero


def test_unknown_bundled_name():
    with pytest.raises(InputError, match="unknown model"):
        load_model("no-such-robot")


_values = st.one_of(
    st.text(max_size=12),
    st.integers(-5, 5),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.lists(st.text(max_size=5), max_size=3),
)


@settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(key=st.sampled_from(["M", "C", "G"]), value=_values)
def test_fuzzed_closed_form_never_raises_anything_but_input_error(tmp_path, key, value):
    data = tomllib.loads(MINIMAL)
    data["closed_form"][key] = value
    with contextlib.suppress(InputError):
        model_from_data(data, tmp_path / "fuzz.toml")


@pytest.fixture
def links_store(tmp_path, monkeypatch):
    """The cache on in a fresh folder, the two-link model copied beside it, and a count of
    the calls of link_dynamics (each the real derivation)."""
    from verify.model import files

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("VERIFY_NO_CACHE")
    model = tmp_path / "planar2-links.toml"
    model.write_bytes((files.models_dir() / "planar2-links.toml").read_bytes())
    calls = []
    real = files.link_dynamics

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(files, "link_dynamics", counting)
    folder = tmp_path / "xdg" / "verify" / files.DYNAMICS_FOLDER
    return {"model": model, "calls": calls, "folder": folder}


def dynamics_srepr(model) -> list[str]:
    return [sp.srepr(m) for m in (model.M, model.C, model.G)]


def test_the_derived_dynamics_of_a_link_model_are_read_back_as_the_same_trees(links_store, bundled):
    first = load_model(str(links_store["model"]))
    second = load_model(str(links_store["model"]))
    assert len(links_store["calls"]) == 1  # the second load read the entry
    # the same trees as derived with the cache off (the session's bundled model)
    assert (
        dynamics_srepr(first) == dynamics_srepr(second) == dynamics_srepr(bundled("planar2-links"))
    )
    [entry] = links_store["folder"].glob("*.json")
    assert entry.stat().st_mode & 0o777 == 0o600
    assert links_store["folder"].stat().st_mode & 0o777 == 0o700


def test_changed_links_get_a_new_entry_and_a_changed_comment_does_not(links_store):
    path = links_store["model"]
    first = load_model(str(path))
    path.write_text(path.read_text() + "\n# a comment: the links are the same\n")
    load_model(str(path))
    assert len(links_store["calls"]) == 1
    path.write_text(path.read_text().replace('inertia = "I2"', 'inertia = "2*I2"'))
    changed = load_model(str(path))
    assert len(links_store["calls"]) == 2
    assert len(list(links_store["folder"].glob("*.json"))) == 2
    assert changed.M != first.M


def test_a_forged_dynamics_entry_is_refused_and_rewritten(links_store, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    expected = dynamics_srepr(load_model(str(links_store["model"])))
    [entry] = links_store["folder"].glob("*.json")
    value = json.loads(entry.read_bytes())
    value["value"]["text"]["M"][0] = "__import__('os').system('touch hacked')"
    data = json.dumps(value).encode()
    entry.write_bytes(data)
    entry.with_name(entry.name + ".sha256").write_text(hashlib.sha256(data).hexdigest() + "\n")
    assert dynamics_srepr(load_model(str(links_store["model"]))) == expected
    assert len(links_store["calls"]) == 2
    assert not (tmp_path / "hacked").exists()
    assert dynamics_srepr(load_model(str(links_store["model"]))) == expected
    assert len(links_store["calls"]) == 2  # rewritten: read again


def test_no_dynamics_are_stored_with_the_cache_off(links_store, monkeypatch):
    monkeypatch.setenv("VERIFY_NO_CACHE", "1")
    load_model(str(links_store["model"]))
    load_model(str(links_store["model"]))
    assert len(links_store["calls"]) == 2
    assert not links_store["folder"].exists()
