"""No module of the package defines a top-level name twice: a second ``def``
of the same name silently replaces the first (one owner per concept)."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _duplicates(path):
    seen, dup = set(), []
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)):
            if node.name in seen:
                dup.append(node.name)
            seen.add(node.name)
    return dup


def test_no_top_level_name_is_defined_twice():
    found = {str(p.relative_to(ROOT)): d for p in sorted((ROOT / "derive").rglob("*.py"))
             if (d := _duplicates(p))}
    assert not found, found
