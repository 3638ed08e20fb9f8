"""`make docs`: write the transcripts in docs/ from real runs.

Each document is a jinja2 template in ``docs/templates/`` holding the prose;
its ``run("...")`` calls execute the exact command line shown, from the
repository root and with relative paths only, and insert the real output
(stdout and stderr in the order a terminal shows them).  ``python`` in a
command line is the interpreter that runs this script (the project's
``.venv`` under ``make docs``).  Numbers quoted in the prose are read from
those runs (``run(...).json``), never typed into the templates.

    python docs/make_docs.py               # write every docs/*.md
    python docs/make_docs.py tune c        # only docs/tune.md and docs/c.md
    python docs/make_docs.py --out DIR     # write into DIR
    python docs/make_docs.py --check       # write nothing: compare (make docs DOCS_ARGS=--check)

The README's findings (between :data:`README_MARKS`) are the document
``README``: ``docs/templates/README_findings.md.j2`` rendered from runs like
the others and written into ``README.md`` (into ``DIR/README.md`` with
``--out``), so that every number the README states is computed.

Run times vary from run to run.  The tools print them in a few recognisable
forms (``[  12.3 s]``, ``in 12.4 s``, ``(0.17 s)``, ``, 0.7 s)``, a JSON
``"seconds"``); :func:`normalise` replaces each by a placeholder, and
``--check`` compares regenerated and committed files after :func:`normalise`
(:func:`stale_diff`: numbers within ``freshness.RTOL``), exit status 1
naming each stale file with its diff (CI runs it).  After any change to the code, ``make docs`` rewrites every
transcript in one command.
"""
import argparse
import contextlib
import difflib
import importlib.util
import tempfile
import io
import json
import math
import os
import re
import shlex
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import jinja2

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

_spec = importlib.util.spec_from_file_location("freshness", DOCS / "freshness.py")
freshness = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(freshness)
TEMPLATES = DOCS / "templates"

#: The documents, in the order `make docs` lists them: name -> what it shows.
DOCUMENTS = {
    "analyze": "python -m derive analyze: the paper's design, --json, the SI and LEO examples",
    "tune": "python -m derive tune: text, --json, --tune-pd",
    "figures": "python -m derive figures: the paper's figures and the tuned design",
    "casadi": "the generated CasADi functions: five lines, python-control",
    "c": "the C library: a five-line main, make c-example",
    "model": "what the model is: state, wheel, neglected effects, eta != 0",
    "montecarlo": "python -m derive montecarlo: a campaign on the GEO solar case, its summary "
                  "and figures, --resume, --replay",
}

#: The README's findings (see the module text), written after the documents.
README = "README"

#: The README's findings: written between these two lines of README.md.
README_MARKS = ("<!-- The findings below are written by `make docs` from "
                "docs/templates/README_findings.md.j2 and real runs: do not edit them. -->",
                "<!-- End of what `make docs` writes. -->")

#: Documents in docs/ that another command writes (not from a template here).
WRITTEN_ELSEWHERE = {
    "validate": "make validate (derive/analysis/sim/validate.py): the cross-check against Basilisk",
    "target": "make target (derive/target/run.py): the C on the emulated Cortex-M4F and M7",
    "prove": "make prove (prove/run.py): Frama-C EVA's alarms per generated C function",
}

#: Every form in which a run time appears in a transcript, and its placeholder.
TIMINGS = (
    (re.compile(r"\[\s*\d+(?:\.\d+)? s\]"), "[ <time> s]"),
    (re.compile(r"\bin \d+(?:\.\d+)? s\b"), "in <time> s"),
    (re.compile(r"\(\d+(?:\.\d+)? s\)"), "(<time> s)"),
    (re.compile(r", \d+(?:\.\d+)? s\)"), ", <time> s)"),
    (re.compile(r'"seconds": [-+0-9.eE]+'), '"seconds": <time>'),
    (re.compile(r"\d+(?:\.\d+)? runs/s, ETA (?:\d+ s|-)"), "<rate> runs/s, ETA <time> s"),
)

HEADER = ("<!-- docs/{name}.md is written by `make docs` (docs/make_docs.py) from "
          "docs/templates/{name}.md.j2 and real runs: do not edit it. -->\n\n")


def normalise(text):
    """`text` with every run time replaced by a placeholder (see TIMINGS)."""
    for pattern, placeholder in TIMINGS:
        text = pattern.sub(placeholder, text)
    return text


def _environment():
    """The commands' environment: no make nesting (it would print the
    working directory), unbuffered Python so stderr and stdout interleave as
    in a terminal, a non-interactive matplotlib backend."""
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MAKELEVEL", "MFLAGS")}
    env.update(PYTHONUNBUFFERED="1", MPLBACKEND="Agg")
    return env


def _machine_paths():
    """Strings that must not appear in a transcript (this machine's folders)."""
    found = {str(ROOT), str(Path.home()), str(Path(sys.executable).parent)}
    return sorted(p for p in found if len(p) > 1)


#: Run ``python -m derive ...`` lines through the toolkit's entry point in
#: this process (:func:`_in_process`), not in a new interpreter: what the
#: freshness test does (``write(..., in_process=True)``) to spare an
#: interpreter start per command; ``make docs`` starts one per command.
IN_PROCESS = False


def _in_process(argv):
    """``(exit status, stdout and stderr in the order written)`` of ``python
    -m derive ARGV`` run by its ``main`` here, from the repository root."""
    from derive.__main__ import main
    out = io.StringIO()
    with contextlib.chdir(ROOT), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(out):
        try:
            rc = main(argv)
        except SystemExit as e:
            rc = e.code
    return rc, out.getvalue()


class Run:
    """One command run from the repository root, and its output."""

    def __init__(self, command, shell=False, expect=0):
        self.command = command
        argv = command if shell else shlex.split(command)
        if IN_PROCESS and not shell and argv[:3] == ["python", "-m", "derive"]:
            rc, output = _in_process(argv[3:])
        else:
            if not shell and argv[0] == "python":
                argv[0] = sys.executable
            proc = subprocess.run(argv, shell=shell, cwd=ROOT, env=_environment(),
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            rc, output = proc.returncode, proc.stdout
        self.output = output.rstrip("\n")
        if rc != expect:
            raise RuntimeError(f"`{command}` exited with {rc} "
                               f"(expected {expect}):\n{self.output}")
        for path in _machine_paths():
            if path in self.output:
                raise RuntimeError(f"`{command}` printed a path of this machine; "
                                   "run it with relative paths")

    @property
    def block(self):
        """The command line and its whole output, as a console block."""
        shown = f"$ {self.command}\n{self.output}" if self.output else f"$ {self.command}"
        return f"```console\n{shown}\n```"

    @property
    def json(self):
        """The output parsed as JSON (from its first line that opens an
        object: progress lines on stderr may come before it)."""
        text = self.output
        start = 0 if text.startswith("{") else text.index("\n{") + 1
        return json.loads(text[start:])

    def excerpt(self, keys):
        """A console block with only `keys` of the JSON output (dotted keys
        reach into nested objects), in the given order."""
        data, picked = self.json, {}
        for key in keys:
            src, dst = data, picked
            *parents, leaf = key.split(".")
            for p in parents:
                src, dst = src[p], dst.setdefault(p, {})
            dst[leaf] = src[leaf]
        text = json.dumps(picked, indent=2, ensure_ascii=False)
        return f"```console\n$ {self.command}      # excerpt\n{text}\n```"


_RUNS = {}
_RUNS_LOCK = threading.Lock()


def run(command, shell=False, expect=0):
    """The :class:`Run` of ``command``, run once per process: documents that
    quote the same command share its run (the first asks, the others wait)."""
    key = (command, shell, expect)
    with _RUNS_LOCK:
        slot = _RUNS.setdefault(key, [threading.Lock(), None])
    with slot[0]:
        if slot[1] is None:
            slot[1] = Run(command, shell, expect)
    return slot[1]


def nutation_real(loop):
    """Real part of the nutation pole of an ``analyze --json`` loop object."""
    return loop["poles"][loop["modes"].index("nutation")][0]


def include(path, language):
    """The file at `path` (relative to the repository root) as a code block."""
    return f"```{language}\n{(ROOT / path).read_text().rstrip()}\n```"


def fresh(folder):
    """Remove ``folder`` (relative to the repository root, below ``build/``)
    so that a command that keeps what it wrote there (a campaign's folder)
    starts anew; returns ``""`` (for a template)."""
    import shutil
    path = (ROOT / folder).resolve()
    if (ROOT / "build").resolve() not in path.parents:
        raise RuntimeError(f"fresh: {folder} is not below build/")
    shutil.rmtree(path, ignore_errors=True)
    return ""


def publish(src, dst):
    """Copy the file ``src`` to ``dst`` (relative to the repository root, ``dst``
    below ``docs/``); returns ``dst`` relative to ``docs/`` (a link)."""
    import shutil
    target = ROOT / dst
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(ROOT / src, target)
    return target.relative_to(DOCS).as_posix()


def render(name):
    """The text of docs/`name`.md, running its commands."""
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES),
                             undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    env.globals.update(run=run, include=include, nutation_real=nutation_real, pi=math.pi,
                       fresh=fresh, publish=publish)
    if name == "README":
        return env.get_template("README_findings.md.j2").render()
    return HEADER.format(name=name) + env.get_template(f"{name}.md.j2").render()


def splice_readme(findings, readme):
    """``readme`` with the text between :data:`README_MARKS` replaced by ``findings``."""
    start, end = (readme.index(m) for m in README_MARKS)
    head = readme[:start + len(README_MARKS[0])]
    return f"{head}\n{findings.strip()}\n{readme[end:]}"


def _target(name, out):
    """Where document ``name`` goes in folder ``out``."""
    if name == "README":
        return (ROOT if out == DOCS else out) / "README.md"
    return out / f"{name}.md"


def write(names, out, in_process=False):
    """Render `names` in parallel (each document's commands run in order) and
    write them into `out`; return the paths written. With `in_process`, the
    toolkit's commands run in this process (:data:`IN_PROCESS`), the
    documents one after the other (a run owns this process's stdout and
    stderr)."""
    global IN_PROCESS
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()

    def one(name):
        text = render(name)
        path = _target(name, out)
        if name == "README":
            text = splice_readme(text, (ROOT / "README.md").read_text())
        path.write_text(text)
        print(f"docs: [{time.perf_counter() - start:6.1f} s] wrote {path.name}", file=sys.stderr)
        return path

    if in_process:
        IN_PROCESS = True
        try:
            return [one(name) for name in names]
        finally:
            IN_PROCESS = False
    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
        return list(pool.map(one, names))


def stale_diff(name, fresh_dir):
    """The unified diff of the committed and the fresh document ``name``,
    empty when they agree but for run times, the search's work counters and
    numbers within :data:`freshness.RTOL` (or one unit of the last printed
    place): digits a BLAS kernel or a processor decides are not compared."""
    rel = "README.md" if name == README else f"docs/{name}.md"
    committed = normalise((ROOT / rel).read_text())
    fresh = normalise((Path(fresh_dir) / Path(rel).name).read_text())
    if not freshness.text_differences(fresh, committed):
        return ""
    return "".join(difflib.unified_diff(committed.splitlines(keepends=True),
                                        fresh.splitlines(keepends=True),
                                        f"{rel} (committed)", f"{rel} (make docs now)"))


def check(names):
    """Regenerate ``names`` into a temporary folder and compare (:func:`stale_diff`);
    returns the exit status: 0 when every one is fresh, else 1 (the diffs printed)."""
    with tempfile.TemporaryDirectory() as tmp:
        write(names, Path(tmp))
        stale = [(n, d) for n in names if (d := stale_diff(n, tmp))]
    for name, diff in stale:
        print(diff, end="", file=sys.stderr)
    if stale:
        print(f"docs: stale: {', '.join(n for n, _ in stale)}: run `make docs` and commit",
              file=sys.stderr)
        return 1
    print(f"docs: {len(names)} documents up to date", file=sys.stderr)
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(prog="docs/make_docs.py", description=__doc__.split("\n")[0])
    every = [*DOCUMENTS, README]
    ap.add_argument("names", nargs="*", metavar="NAME",
                    help=f"documents to write (default all: {', '.join(every)})")
    ap.add_argument("--out", type=Path, default=DOCS, help="output folder (default docs/)")
    ap.add_argument("--check", action="store_true",
                    help="write nothing: regenerate into a temporary folder and compare with "
                         "docs/ and the README (run times aside); exit status 1 when stale")
    args = ap.parse_args(argv)
    unknown = [n for n in args.names if n not in every]
    if unknown:
        ap.error(f"unknown document {', '.join(unknown)}; expected some of {', '.join(every)}")
    if args.check:
        return check(args.names or every)
    write(args.names or every, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
