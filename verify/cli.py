"""Command-line interface: a thin layer over the Python API.

Every subcommand loads its inputs with the API, calls one API function and
prints the result object either as a table or as JSON.  Input errors
(:class:`verify.errors.InputError`) become one line on stderr and exit
code 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

import sympy as sp

from verify.errors import InputError, VerifyError

__all__ = ["main"]


def _cmd_models(args: argparse.Namespace) -> int:
    from verify.model import bundled_models, load_model

    rows = []
    for name, path in bundled_models().items():
        model = load_model(path)
        rows.append((name, str(model.n), model.form, model.title))
    print(_table(("model", "joints", "form", "title"), rows))
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from verify.model import load_model

    model = load_model(args.model)
    render = sp.latex if args.latex else sp.sstr
    print(f"{model.name}: {model.title}")
    if model.source:
        print(f"source: {model.source}")
    print(f"form: {model.form}; C: {model.c_origin}")
    joints = [(j.name, j.velocity, j.kind, f"[{j.lower:.6g}, {j.upper:.6g}]") for j in model.joints]
    print(_table(("joint", "velocity", "type", "range"), joints))
    if model.parameters:
        params = [
            (
                p.name,
                f"{float(p.nominal):.6g}",
                f"[{float(p.lower):.6g}, {float(p.upper):.6g}]",
                p.unit,
                p.description,
            )
            for p in model.parameters
        ]
        print(_table(("parameter", "value", "interval", "unit", "description"), params))
    for label, matrix in (("M", model.M), ("C", model.C), ("G", model.G)):
        print()
        for i in range(matrix.rows):
            for j in range(matrix.cols):
                index = f"{i + 1}" if matrix.cols == 1 else f"{i + 1}{j + 1}"
                print(f"{label}_{index} = {render(matrix[i, j])}")
    for note in model.notes:
        print(f"note: {note}")
    return 0


def _cmd_properties(args: argparse.Namespace) -> int:
    from verify.model import load_model
    from verify.properties import check_properties

    model = load_model(args.model)
    report = check_properties(model, samples=args.samples, seed=args.seed)
    if args.json:
        print(json.dumps(report.to_json(), indent=2))
        return 0
    rows = []
    for pid, result in report.properties.items():
        verdict = {True: "holds", False: "FAILS", None: "n/a"}[result.holds]
        how = "exact" if result.exact else "sampled"
        rows.append((pid, verdict, how, result.detail))
    print(f"{model.name}: {model.title}")
    print(_table(("property", "verdict", "how", "detail"), rows))
    return 0


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Plain-text table; the last column is left unpadded so long text wraps freely."""
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header) - 1)]
    lines = []
    for row in [header, *rows]:
        cells = [str(c).ljust(w) for c, w in zip(row, widths, strict=False)]
        lines.append("  ".join([*cells, str(row[-1])]).rstrip())
    lines.insert(1, "  ".join("-" * w for w in widths) + "  " + "-" * len(header[-1]))
    return "\n".join(lines)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="verify",
        description="Certify the convergence conditions of learning controllers for robots.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("models", help="list the bundled models")
    p.set_defaults(func=_cmd_models)

    p = sub.add_parser("show", help="print a model's M, C, G")
    p.add_argument("model", help="bundled model name or path to a model file")
    p.add_argument("--latex", action="store_true", help="print LaTeX instead of ASCII art")
    p.set_defaults(func=_cmd_show)

    p = sub.add_parser("properties", help="check the structural properties of a model")
    p.add_argument("model", help="bundled model name or path to a model file")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--samples",
        type=_positive_int,
        default=2000,
        help="seeded random states for sampled quantities (default 2000)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the sampled states (default 0)")
    p.set_defaults(func=_cmd_properties)
    return parser


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not positive")
    return value


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 a check failed, 2 bad input)."""
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        if args.debug:
            raise
        print(f"verify: error: {exc}", file=sys.stderr)
        return 2
    except VerifyError as exc:
        if args.debug:
            raise
        print(f"verify: error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        # the reader (e.g. `head`) went away; that is not an error of ours
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
