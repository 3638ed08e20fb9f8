"""generated/ is exactly what `make derive` writes: regenerate and compare."""
from pathlib import Path

import pytest

from derive.emit import build

ROOT = Path(__file__).resolve().parents[1]
GEN = ROOT / "generated"


def _files(folder):
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")
            if p.is_file() and "figures" not in p.relative_to(folder).parts
            and "__pycache__" not in p.parts}


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    out = tmp_path_factory.mktemp("generated")
    build.build(out, quiet=True)
    return out


def test_same_file_list(fresh):
    assert _files(fresh) == _files(GEN), "generated/ is stale: run `make derive` and commit"


def test_byte_for_byte(fresh):
    stale = [f for f in sorted(_files(fresh))
             if (GEN / f).read_bytes() != (fresh / f).read_bytes()]
    assert not stale, f"generated/ is stale ({', '.join(stale)}): run `make derive` and commit"


def test_headers_carry_command_and_model_hash(fresh):
    for f in sorted(_files(fresh)):
        text = (fresh / f).read_text()
        assert "make derive" in text[:600], f
        assert "hash" in text[:600].lower(), f
