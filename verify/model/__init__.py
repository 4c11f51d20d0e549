"""Stage 1: robot models, from data files to symbolic dynamics.

``files`` reads a TOML model file through the whitelisting parser of
``expr`` into the immutable :class:`RobotModel` of ``symbolic``;
``algebra`` decides exactly whether an expression vanishes identically;
``workspace`` evaluates a model numerically.
"""

from verify.model.files import bundled_models, load_model, models_dir, resolve_path
from verify.model.symbolic import Joint, Link, Parameter, RobotModel, christoffel_matrix

__all__ = [
    "Joint",
    "Link",
    "Parameter",
    "RobotModel",
    "bundled_models",
    "christoffel_matrix",
    "load_model",
    "models_dir",
    "resolve_path",
]
