"""Stage 1: robot models, from data files to symbolic dynamics.

``paths`` finds the bundled models and cases and the files a user names;
``files`` reads a TOML model file through the whitelisting parser of
``expr`` into the immutable :class:`RobotModel` of ``symbolic`` (and
``urdf`` a URDF robot or its overlay), both on the base of ``reader``;
``algebra`` decides exactly whether an expression vanishes identically;
``workspace`` evaluates a model numerically.

The names below are imported on first use, so that a module that needs only
the light ones (``paths``: the folders and file names; ``verify models`` with a
kept listing) imports neither sympy nor the readers.
"""

from __future__ import annotations

import importlib

_API = {
    "load_model": "verify.model.files",
    "bundled_models": "verify.model.paths",
    "cases_dir": "verify.model.paths",
    "models_dir": "verify.model.paths",
    "resolve_path": "verify.model.paths",
    "Joint": "verify.model.symbolic",
    "Link": "verify.model.symbolic",
    "Parameter": "verify.model.symbolic",
    "RobotModel": "verify.model.symbolic",
    "christoffel_matrix": "verify.model.symbolic",
}

__all__ = sorted(_API)


def __getattr__(name: str):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'verify.model' has no attribute {name!r}")
