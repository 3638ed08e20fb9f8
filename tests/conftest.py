"""The fixtures of the test suite, each defined once, here.

Session-scoped: the symbolic derivation, the generated CasADi module, the
generated C library compiled once per precision (model functions and
controller in one shared object, the strict flags of
``derive/codegen/cflags.txt``), a fresh emission of ``generated/``, one
cppcheck run (its MISRA addon included) over the library, the paper's
spacecraft and its analysis.

``make test`` runs the suite on every core (pytest-xdist, ``--dist
loadgroup``). Each test module is one group, so a module's fixtures are
built once, on one worker; the tests that share an expensive session
fixture across modules (:data:`SHARED_GROUPS`) form one group, so that
fixture too is built once. ``-n 0`` runs the same suite serially.
"""
import os
import sys
from pathlib import Path

import pytest

# One BLAS thread per test process, as the command line sets it
# (derive/__main__.py): the workers of a parallel run each have a core, and
# the matrices are small. Set before NumPy loads; subprocesses inherit it.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

#: Session fixtures worth building once for the whole run, not once per
#: worker: the tests that use one run on the same worker.
SHARED_GROUPS = {"fresh_generated": "fresh_generated", "cppcheck_findings": "cppcheck"}


def pytest_collection_modifyitems(config, items):
    """Give every test its xdist group: a module any of whose tests uses a
    shared fixture (:data:`SHARED_GROUPS`) joins that fixture's group,
    every other module is a group of its own."""
    group = {}
    for item in items:
        name = item.module.__name__
        shared = [g for f, g in SHARED_GROUPS.items() if f in item.fixturenames]
        if shared or name not in group:
            group[name] = shared[0] if shared else group.get(name, name)
    for item in items:
        item.add_marker(pytest.mark.xdist_group(group[item.module.__name__]))
    # the longest groups first, so that the workers end together (the
    # scheduler hands groups out in this order as workers come free)
    rank = {g: i for i, g in enumerate(LONG_GROUPS)}
    items.sort(key=lambda it: rank.get(group[it.module.__name__], len(LONG_GROUPS)))


#: The groups that take longest (``--durations``), longest first.
LONG_GROUPS = ("test_docs_fresh", "cppcheck", "test_install", "test_controller_tilt", "test_tune_pointing", "test_tune", "fresh_generated",
               "test_cli_errors", "test_figures_pointing", "test_controller")


def once_per_run(tmp_path_factory, name, make):
    """``make()``, computed once for the whole test run: serially, here; on
    the workers of a parallel run (pytest-xdist), by the first worker that
    asks, the others loading its pickle from the run's shared temporary
    folder (a lock file orders them)."""
    import fcntl
    import os
    import pickle
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        return make()
    root = tmp_path_factory.getbasetemp().parent
    path = root / f"{name}.pickle"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if path.is_file():
            return pickle.loads(path.read_bytes())
        value = make()
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_bytes(pickle.dumps(value))
        os.replace(tmp, path)
        return value


@pytest.fixture(scope="session")
def derivation(tmp_path_factory):
    """The symbolic derivation, run once per test run (:func:`once_per_run`:
    the workers of a parallel run share it)."""
    from derive.model import pipeline
    return once_per_run(tmp_path_factory, "derivation", pipeline.run)


@pytest.fixture(scope="session")
def cm():
    """The generated CasADi module."""
    from generated import casadi_model
    return casadi_model


@pytest.fixture(scope="session")
def clibs(tmp_path_factory):
    """The whole generated C library (model and controller) as a shared
    object per precision, built once with the strict flags: ``{precision:
    CLib}``."""
    from support import cbuild
    from derive.flight.clib import CLib
    if cbuild.CC is None:
        pytest.skip("no C compiler (gcc/cc) on PATH")
    paths = cbuild.build_shared_all(tmp_path_factory.mktemp("clib"))
    return {p: CLib(path, p) for p, path in paths.items()}


@pytest.fixture(scope="session")
def clib(clibs):
    """The generated C library in double."""
    return clibs["double"]


@pytest.fixture(scope="session")
def clib_float(clibs):
    """The generated C library compiled with -DBM_REAL_FLOAT."""
    return clibs["float"]


@pytest.fixture(scope="session")
def paper():
    """The paper's spacecraft (the bundled ``paper.toml``, the default of
    ``config.load()``)."""
    from derive.analysis.plant import config
    return config.example("paper")


@pytest.fixture(scope="session")
def paper_result(paper):
    """``analyze`` of the paper's spacecraft, computed once."""
    from derive.analysis.report import analyze
    return analyze.analyze(paper)


@pytest.fixture(scope="session")
def fresh_generated(tmp_path_factory, derivation):
    """``generated/`` as the session's derivation emits it now, into a
    temporary folder, once per run: what the freshness tests compare with
    the committed folder."""
    from derive.emit import build
    out = tmp_path_factory.mktemp("generated")
    build.build(out, quiet=True, derivation=derivation)
    return out


@pytest.fixture(scope="session")
def cppcheck_findings(tmp_path_factory):
    """cppcheck over every source of ``generated/c``, its checks warning,
    style, performance and portability, per precision: ``{"double": (exit
    status, output), "float": (...)}``. The double run carries the MISRA
    C:2012 addon in the same pass (it reads that analysis; its rules 2.5
    and 8.7 need every file in one run): its record is of the double
    configuration, whose code differs from float's only by ``bm_real`` and
    the literals' suffix (the addon on both found the same findings and
    took twice the time). The BM_TRIG_LIBM variants, which only map BM_SIN
    and BM_COS to libm, are left out (gcc -Werror builds them:
    test_build_options). The status is 0 when cppcheck ran to its end
    (findings do not change it); each finding is a line ``FINDING
    file:line: severity: message [id]``."""
    import shutil
    import subprocess
    from support import cbuild as cb
    if cb.CC is None:
        pytest.skip("no C compiler (gcc/cc) on PATH")
    # on a copy: the addon writes its .dump files beside the sources, which
    # the freshness tests, running meanwhile, would see in generated/c
    src = tmp_path_factory.mktemp("cppcheck") / "c"
    shutil.copytree(cb.GEN_C, src)
    common = [cb.cppcheck(), "--enable=warning,style,performance,portability", "--std=c99",
              "--language=c", "--inline-suppr", "--suppress=missingIncludeSystem",
              "--template=FINDING {file}:{line}: {severity}: {message} [{id}]", f"-I{src}"]
    runs = {"double": common + ["--max-configs=1", "--addon=misra"],
            "float": common + ["-DBM_REAL_FLOAT"]}
    procs = {p: subprocess.Popen(cmd + [str(src / s.name) for s in cb.sources()],
                                 stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True)
             for p, cmd in runs.items()}
    return {p: (proc.wait(), proc.stdout.read()) for p, proc in procs.items()}
