"""Exceptions raised by verify.

Every failure caused by what a user handed us (a model file, a case file, a
command-line value) is an :class:`InputError`: it names the file, the field
and the reason, and the command-line interface prints it as one line and
exits with code 2.  A bad argument of a library call is an
:class:`ArgumentError`, an InputError that names the *parameter* (``tol``),
never a command-line flag; its file is :data:`ARGUMENTS`, and the command
line prints the flag that sets the parameter (``--tol``) instead.
Everything else that can go wrong in a computation is a
:class:`ComputationError`.
"""

from __future__ import annotations

import pickle
import traceback
from typing import Any

__all__ = [
    "ARGUMENTS",
    "COMMAND_LINE",
    "MAX_REASON",
    "ArgumentError",
    "ComputationError",
    "InputError",
    "RemoteTraceback",
    "VerifyError",
    "portable",
]

MAX_REASON = 500
"""Longest reason an InputError carries, and twice the longest field (one readable line)."""

ARGUMENTS = "<arguments>"
"""The "file" of an :class:`ArgumentError`: the arguments of a library call."""

COMMAND_LINE = "<command line>"
"""The "file" of an error in a command-line value."""


def _cut(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


class VerifyError(Exception):
    """Base class of every exception raised on purpose by verify."""

    def __reduce__(self):
        # rebuilt from its attributes, not by calling __init__ with its one message, so that a
        # worker process can hand it to the parent (pickle), e.g. `verify report --all`'s pool
        return (_restore, (type(self), self.args, self.__dict__))


def _restore(kind: type[VerifyError], args: tuple, fields: dict) -> VerifyError:
    error = kind.__new__(kind)
    error.args = args
    error.__dict__.update(fields)
    return error


class RemoteTraceback(Exception):
    """The traceback of an error raised in another process: the cause of that error once it
    is raised here, so that ``--debug`` shows where it happened (as concurrent.futures does)."""

    def __str__(self) -> str:
        return f'\n"""\n{self.args[0]}"""'


class _Carried:
    """An exception on its way to another process, with its traceback as text."""

    def __init__(self, exc: BaseException, text: str) -> None:
        self.exc, self.text = exc, text

    def __reduce__(self):
        return (_arrived, (self.exc, self.text))


def _arrived(exc: BaseException, text: str) -> BaseException:
    exc.__cause__ = RemoteTraceback(text)
    return exc


def portable(exc: BaseException) -> Any:
    """What to pickle to hand ``exc`` to another process: once unpickled there, ``exc`` (or,
    when it cannot be pickled, a RuntimeError saying what it was) with its traceback in this
    process as its cause (:class:`RemoteTraceback`)."""
    text = "".join(traceback.format_exception(exc))
    try:
        pickle.loads(pickle.dumps(exc))
    except Exception:
        exc = RuntimeError(f"{type(exc).__name__}: {exc}")
    return _Carried(exc, text)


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
        # a field or a reason may quote a key or a name from the file: never echo more than
        # a line of it
        self.field = _cut(str(field), MAX_REASON // 2)
        self.reason = _cut(" ".join(str(reason).split()), MAX_REASON)
        super().__init__(f"{self.file}: {self.field}: {self.reason}")


class ArgumentError(InputError, ValueError):
    """A bad argument of a library call (``tol=-1``): names the parameter, not a flag.

    It is an :class:`InputError` (one line, exit code 2 on the command line)
    and, being a wrong value of an argument, a :class:`ValueError`.

    Parameters
    ----------
    parameter : str
        The parameter's name as the function spells it (``"tol"``).
    reason : str
        Why the value is rejected, in one sentence.

    Attributes
    ----------
    parameter : str
    """

    def __init__(self, parameter: str, reason: str) -> None:
        self.parameter = str(parameter)
        super().__init__(ARGUMENTS, self.parameter, reason)


class ComputationError(VerifyError):
    """A computation could not be carried out (e.g. a numeric fallback failed)."""
