"""Fill the jinja2 templates with printed functions and write the files.

Templates hold layout only (loops and names); everything that prints an
expression happens here, through :mod:`.printers`.
"""
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import List, Tuple

import jinja2

from derive.errors import OutputError
from derive.codegen import printers

#: The package that holds the templates: the repository's top-level
#: ``templates/`` folder, installed as ``derive.templates`` (pyproject.toml).
TEMPLATES = "derive.templates"


class ResourceLoader(jinja2.BaseLoader):
    """Templates read through :mod:`importlib.resources` from a package, so
    that they are found the same way in an editable and in a normal install
    (and in a zipped one)."""

    def __init__(self, package):
        self.package = package

    def get_source(self, environment, template):
        node = resources.files(self.package)
        for part in template.split("/"):
            node = node.joinpath(part)
        if not node.is_file():
            raise jinja2.TemplateNotFound(template)
        # bytes, decoded here: no newline translation, as FileSystemLoader
        return node.read_bytes().decode("utf-8"), str(node), lambda: True


def environment(templates=TEMPLATES):
    """The jinja2 environment: StrictUndefined, trim/lstrip blocks, '\\n' endings.

    ``templates`` is a package name (default: the toolkit's own templates,
    read with :mod:`importlib.resources`) or a folder (a :class:`pathlib.Path`).
    """
    if isinstance(templates, str):
        loader = ResourceLoader(templates)
    else:
        loader = jinja2.FileSystemLoader(str(templates))
    return jinja2.Environment(
        loader=loader,
        undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
        keep_trailing_newline=True, autoescape=False)


@dataclass
class PrintedC:
    name: str
    doc: str
    params: List[str]            # C parameter declarations
    arrays_in: List[str]         # input pointer names (NULL / finite checks)
    array_sizes_in: List[str]
    scalars_in: List[str]
    outputs: List[Tuple[str, str]]   # (name, size expression)
    unpack: List[Tuple[str, str]]    # (name, source)
    guards: List[Tuple[str, str, str]]  # (condition, code, doc)
    temps: List[Tuple[str, str]]
    assigns: List[Tuple[str, str]]
    ops: int
    arg_docs: List[Tuple[str, str]]
    guard_temps: List[Tuple[str, str]]   # temporaries the guards need, computed first


def _unpack(spec, used):
    """Code names for input symbols, and the unpacking lines for those used."""
    names, lines = {}, []
    for a in spec.inputs:
        for i, sym in enumerate(a.symbols):
            if a.scalar:
                names[sym] = a.name
            else:
                cname = a.element_names[i] if a.element_names else f"{a.name}{i}"
                names[sym] = cname
                if sym in used:
                    lines.append((cname, f"{a.name}[{i}]"))
    return names, lines


def print_c_function(spec, block, prefix="bm_"):
    """Print one FunctionSpec (its CSE ``block``) for the C template."""
    used = printers.used_symbols(block)
    names, unpack = _unpack(spec, used)
    ren = printers.rename_map(names)
    params, arrays, sizes, scalars, arg_docs = [], [], [], [], []
    for a in spec.inputs:
        if a.scalar:
            params.append(f"bm_real {a.name}")
            scalars.append(a.name)
        else:
            size = a.size_macro or str(a.size)
            params.append(f"const bm_real {a.name}[{size}]")
            arrays.append(a.name)
            sizes.append(size)
        arg_docs.append((a.name, a.doc))
    outputs = []
    for o in spec.outputs:
        size = o.size_macro or str(o.size)
        params.append(f"bm_real {o.name}[{size}]")
        outputs.append((o.name, size))
        arg_docs.append((o.name, o.doc))
    first, rest = printers.split_temps(block)
    guard_temps = [(str(t), printers.print_c(e, ren)) for t, e in first]
    temps = [(str(t), printers.print_c(e, ren)) for t, e in rest]
    assigns, j = [], 0
    for o in spec.outputs:
        for i in range(o.size):
            assigns.append((f"{o.name}[{i}]", printers.print_c(block.outputs[j], ren)))
            j += 1
    guards = [(printers.print_c(c, ren), g.code, g.doc)
              for g, c in zip(spec.guards, block.conditions)]
    return PrintedC(prefix + spec.name, spec.doc, params, arrays, sizes, scalars, outputs,
                    unpack, guards, temps, assigns, block.op_count(), arg_docs,
                    guard_temps)


@dataclass
class PrintedCasadi:
    name: str
    doc: str
    inputs: List[Tuple[str, int]]
    unpack: List[Tuple[str, str]]
    temps: List[Tuple[str, str]]
    outputs: List[Tuple[str, str]]   # (name, CasADi expression of the whole output)
    ops: int


def print_casadi_function(spec, block):
    """Print one FunctionSpec (its CSE ``block``) for the CasADi template."""
    used = printers.used_symbols(block)
    names, unpack = {}, []
    for a in spec.inputs:
        for i, sym in enumerate(a.symbols):
            if a.scalar:
                names[sym] = a.name
                continue
            cname = a.element_names[i] if a.element_names else f"{a.name}{i}"
            names[sym] = cname
            if sym in used:
                unpack.append((cname, f"{a.name}[{i}]"))
    ren = printers.rename_map(names)
    temps = [(str(t), printers.print_casadi(e, ren)) for t, e in block.temps]
    outs, j = [], 0
    for o in spec.outputs:
        items = [printers.print_casadi(block.outputs[j + i], ren) for i in range(o.size)]
        j += o.size
        col = f"ca.vertcat({', '.join(items)})"
        rows, cols = o.shape
        # row-major items: reshape column-major to (cols, rows), then transpose
        outs.append((o.name, col if cols == 1 else f"ca.reshape({col}, {cols}, {rows}).T"))
    inputs = [(a.name, a.size) for a in spec.inputs]
    return PrintedCasadi(spec.name, spec.doc, inputs, unpack, temps, outs, block.op_count())


def write(path, text):
    """Write ``text`` to ``path`` (UTF-8, '\\n'), creating folders; returns path.

    Raises :class:`derive.errors.OutputError` naming ``path`` when it cannot
    be written (a full disk, no permission, a file where a folder is wanted).
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
    except OSError as e:
        raise OutputError(f"cannot write {path}: {e.strerror or e}") from None
    return path
