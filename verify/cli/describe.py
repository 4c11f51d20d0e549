"""The subcommands that describe the inputs: models, show, dynamics, properties, theorems."""

from __future__ import annotations

import argparse
import json

from verify.cli.inputs import named_model, parse_numbers
from verify.cli.options import EXIT_CODES, model_command, positive_int
from verify.cli.text import text_table


def _cmd_models(args: argparse.Namespace) -> int:
    from verify.case import bundled_cases, load_case
    from verify.model import bundled_models, load_model

    models, cases = [], []  # both read before either is printed: a bad folder prints nothing
    for name, path in bundled_models().items():
        model = load_model(path)
        models.append((name, str(model.n), model.form, model.title))
    for name, path in bundled_cases().items():
        case = load_case(path)
        cases.append((name, case.model.name, ", ".join(case.theorems), case.title))
    print(text_table(("model", "joints", "form", "title"), models))
    print()
    print(text_table(("case", "model", "theorems", "title"), cases))
    return 0


def add_models(sub: argparse._SubParsersAction) -> None:
    """``verify models``."""
    p = sub.add_parser("models", help="list the bundled models", epilog=EXIT_CODES)
    p.set_defaults(func=_cmd_models)


def _cmd_show(args: argparse.Namespace) -> int:
    import sympy as sp

    model = named_model(args.model)
    render = sp.latex if args.latex else sp.sstr
    print(f"{model.name}: {model.title}")
    if model.source:
        print(f"source: {model.source}")
    print(f"form: {model.form}; C: {model.c_origin}")
    joints = [(j.name, j.velocity, j.kind, f"[{j.lower:.6g}, {j.upper:.6g}]") for j in model.joints]
    print(text_table(("joint", "velocity", "type", "range"), joints))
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
        print(text_table(("parameter", "value", "interval", "unit", "description"), params))
    if model.dynamics is not None:
        graph = model.dynamics
        print(
            f"\nM, C, G: one CasADi graph of {graph.chain.n} joints with "
            f"{graph.data.size1()} data inputs (not printed as formulae; see `verify dynamics`)"
        )
    for label, matrix in (("M", model.M), ("C", model.C), ("G", model.G)):
        if matrix is None:
            continue
        print()
        for i in range(matrix.rows):
            for j in range(matrix.cols):
                index = f"{i + 1}" if matrix.cols == 1 else f"{i + 1}{j + 1}"
                print(f"{label}_{index} = {render(matrix[i, j])}")
    for note in model.notes:
        print(f"note: {note}")
    return 0


def add_show(sub: argparse._SubParsersAction) -> None:
    """``verify show MODEL``."""
    p = model_command(sub, "show", help="print a model's M, C, G", epilog=EXIT_CODES)
    p.add_argument("--latex", action="store_true", help="print LaTeX instead of ASCII art")
    p.set_defaults(func=_cmd_show)


def _cmd_theorems(args: argparse.Namespace) -> int:
    from verify.textmath import to_unicode
    from verify.theorems import PRINTED, catalogue

    if args.json:
        data = [
            {
                "id": t.id,
                "title": t.title,
                "paper": t.paper,
                "source": t.source,
                "law": t.law,
                "assumptions": [
                    {"id": a.id, "source": a.source, "latex": a.latex} for a in t.assumptions
                ],
                "conditions": [
                    {"id": c.id, "source": c.source, "latex": c.latex, "relation": c.relation}
                    for c in t.all_conditions
                ],
                "conclusion": t.conclusion,
                "readings": {name: list(notes) for name, notes in t.readings.items()},
            }
            for t in catalogue()
        ]
        print(json.dumps(data, indent=2))
        return 0
    for theorem in catalogue():
        print(f"{theorem.id}: {theorem.title}")
        print(f"  {theorem.paper}; {theorem.source}; law {theorem.law}")
        for a in theorem.assumptions:
            print(f"  assumption {a.id} ({a.source}): {to_unicode(a.latex)}")
        for c in theorem.all_conditions:
            print(f"  condition {c.id} ({c.source}): {to_unicode(c.latex)}")
        print(f"  then: {to_unicode(theorem.conclusion)}")
        for name, notes in theorem.readings.items():
            record = " (of record by default)" if name == PRINTED else f" (--reading {name})"
            print(f"  reading {name}{record}: {'; '.join(notes)}")
    return 0


def add_theorems(sub: argparse._SubParsersAction) -> None:
    """``verify theorems``."""
    p = sub.add_parser("theorems", help="list the theorem catalogue", epilog=EXIT_CODES)
    p.add_argument("--json", action="store_true", help="print JSON (statements in LaTeX)")
    p.set_defaults(func=_cmd_theorems)


def _cmd_dynamics(args: argparse.Namespace) -> int:
    import numpy as np

    from verify.model import load_model
    from verify.model.workspace import ModelData

    model = load_model(args.model)
    q = np.array(parse_numbers(args.q, model.n, "--q"))
    qd = np.array(parse_numbers(args.qd, model.n, "--qd"))
    data = ModelData(model)
    M, C, G = data.M(q), data.C(q, qd), data.G(q)
    result = {
        "model": model.name,
        "q": q.tolist(),
        "qd": qd.tolist(),
        "M": M.tolist(),
        "C": C.tolist(),
        "G": G.tolist(),
        "Cqd": (C @ qd).tolist(),
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{model.name} at q = {q.tolist()}, qd = {qd.tolist()} (nominal parameters)")
    for label in ("M", "C"):
        print(f"{label} =")
        for row in result[label]:
            print("  " + "  ".join(f"{v: .12g}" for v in row))
    for label in ("G", "Cqd"):
        print(f"{label} = " + "  ".join(f"{v: .12g}" for v in result[label]))
    return 0


def add_dynamics(sub: argparse._SubParsersAction) -> None:
    """``verify dynamics MODEL --q ...``."""
    p = model_command(
        sub, "dynamics", help="M, C, G and C qdot of a model at one state", epilog=EXIT_CODES
    )
    p.add_argument("--q", required=True, help="joint positions Q1,Q2,...")
    p.add_argument("--qd", help="joint velocities V1,V2,... (default 0)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_dynamics)


def _cmd_properties(args: argparse.Namespace) -> int:
    from verify.properties import check_properties
    from verify.resources import require

    model = named_model(args.model)
    # the sampled checks hold the states and an n x n matrix per sample at once
    n = model.n
    require(
        32.0 * args.samples * (2 * n + n * n),
        "<command line>",
        "--samples",
        f"{args.samples} sampled states",
    )
    report = check_properties(model, samples=args.samples, seed=args.seed)
    # exit 1 when a property fails, as `check` does when a theorem fails
    code = 1 if any(r.holds is False for r in report.properties.values()) else 0
    if args.json:
        print(json.dumps(report.to_json(), indent=2))
        return code
    rows = []
    for pid, result in report.properties.items():
        verdict = {True: "holds", False: "FAILS", None: "n/a"}[result.holds]
        how = "exact" if result.exact else "sampled"
        rows.append((pid, verdict, how, result.detail))
    print(f"{model.name}: {model.title}")
    print(text_table(("property", "verdict", "how", "detail"), rows))
    return code


def add_properties(sub: argparse._SubParsersAction) -> None:
    """``verify properties MODEL``."""
    p = model_command(
        sub,
        "properties",
        help="check the structural properties of a model",
        epilog="exit codes: 0 no property fails, 1 a property fails, 2 bad input",
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--samples",
        type=positive_int,
        default=2000,
        help="seeded random states for sampled quantities (default 2000)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the sampled states (default 0)")
    p.set_defaults(func=_cmd_properties)
