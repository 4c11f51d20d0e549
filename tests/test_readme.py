"""The README's Python examples run, and what their comments state is what they return."""

from __future__ import annotations

import ast
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
_BLOCK = re.compile(r"^```python\n(.*?)^```", re.DOTALL | re.MULTILINE)


def _claim(comment: str) -> tuple[bool, object]:
    """The value a comment states in its first word (``True``, ``"holds"``, ``0``), if any."""
    head = re.split(r"[:,]|\s(?=[^\"']*$)", comment.strip(), maxsplit=1)[0].strip()
    try:
        return True, ast.literal_eval(head)
    except (ValueError, SyntaxError):
        return False, None


def _statements(source: str):
    """Each top-level statement with the value its trailing comment states, when it does."""
    lines = source.splitlines()
    for node in ast.parse(source).body:
        line = lines[node.end_lineno - 1]
        comment = line.partition("  # ")[2]
        stated, value = _claim(comment) if comment and isinstance(node, ast.Expr) else (False, 0)
        yield node, stated, value


def test_the_python_examples_run_and_their_comments_hold(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the examples write their figures here
    blocks = _BLOCK.findall(README.read_text(encoding="utf-8"))
    assert len(blocks) >= 2
    namespace: dict[str, object] = {}
    checked = 0
    for block in blocks:
        for node, stated, value in _statements(block):
            if stated:
                result = eval(compile(ast.Expression(node.value), "README.md", "eval"), namespace)
                assert result == value, ast.unparse(node)
                checked += 1
            else:
                exec(compile(ast.Module([node], []), "README.md", "exec"), namespace)
    assert checked >= 6
    assert (tmp_path / "doilc-region.svg").stat().st_size > 0


def test_a_comment_states_its_first_word_only_when_it_is_a_value():
    assert _claim(' "holds": sigma^2 >= 2 psi') == (True, "holds")
    assert _claim(" 0, a sympy number") == (True, 0)
    assert _claim(" False for the printed PUMA entries") == (True, False)
    assert _claim(" CheckReport: theorems, conditions")[0] is False
    assert _claim(" the map as a Figure")[0] is False
