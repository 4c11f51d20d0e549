"""The subcommands that describe the inputs: models, show, dynamics, properties, theorems."""

from __future__ import annotations

import argparse

from verify.cli.inputs import named_model, parse_numbers
from verify.cli.options import json_option, positive_int
from verify.cli.text import text_table
from verify.jsontext import dumps


def _listing() -> dict[str, list[dict]]:
    """Every bundled model and case, each loaded (validated) in full."""
    from verify.case import bundled_cases, load_case
    from verify.model import bundled_models, load_model

    models, cases = [], []  # both read before either is printed: a bad folder prints nothing
    for name, path in bundled_models().items():
        model = load_model(path)
        models.append(
            {
                "name": name,
                "joints": model.n,
                "form": model.form,
                "title": model.title,
                "path": str(path),
            }
        )
    for name, path in bundled_cases().items():
        case = load_case(path)
        cases.append(
            {
                "name": name,
                "model": case.model.name,
                "theorems": list(case.theorems),
                "title": case.title,
                "path": str(path),
            }
        )
    return {"models": models, "cases": cases}


_LISTED = {
    "models": {"name": str, "joints": int, "form": str, "title": str, "path": str},
    "cases": {"name": str, "model": str, "theorems": list, "title": str, "path": str},
}
"""The fields of a listing entry and their types (what a kept listing is checked against)."""


def _listing_key() -> dict[str, object]:
    """Everything the listing depends on, without importing sympy or CasADi.

    The path and bytes of every file in the model and case folders (a URDF an overlay
    reads among them, when it is bundled), the source of the whole package (the readers,
    the theorems a case names) and the version of the URDF parser.
    """
    import hashlib
    from importlib import metadata

    from verify import cache
    from verify.model.paths import cases_dir, models_dir

    files = {}
    for folder in (models_dir(), cases_dir()):
        for path in sorted(p for p in folder.rglob("*") if p.is_file()):
            files[str(path.resolve())] = hashlib.sha256(path.read_bytes()).hexdigest()
    return {
        "files": files,
        "code": cache.package_digest(versions=(metadata.version("yourdfpy"),)),
    }


def _decode_listing(data: object) -> dict[str, list[dict]]:
    """A kept listing, every entry checked against :data:`_LISTED` (ValueError otherwise)."""
    if not isinstance(data, dict) or set(data) != set(_LISTED):
        raise ValueError("not a listing")
    for kind, fields in _LISTED.items():
        for entry in data[kind]:
            if set(entry) != set(fields) or not all(
                isinstance(entry[k], t) for k, t in fields.items()
            ):
                raise ValueError(f"not a {kind} entry")
    return data


def _cmd_models(args: argparse.Namespace) -> int:
    from verify.cache import stored_value

    # kept in the user's cache: listing loads every model (sympy, CasADi: seconds), while
    # the files it reads and the package's source name the entry
    listing = stored_value("listing", _listing_key(), _listing, lambda x: x, _decode_listing)
    models, cases = listing["models"], listing["cases"]
    if args.json:
        print(dumps({"models": models, "cases": cases}, indent=2))
        return 0
    rows = [(m["name"], str(m["joints"]), m["form"], m["title"]) for m in models]
    print(text_table(("model", "joints", "form", "title"), rows))
    print()
    rows = [(c["name"], c["model"], ", ".join(c["theorems"]), c["title"]) for c in cases]
    print(text_table(("case", "model", "theorems", "title"), rows))
    return 0


def _model_json(model, render) -> dict:
    """``verify show --json``: what the text shows, the entries rendered as ``render`` does."""
    dynamics = None
    if model.dynamics is None:
        dynamics = {
            label: [[render(matrix[i, j]) for j in range(matrix.cols)] for i in range(matrix.rows)]
            for label, matrix in (("M", model.M), ("C", model.C), ("G", model.G))
        }
    return {
        "model": model.name,
        "title": model.title,
        "source": model.source,
        "form": model.form,
        "c_origin": model.c_origin,
        "joints": [
            {
                "name": j.name,
                "velocity": j.velocity,
                "kind": j.kind,
                "lower": j.lower,
                "upper": j.upper,
            }
            for j in model.joints
        ],
        "parameters": [
            {
                "name": p.name,
                "nominal": float(p.nominal),
                "lower": float(p.lower),
                "upper": float(p.upper),
                "unit": p.unit,
                "description": p.description,
            }
            for p in model.parameters
        ],
        # a URDF model's dynamics is a CasADi graph, not formulae (see `verify dynamics`)
        "dynamics": dynamics,
        "notes": list(model.notes),
    }


def add_models(p: argparse.ArgumentParser) -> None:
    """The arguments of ``verify models``."""
    json_option(p)
    p.set_defaults(func=_cmd_models, bounds_nothing=True)


def _cmd_show(args: argparse.Namespace) -> int:
    import sympy as sp

    model = named_model(args.model)
    render = sp.latex if args.latex else sp.sstr
    if args.json:
        print(dumps(_model_json(model, render), indent=2))
        return 0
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


def add_show(p: argparse.ArgumentParser) -> None:
    """The arguments of ``verify show MODEL``."""
    p.add_argument("--latex", action="store_true", help="print LaTeX instead of ASCII art")
    json_option(p, "print JSON (entries as --latex chooses)")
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
        print(dumps(data, indent=2))
        return 0
    for theorem in catalogue():
        print(f"{theorem.id}: {theorem.title}")
        print(f"  {theorem.paper}; {theorem.source}; law {theorem.law}")
        for a in theorem.assumptions:
            print(f"  assumption {a.id}{_cited(a.source)}: {to_unicode(a.latex)}")
        for c in theorem.all_conditions:
            print(f"  condition {c.id}{_cited(c.source)}: {to_unicode(c.latex)}")
        print(f"  then: {to_unicode(theorem.conclusion)}")
        for name, notes in theorem.readings.items():
            record = " (of record by default)" if name == PRINTED else f" (--reading {name})"
            print(f"  reading {name}{record}: {'; '.join(notes)}")
    return 0


def _cited(source: str) -> str:
    """Where the paper states it, after an id: " (11)" for "(11)", " (Theorem 1, (A1))"."""
    if not source:
        return ""
    depth = 0
    for k, char in enumerate(source):
        depth += {"(": 1, ")": -1}.get(char, 0)
        if depth == 0:  # the first group closes here: the whole source only if it is the end
            return f" {source}" if k == len(source) - 1 and char == ")" else f" ({source})"
    return f" ({source})"


def add_theorems(p: argparse.ArgumentParser) -> None:
    """The arguments of ``verify theorems``."""
    json_option(p, "print JSON (statements in LaTeX)")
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
        print(dumps(result, indent=2))
        return 0
    print(f"{model.name} at q = {q.tolist()}, qd = {qd.tolist()} (nominal parameters)")
    shown = {label: _readable(np.atleast_2d(result[label])) for label in ("M", "C", "G", "Cqd")}
    for label in ("M", "C"):
        print(f"{label} =")
        for row in shown[label]:
            print("  " + "  ".join(row))
    for label in ("G", "Cqd"):
        print(f"{label} = " + "  ".join(shown[label][0]))
    print(
        f"(floating-point values to {_DIGITS} digits; an entry within {_NOISE:g} of zero "
        "relative to its array's largest is shown as 0; --json gives every value as computed)"
    )
    return 0


_DIGITS = 10
_NOISE = 1e-12


def _readable(values) -> list[list[str]]:
    """The entries as aligned text: ``_DIGITS`` significant digits, rounding noise and -0 as 0."""
    import numpy as np

    scale = float(np.max(np.abs(values))) if values.size else 0.0
    text = [
        ["0" if abs(v) <= _NOISE * scale else f"{v + 0.0:.{_DIGITS}g}" for v in row]
        for row in values.tolist()
    ]
    width = max((len(t) for row in text for t in row), default=1)
    return [[t.rjust(width) for t in row] for row in text]


def add_dynamics(p: argparse.ArgumentParser) -> None:
    """The arguments of ``verify dynamics MODEL --q ...``."""
    p.add_argument("--q", required=True, help="joint positions Q1,Q2,...")
    p.add_argument("--qd", help="joint velocities V1,V2,... (default 0)")
    json_option(p)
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
        print(dumps(report.to_json(), indent=2))
        return code
    rows = []
    for pid, result in report.properties.items():
        verdict = "FAILS" if result.verdict == "fails" else result.verdict
        how = "exact" if result.exact else "sampled"
        rows.append((pid, verdict, how, result.detail))
    print(f"{model.name}: {model.title}")
    print(text_table(("property", "verdict", "how", "detail"), rows))
    return code


def add_properties(p: argparse.ArgumentParser) -> None:
    """The arguments of ``verify properties MODEL``."""
    json_option(p)
    p.add_argument(
        "--samples",
        type=positive_int,
        default=2000,
        help="seeded random states for sampled quantities (default 2000)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the sampled states (default 0)")
    p.set_defaults(func=_cmd_properties)
