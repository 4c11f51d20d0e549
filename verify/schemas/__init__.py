"""JSON Schemas (draft 2020-12) of every command's ``--json`` output.

One file per command, ``verify/schemas/<command>.json``, shipped with the
package; the definitions they share (a number that may be spelled ``"inf"``,
``"-inf"`` or ``"nan"``, a verdict, a certified interval, a bound, a
theorem's result) live once in ``common.json`` and are referenced by its
``$id``, ``urn:verify:schemas:common``.  :func:`schema` gives a command's
schema with ``common.json`` embedded under ``$defs``, so that any 2020-12
validator reads it on its own::

    import json, jsonschema
    from verify.schemas import schema
    jsonschema.validate(json.loads(text), schema("check"))
"""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

from verify.errors import ArgumentError

__all__ = ["COMMANDS", "schema"]

COMMANDS = (
    "check",
    "bounds",
    "region",
    "tune",
    "simulate",
    "properties",
    "dynamics",
    "theorems",
    "models",
    "show",
)
"""The commands whose ``--json`` output has a schema."""

COMMON = "common"
"""The file of the shared definitions (no command)."""


def _read(name: str) -> dict[str, Any]:
    return json.loads(resources.files(__name__).joinpath(f"{name}.json").read_text("utf-8"))


def schema(command: str) -> dict[str, Any]:
    """The JSON Schema of ``verify COMMAND --json``, self-contained.

    Parameters
    ----------
    command : str
        One of :data:`COMMANDS`.

    Returns
    -------
    dict
        The command's schema, with the shared definitions embedded as the
        resource ``$defs["common"]`` (its ``$id`` is the one the references name).

    Raises
    ------
    ArgumentError
        For a command with no JSON output.
    """
    if command not in COMMANDS:
        raise ArgumentError("command", f"no schema for {command!r} (known: {', '.join(COMMANDS)})")
    data = _read(command)
    data.setdefault("$defs", {})[COMMON] = _read(COMMON)
    return data
