"""Stage: the report of a case, one document printed two ways (HTML and PDF).

``build_report(case)`` checks a case (properties, constants, theorems, and
optionally a simulation) and renders one self-contained HTML document from
the Jinja2 template shipped in ``verify/report/templates``: inline CSS,
equations and figures as inline SVG drawn by matplotlib, no script and no
external resource.  ``write_html`` writes that document, ``write_pdf``
prints the same document with WeasyPrint; both write atomically.
``write_bundled_reports`` regenerates every bundled case's report on a pool
of worker processes (:mod:`verify.report.batch`).  In
reading order the report holds

1. a summary box: each theorem's verdict, its tightest condition, and what
   to change where something fails (:mod:`verify.report.advice`);
2. provenance: versions, SHA-256 of the case and model files, command, date;
3. the model (M, C, G entry by entry, parameters, source, notes) and the case;
4. the structural property checks;
5. the certified constants and the audit of the constants the paper reports;
6. each theorem: gains, derived quantities, assumptions, conditions as
   formulas and with their numbers, margins, verdicts, and how the paper was read;
7. the tuned gains, when asked for (``tune=THEOREM``), beside the case's, with the re-check;
8. the simulation, when run: figures, the Lyapunov-like sequence, the integrator.
"""

from verify.report.batch import write_bundled_reports
from verify.report.build import Report, build_report
from verify.report.equations import MathError, expression_latex, to_mathtext
from verify.report.write import DEFAULT_FOLDER, report_paths, write_html, write_pdf

__all__ = [
    "DEFAULT_FOLDER",
    "MathError",
    "Report",
    "build_report",
    "expression_latex",
    "report_paths",
    "to_mathtext",
    "write_bundled_reports",
    "write_html",
    "write_pdf",
]
