"""The envelope a case's constants are certified over contains what the theorem ranges over."""

from __future__ import annotations

from decimal import Decimal

from verify.case import case_from_data, resolve_case
from verify.check import case_constants, envelope_of
from verify.model.files import read_toml


def _without_envelope(name: str):
    path = resolve_case(name)
    data = read_toml(path, parse_float=Decimal)
    del data["envelope"]
    return case_from_data(data, path)


def test_a_missing_velocity_envelope_contains_the_desired_velocities():
    case = _without_envelope("bouakrif-puma560")
    envelope, stated = envelope_of(case)
    # qdot_d reaches 9.87 rad/s on joints 1 and 3 (and 1.26 on joint 2): each widened by 1
    for joint, reach in zip(case.model.joints, (9.87, 1.26, 9.87), strict=True):
        lo, hi = envelope.velocity[joint.velocity]
        assert lo < -reach - 0.99 and hi > reach + 0.99
        assert lo > -reach - 1.01 and hi < reach + 1.01
    assert any("within 1 of the desired velocity" in s and "a default" in s for s in stated)


def test_without_envelope_the_paper_s_l_d_stays_invalid():
    # over qdot in [-1, 1] l_d was 225.2 and the paper's 400 "valid"; over qdot_d +- 1 it is 625.5
    constants, _, _ = case_constants(_without_envelope("bouakrif-puma560"), {"l_d"})
    assert constants["l_d"].lower > 600
