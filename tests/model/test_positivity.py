"""The structural proof that M is positive definite decides on exact numbers only."""

from __future__ import annotations

import dataclasses

import pytest
import sympy as sp

from verify.model import load_model
from verify.model.positivity import positive_by_structure


@pytest.fixture(scope="module")
def ur5_chain():
    return load_model("ur5").dynamics.chain


def _with_inertia(chain, k, inertia):
    joint = chain.joints[k]
    body = dataclasses.replace(joint.body, inertia=sp.ImmutableMatrix(inertia))
    joints = (*chain.joints[:k], dataclasses.replace(joint, body=body), *chain.joints[k + 1 :])
    return dataclasses.replace(chain, joints=joints)


def test_the_ur5_is_positive_by_structure(ur5_chain):
    holds, detail = positive_by_structure(ur5_chain)
    assert holds is True and detail.startswith("holds by construction")


def test_a_float_a_hair_below_zero_is_not_rounded_to_zero(ur5_chain):
    # -1e-300 as a float is a negative number: a nearby simple fraction (0) would pass it
    body = ur5_chain.joints[5].body
    central_ok = sp.Matrix(body.inertia)
    central_ok[2, 2] = sp.Float(-1e-300)
    holds, detail = positive_by_structure(_with_inertia(ur5_chain, 5, central_ok))
    assert holds is None and "not proved physical" in detail


def test_armature_alone_can_carry_a_massless_axis(ur5_chain):
    # a body with no inertia about its axis is positive only through the armature
    joint = ur5_chain.joints[5]
    zero = dataclasses.replace(
        joint.body, mass=sp.S.Zero, first_moment=(0, 0, 0), inertia=sp.zeros(3, 3)
    )
    bare = dataclasses.replace(joint, body=zero)
    chain = dataclasses.replace(ur5_chain, joints=(*ur5_chain.joints[:5], bare))
    assert positive_by_structure(chain)[0] is None
    geared = dataclasses.replace(bare, armature=sp.Rational(1, 1000))
    chain = dataclasses.replace(ur5_chain, joints=(*ur5_chain.joints[:5], geared))
    assert positive_by_structure(chain)[0] is True
