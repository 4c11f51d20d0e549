"""Command-line interface: a thin layer over the Python API.

Every subcommand loads its inputs with the API, calls one API function and
prints the result object either as a table or as JSON.  Input errors
(:class:`verify.errors.InputError`) become one line on stderr and exit
code 2; ``--debug`` shows the traceback instead.  So do an output that
cannot be written (checked before the work starts), an operating-system
error on a file no caller named, and running out of memory; Ctrl-C exits
with 130 and one line.  Everything heavy is imported inside the
subcommands, so that an interrupt almost always arrives inside
:func:`main`'s handlers.  ``--max-memory`` sets the limit of
:mod:`verify.resources` for the run.

Modules, in the order a command passes through them:

``entry``
    :func:`main`: parses, runs the subcommand, turns errors into exit codes.
``parser``
    The global options, and the subcommands in the order ``verify --help``
    lists them, each with its line of help and its exit codes; its
    arguments are added by the module that runs it.
``describe``, ``certify``, ``gains``, ``runs``
    The subcommands by stage: ``models``, ``show``, ``dynamics``,
    ``properties``, ``theorems``; ``bounds``, ``check``; ``tune``,
    ``region``; ``simulate``, ``report``.  Each module holds a subcommand's
    options beside the function that runs it.
``inputs``, ``options``, ``text``
    What the subcommands share: reading models and cases by name, the
    options and argument types several take, and the plain-text tables.
"""

from verify.cli.entry import PARAMETER_FLAGS, main
from verify.cli.text import CONDITION_HEADER, condition_rows

__all__ = ["CONDITION_HEADER", "PARAMETER_FLAGS", "condition_rows", "main"]
