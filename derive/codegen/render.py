"""The jinja2 environment of the templates, and writing the files.

The templates (``templates/c``, ``templates/casadi``, ``templates/report``)
hold the syntax of each target and its shared macros (``macros.j2``); the
backends (:mod:`.c_backend`, :mod:`.casadi_backend`) fill them with view
dataclasses of names and printed expressions.
"""
from importlib import resources
from pathlib import Path

import jinja2

from derive.errors import OutputError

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


def _loader(templates):
    if isinstance(templates, str):
        return ResourceLoader(templates)
    return jinja2.FileSystemLoader(str(templates))


def environment(templates=TEMPLATES, *more):
    """The jinja2 environment: StrictUndefined, trim/lstrip blocks, '\\n' endings.

    ``templates`` is a package name (default: the toolkit's own templates,
    read with :mod:`importlib.resources`) or a folder (a :class:`pathlib.Path`);
    ``more`` are further packages or folders searched after it (a folder of
    extra templates can so import the toolkit's macros).
    """
    loader = _loader(templates)
    if more:
        loader = jinja2.ChoiceLoader([loader] + [_loader(t) for t in more])
    return jinja2.Environment(
        loader=loader,
        undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
        keep_trailing_newline=True, autoescape=False)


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
