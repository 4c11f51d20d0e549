"""The control laws of the papers, their learning updates and Lyapunov-like values.

:mod:`~verify.simulate.schemes.scheme` holds what a scheme is
(:class:`Scheme`), the registry (:func:`register`, :func:`scheme_ids`) and
:func:`make_scheme`, which builds the scheme a theorem declares; every other
module of this package is one family of laws and registers its schemes
itself: :mod:`~verify.simulate.schemes.bouakrif` (DO-ILC),
:mod:`~verify.simulate.schemes.tayebi` (the adaptive ILC laws) and
:mod:`~verify.simulate.schemes.sadegh` (DCCL, DCAL, RCL, HRCL).  Each module
is imported here, whatever its name, so that a new family is a new module
and nothing else.
"""

from __future__ import annotations

import importlib
import pkgutil

from verify.simulate.schemes.bouakrif import DoIlc
from verify.simulate.schemes.sadegh import SadeghDcal, SadeghDccl, SadeghHrcl, SadeghRcl
from verify.simulate.schemes.scheme import (
    SCHEME_CLASSES,
    Scheme,
    make_scheme,
    periodic,
    register,
    required_constants,
    scheme_ids,
)
from verify.simulate.schemes.tayebi import TayebiLaw, TayebiLaw1, TayebiLaw2, TayebiLaw3

# the families imported above by name (for their classes) and any other module of the package
for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")

SCHEMES = scheme_ids()
"""The bundled schemes' ids (:func:`scheme_ids` includes any registered later)."""

__all__ = [
    "SCHEMES",
    "SCHEME_CLASSES",
    "DoIlc",
    "SadeghDcal",
    "SadeghDccl",
    "SadeghHrcl",
    "SadeghRcl",
    "Scheme",
    "TayebiLaw",
    "TayebiLaw1",
    "TayebiLaw2",
    "TayebiLaw3",
    "make_scheme",
    "periodic",
    "register",
    "required_constants",
    "scheme_ids",
]
