import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(scope="session")
def derivation():
    """The symbolic derivation, run once per test session."""
    from derive import pipeline
    return pipeline.run()
