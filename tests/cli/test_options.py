"""The options several subcommands share (verify.cli.options)."""

from __future__ import annotations

from verify.cli.parser import build_parser


def _options() -> dict[str, set[str]]:
    """Each subcommand's option strings."""
    commands = next(a for a in build_parser()._actions if a.dest == "command").choices
    return {
        name: {s for action in p._actions for s in action.option_strings}
        for name, p in commands.items()
    }


def test_every_command_that_decides_a_theorem_takes_reading_and_no_cache():
    """theorem_options adds both to the commands that decide a theorem; bounds has --no-cache."""
    options = _options()
    deciding = {name for name, given in options.items() if "--reading" in given}
    assert deciding == {"check", "tune", "region", "simulate", "report"}
    assert all("--no-cache" in options[name] for name in deciding)
    assert "--no-cache" in options["bounds"] and "--reading" not in options["bounds"]
