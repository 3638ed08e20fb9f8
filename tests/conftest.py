"""The fixtures of the test suite, each defined once, here.

Session-scoped: the symbolic derivation, the generated CasADi module, the
generated C library compiled once per precision (model functions and
controller in one shared object, the strict flags of
``tests/support/cflags.txt``), the paper's spacecraft and its analysis.
"""
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(scope="session")
def derivation():
    """The symbolic derivation, run once per test session."""
    from derive.model import pipeline
    return pipeline.run()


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
    from support.clib import CLib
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
    from derive.analysis import config
    return config.example("paper")


@pytest.fixture(scope="session")
def paper_result(paper):
    """``analyze`` of the paper's spacecraft, computed once."""
    from derive.analysis import analyze
    return analyze.analyze(paper)
