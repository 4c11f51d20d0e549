"""Exceptions raised by verify.

Every failure caused by what a user handed us (a model file, a case file, a
command-line value) is an :class:`InputError`: it names the file, the field
and the reason, and the command-line interface prints it as one line and
exits with code 2.  Everything else that can go wrong in a computation is a
:class:`ComputationError`.
"""

from __future__ import annotations

__all__ = ["ComputationError", "InputError", "VerifyError"]


class VerifyError(Exception):
    """Base class of every exception raised on purpose by verify."""


class InputError(VerifyError):
    """A user-supplied file or value is malformed or inconsistent.

    Parameters
    ----------
    file : str
        The file (or ``"<command line>"``) the bad value came from.
    field : str
        Dotted path of the offending field, e.g. ``"closed_form.M[1][2]"``.
    reason : str
        Why the value is rejected, in one sentence.
    """

    def __init__(self, file: str, field: str, reason: str) -> None:
        self.file = str(file)
        self.field = str(field)
        self.reason = " ".join(str(reason).split())
        super().__init__(f"{self.file}: {self.field}: {self.reason}")


class ComputationError(VerifyError):
    """A computation could not be carried out (e.g. a numeric fallback failed)."""
