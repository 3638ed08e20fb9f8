"""The toolkit's structure, read from the source (nothing run): imports go one
way, and no function is long.

* No cycle among the modules of ``derive/`` (imports at the top of a module
  and inside functions alike).
* The layers: ``derive.model`` (the symbolic model) imports no other layer
  of the toolkit (its registry of control laws, ``derive.model.registry``,
  included); ``derive.codegen`` (printers, templates, the backends'
  configurations) only the model; ``derive.emit`` (what is emitted) no
  ``analysis`` or ``target``; ``derive.analysis`` (the design tools, which
  call ``generated/``) no ``emit`` or ``target`` (the backends' names of the
  emitted functions it may read); ``derive.flight`` (the generated C built
  and called from Python) only the backends' configuration and flags, and
  the design tools call the C through it; ``derive.target`` (``make
  target``) sits on top.
* No production code (``derive/``, ``bench/``, ``prove/``, ``docs/``)
  imports or reads the tests (``tests/``).
"""
import ast
import functools
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DERIVE = ROOT / "derive"

#: What each layer may import of the toolkit (besides itself, derive.errors
#: and the generated package).
ALLOWED = {"model": set(), "codegen": {"model"}, "emit": {"model", "codegen"},
           "flight": {"codegen"}, "analysis": {"model", "codegen", "flight"},
           "target": {"model", "codegen", "emit", "flight", "analysis"},
           "campaign": {"model", "codegen", "emit", "flight", "analysis"}}


def _module(path):
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _imports(path):
    """Every module ``path`` imports (absolute names; relative ones resolved)."""
    mod = _module(path)
    package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            out.add(base)
            out |= {f"{base}.{a.name}" for a in node.names}
    return out


@functools.lru_cache(maxsize=1)
def _graph():
    mods = {_module(p): p for p in DERIVE.rglob("*.py")}
    graph = {}
    for name, path in mods.items():
        graph[name] = {m for m in _imports(path) if m in mods and m != name}
    return graph


def _layer(mod):
    parts = mod.split(".")
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in ALLOWED) else None


def test_no_import_cycle_in_derive():
    graph = _graph()
    # a package's __init__ imported by its own modules is not a cycle of theirs
    graph = {m: {t for t in ts if not m.startswith(t + ".")} for m, ts in graph.items()}
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for t in sorted(graph[m]):
            if state.get(t) == "open":
                cycles.append(stack[stack.index(t):] + [t])
            elif t not in state:
                visit(t)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def test_layers_import_downwards_only():
    wrong = []
    for mod, targets in _graph().items():
        layer = _layer(mod)
        if layer is None:
            continue
        for t in targets:
            other = _layer(t)
            if other is not None and other != layer and other not in ALLOWED[layer]:
                wrong.append(f"{mod} imports {t}")
    assert not wrong, "\n".join(sorted(wrong))


#: The sub-packages of derive.analysis, in import order: each imports only
#: those before it (and itself); ``derive.analysis.cli`` sits on top.
ANALYSIS_ORDER = ("plant", "loops", "sim", "design", "report")


def test_analysis_sub_packages_import_downwards():
    wrong = []
    rank = {p: i for i, p in enumerate(ANALYSIS_ORDER)}
    for mod, targets in _graph().items():
        parts = mod.split(".")
        if parts[:2] != ["derive", "analysis"] or len(parts) < 3:
            continue
        mine = rank.get(parts[2], len(ANALYSIS_ORDER))      # cli and the package: on top
        for t in targets:
            tp = t.split(".")
            if tp[:2] == ["derive", "analysis"] and len(tp) > 2 and tp[2] in rank \
                    and rank[tp[2]] > mine:
                wrong.append(f"{mod} imports {t}")
    assert not wrong, "\n".join(sorted(wrong))
    assert set(ANALYSIS_ORDER) <= {p.name for p in (DERIVE / "analysis").iterdir() if p.is_dir()}


def test_production_code_does_not_read_the_tests():
    found = []
    for folder in ("derive", "bench", "prove", "docs"):
        for path in (ROOT / folder).rglob("*.py"):
            text = path.read_text()
            mods = _imports(path)
            if any(m == "support" or m.startswith(("support.", "tests")) for m in mods) \
                    or '"tests"' in text or "'tests'" in text or '"tests/' in text:
                found.append(str(path.relative_to(ROOT)))
    assert not found, found


def test_the_graph_sees_the_imports():
    """The checks above read real edges: tune imports tune_box, figures
    imports figure_files, and a relative import is resolved."""
    graph = _graph()
    assert "derive.analysis.design.tune_box" in graph["derive.analysis.design.tune"]
    assert "derive.analysis.report.figure_files" in graph["derive.analysis.report.figures"]
    assert "derive.model" in {t.rpartition(".")[0] for t in graph["derive.emit.report"]}


#: The longest a function of derive/ may be, in lines of code (its
#: docstring aside: a long numpy-style docstring is documentation, not logic).
MAX_FUNCTION_LINES = 60


def _code_lines(node):
    n = node.end_lineno - node.lineno + 1
    body = node.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
            and isinstance(body[0].value.value, str):
        n -= body[0].end_lineno - body[0].lineno + 1
    return n


def test_no_function_over_60_lines_of_code():
    long = []
    for path in sorted(DERIVE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = _code_lines(node)
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name}: {n} lines")
    assert not long, "\n".join(long)
    # the count is of code: a function of 3 lines under a 40-line docstring is 3 lines
    tree = ast.parse('def f():\n    """' + "doc\n" * 40 + '"""\n    a = 1\n    return a\n')
    assert _code_lines(tree.body[0]) == 3
