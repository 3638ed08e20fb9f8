"""The tests' shared C builds (``tests/support/cbuild.py``): a build kept
between sessions is reused only for the same compiler, command and
``generated/c`` bytes."""
import os
import shutil
from pathlib import Path

from support import cbuild


def test_build_key_follows_every_generated_byte_and_the_command(tmp_path, monkeypatch):
    gen = tmp_path / "c"
    shutil.copytree(cbuild.GEN_C, gen)
    monkeypatch.setattr(cbuild, "GEN_C", gen)
    cmd, out = cbuild.shared_command(tmp_path / "a", "double")
    key = cbuild.build_key(cmd, out)
    cmd_b, out_b = cbuild.shared_command(tmp_path / "b", "double")
    assert cbuild.build_key(cmd_b, out_b) == key          # the output folder is not the build
    assert cbuild.build_key(*cbuild.shared_command(tmp_path / "a", "float")) != key
    src = gen / "bm_dynamics.c"
    src.write_bytes(src.read_bytes() + b"\n")
    assert cbuild.build_key(cmd, out) != key
    (gen / "extra.h").write_text("")
    src.write_bytes(src.read_bytes()[:-1])
    assert cbuild.build_key(cmd, out) != key


def test_cached_build_is_reused_and_new_one_stored(tmp_path, monkeypatch):
    """The first session compiles every source in both precisions, links
    both shared objects and stores them; the second builds nothing and gets
    the stored ones."""
    calls = []

    def fake_build(cmds):
        calls.append(len(cmds))
        for cmd in cmds:
            Path(cmd[-1]).write_bytes(b"so")

    monkeypatch.setattr(cbuild, "run_all", fake_build)
    out1, out2 = tmp_path / "out1", tmp_path / "out2"
    out1.mkdir()
    out2.mkdir()
    first = cbuild.build_shared_all(out1, cache=tmp_path / "cache")
    second = cbuild.build_shared_all(out2, cache=tmp_path / "cache")
    assert first == second and all(p.read_bytes() == b"so" for p in first.values())
    assert calls == [2 * len(cbuild.sources()), 2]   # objects, then links; then nothing


def test_cache_keeps_the_current_and_a_few_recent_builds(tmp_path):
    """Old builds are removed beyond the few most recent; the current ones stay."""
    dirs = []
    for i in range(cbuild.CACHE_KEEP + 3):
        d = tmp_path / f"key{i}"
        d.mkdir()
        os.utime(d, (1000 + i, 1000 + i))
        dirs.append(d)
    cbuild._prune(tmp_path, keep={dirs[0]})
    left = sorted(d.name for d in tmp_path.iterdir())
    assert left == sorted([dirs[0].name] + [d.name for d in dirs[-cbuild.CACHE_KEEP:]])
