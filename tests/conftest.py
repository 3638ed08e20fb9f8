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
def cmodel(tmp_path_factory):
    """The generated model C, compiled in double with the strict flags."""
    import cbuild
    lib = cbuild.compile_library(tmp_path_factory.mktemp("c_double"), "double")
    return cbuild.Model(lib, "double")


@pytest.fixture(scope="session")
def cmodel_float(tmp_path_factory):
    """The generated model C, compiled with -DBM_REAL_FLOAT."""
    import cbuild
    lib = cbuild.compile_library(tmp_path_factory.mktemp("c_float"), "float")
    return cbuild.Model(lib, "float")


@pytest.fixture(scope="session")
def cm():
    """The generated CasADi module."""
    from generated import casadi_model
    return casadi_model
