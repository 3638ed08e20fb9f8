"""``make target`` (beyond the paper): the driver's pieces without the cross
tools, and, with them, the run on the emulated Cortex-M4F and M7 whose table
``docs/target.md`` must be fresh."""
import subprocess
import sys

import pytest

from derive.target import run

ROOT = run.ROOT


def test_missing_tool_is_one_line(tmp_path, monkeypatch, capsys):
    """Without the cross tools on PATH the driver prints one line naming the
    tool and its Debian package, and exits 2 before building anything."""
    monkeypatch.setenv("PATH", str(tmp_path))
    assert run.main([]) == 2
    out = capsys.readouterr()
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and "arm-none-eabi-gcc" in lines[0] and "gcc-arm-none-eabi" in lines[0]
    assert out.out == ""


def test_ulp_distance():
    """Units in the last place across zero and between neighbours (float bits)."""
    one = 0x3F800000
    assert run.ulps(one, one + 3, 32) == 3
    assert run.ulps(0x00000001, 0x80000001, 32) == 2      # +min subnormal to -min subnormal
    assert run.ulps(0x80000000, 0x00000000, 32) == 0      # -0 and +0


@pytest.mark.slow
@pytest.mark.skipif(run.missing_tool() is not None,
                    reason=f"cross tools missing: {run.missing_tool()}")
def test_target_run_is_fresh_and_passes():
    """make target's checks on every target (controller bit-identical to the
    host, error codes equal, outputs within the stated ulp bound, no double
    reference in the float objects) and docs/target.md equal to its output."""
    res = subprocess.run([sys.executable, "-m", "derive.target.run", "--check"], cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert "FAIL" not in res.stderr, res.stderr
    assert res.returncode == 0, res.stdout + res.stderr
