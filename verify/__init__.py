"""verify: certified convergence conditions of learning controllers for robots.

The data flow one way, one subpackage or module per stage::

    model file -> verify.model      (RobotModel, symbolic M, C, G)
                  verify.properties (exact structural properties)
                  verify.bounds     (certified constants)
                  verify.disturbance (disturbance models: reading, l_d, torque)
    case file  -> verify.case       (Case: gains, trajectory, envelope, disturbance)
                  verify.theorems   (the catalogue: declarative theorems)
                  verify.check      (verdicts of a case)
                  verify.simulate   (closed-loop simulation over the trials)
                  verify.report     (HTML and PDF)

The names below are the documented API; they are imported on first use so
that ``import verify`` stays cheap.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_API = {
    "load_model": "verify.model",
    "load_case": "verify.case",
    "check_properties": "verify.properties",
    "compute_constants": "verify.bounds",
    "Envelope": "verify.bounds",
    "check_case": "verify.check",
    "case_constants": "verify.check",
    "get_theorem": "verify.theorems",
}

__all__ = ["__version__", *_API]


def __getattr__(name: str):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'verify' has no attribute {name!r}")
