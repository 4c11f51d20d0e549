"""The scheme a theorem runs is the one it declares: no theorem id is tested by the simulator.

Tayebi's Theorem 4 (``ailc-4``) declares its base law's scheme with
``alignment = "Theorem 4"``; a theorem registered by a test runs its
declared scheme without any other change, and so does a scheme registered
by a test (as a module of :mod:`verify.simulate.schemes` registers its own);
a theorem without a scheme is refused with the project's error naming the
parameter.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from verify.errors import ArgumentError, InputError
from verify.simulate.plant import Plant
from verify.simulate.schemes import (
    SCHEME_CLASSES,
    SCHEMES,
    TayebiLaw1,
    TayebiLaw2,
    TayebiLaw3,
    make_scheme,
    required_constants,
    scheme_ids,
)
from verify.simulate.schemes import register as register_scheme
from verify.theorems import catalogue, get_theorem, register
from verify.theorems.tayebi import AILC2

LAWS = {"ailc-1": TayebiLaw1, "ailc-2": TayebiLaw2, "ailc-3": TayebiLaw3}


def _build(case, theorem_id, constants):
    plant = Plant.from_case(case, 0.05)
    times = np.linspace(0.0, case.trajectory.T, 101)
    return make_scheme(case, theorem_id, plant, times, constants)


def test_every_bundled_theorem_declares_an_implemented_scheme():
    assert SCHEMES == scheme_ids() == tuple(SCHEME_CLASSES)
    assert {t.scheme for t in catalogue()} <= set(SCHEMES)
    # every module of the package registers its schemes: none is left without a theorem
    assert set(SCHEMES) <= {t.scheme for t in catalogue()}
    # ailc-4 carries no scheme of its own: it declares alignment over its base's
    for base in LAWS:
        variant = get_theorem("ailc-4", base_law=base)
        assert variant.scheme == get_theorem(base).scheme
        assert variant.alignment == "Theorem 4"
        assert get_theorem(base).alignment is None


@pytest.mark.parametrize("base", sorted(LAWS))
def test_alignment_runs_the_base_law_with_alignment(case, sampled_constants, base):
    tayebi = case("tayebi-thm4")
    aligned = dataclasses.replace(tayebi, base_law=base)
    if base == "ailc-1":
        # law 1 needs the regressor Psi of tayebi-thm1 (the same arm)
        aligned = dataclasses.replace(aligned, psi=case("tayebi-thm1").psi)
    if base == "ailc-3":
        aligned = dataclasses.replace(aligned, gains=aligned.gains | {"gamma": np.array(10.0)})
    constants = sampled_constants("tayebi-thm4")
    law = _build(aligned, "ailc-4", constants)
    assert type(law) is LAWS[base]
    assert law.id == "ailc-4"
    assert law.policy == "alignment"
    assert law.equations.endswith("; alignment condition of Theorem 4")
    assert required_constants(aligned, "ailc-4") == LAWS[base].needs
    # the base law itself starts each trial as the case says
    plain = _build(dataclasses.replace(aligned, initial_policy="resetting"), base, constants)
    assert type(plain) is LAWS[base] and plain.policy == "resetting"
    assert "alignment" not in plain.equations


def test_a_variant_without_its_base_law_is_refused_naming_the_field(case, sampled_constants):
    bare = dataclasses.replace(case("tayebi-thm4"), base_law=None)
    with pytest.raises(InputError, match="ailc-4 needs base_law") as caught:
        _build(bare, "ailc-4", sampled_constants("tayebi-thm4"))
    assert caught.value.field == "case.base_law"
    with pytest.raises(InputError, match="needs base_law"):
        required_constants(bare, "ailc-4")


@pytest.fixture
def registered():
    """Theorems registered by this test: a copy of ailc-2 with alignment, one with no scheme."""
    ids = []

    def add(theorem):
        register(theorem, replace=True)
        ids.append(theorem.id)
        return theorem

    yield add
    from verify.theorems import _REGISTRY

    for theorem_id in ids:
        _REGISTRY.pop(theorem_id)


def test_a_theorem_registered_elsewhere_runs_its_declared_scheme(
    case, sampled_constants, registered
):
    registered(dataclasses.replace(AILC2, id="test-aligned", alignment="Remark 9"))
    tayebi = dataclasses.replace(case("tayebi-thm2"), theorems=("test-aligned",))
    law = _build(tayebi, "test-aligned", sampled_constants("tayebi-thm2"))
    assert type(law) is TayebiLaw2
    assert (law.id, law.policy) == ("test-aligned", "alignment")
    assert law.equations.endswith("; alignment condition of Remark 9")
    # a missing gain is reported against the theorem run, not the scheme's own name
    without = dataclasses.replace(
        tayebi, gains={k: v for k, v in tayebi.gains.items() if k != "K_P"}
    )
    with pytest.raises(InputError, match="test-aligned needs it"):
        _build(without, "test-aligned", sampled_constants("tayebi-thm2"))


@pytest.mark.parametrize("scheme", [None, "no-such-scheme"])
def test_a_theorem_without_an_implemented_scheme_is_an_argument_error(
    case, sampled_constants, registered, scheme
):
    registered(dataclasses.replace(AILC2, id="test-unsimulated", scheme=scheme))
    tayebi = dataclasses.replace(case("tayebi-thm2"), theorems=("test-unsimulated",))
    for call in (
        lambda: required_constants(tayebi, "test-unsimulated"),
        lambda: _build(tayebi, "test-unsimulated", sampled_constants("tayebi-thm2")),
    ):
        with pytest.raises(ArgumentError, match="has no simulation scheme") as caught:
            call()
        assert caught.value.parameter == "scheme"


@pytest.fixture
def registered_scheme():
    """A scheme registered by this test (as a scheme's own module registers it), removed after."""
    ids = []

    def add(cls):
        register_scheme(cls)
        ids.append(cls.id)
        return cls

    yield add
    for scheme_id in ids:
        SCHEME_CLASSES.pop(scheme_id)


def test_a_scheme_registered_elsewhere_runs_for_the_theorem_naming_it(
    case, sampled_constants, registered, registered_scheme
):
    @registered_scheme
    class Halved(TayebiLaw2):
        id = "test-halved"
        equations = "Tayebi (15)-(16) at half the gain"

    assert "test-halved" in scheme_ids()
    registered(dataclasses.replace(AILC2, id="test-halved-theorem", scheme="test-halved"))
    tayebi = dataclasses.replace(case("tayebi-thm2"), theorems=("test-halved-theorem",))
    law = _build(tayebi, "test-halved-theorem", sampled_constants("tayebi-thm2"))
    assert type(law) is Halved and law.id == "test-halved-theorem"
    assert required_constants(tayebi, "test-halved-theorem") == TayebiLaw2.needs


def test_a_scheme_id_is_registered_once(registered_scheme):
    class Again(TayebiLaw2):
        pass  # the id of ailc-2

    with pytest.raises(ValueError, match="already registered"):
        register_scheme(Again)
    assert SCHEME_CLASSES["ailc-2"] is TayebiLaw2
