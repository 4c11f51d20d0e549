"""Stage 1: robot models, from data files to symbolic dynamics.

``paths`` finds the bundled models and cases and the files a user names;
``files`` reads a TOML model file through the whitelisting parser of
``expr`` into the immutable :class:`RobotModel` of ``symbolic`` (and
``urdf`` a URDF robot or its overlay), both on the base of ``reader``;
``algebra`` decides exactly whether an expression vanishes identically;
``workspace`` evaluates a model numerically.
"""

from verify.model.files import load_model
from verify.model.paths import bundled_models, cases_dir, models_dir, resolve_path
from verify.model.symbolic import Joint, Link, Parameter, RobotModel, christoffel_matrix

__all__ = [
    "Joint",
    "Link",
    "Parameter",
    "RobotModel",
    "bundled_models",
    "cases_dir",
    "christoffel_matrix",
    "load_model",
    "models_dir",
    "resolve_path",
]
