"""The tolerance helpers of the suite (``tests/support/approx.py``) accept
what a BLAS kernel or a pruned search changes and nothing else."""
from support import approx


def test_text_numbers_within_the_tolerance_or_the_last_place():
    want = "pole -2.68292224e-09 1/s, damping 0.2941, 512 points"
    assert not approx.text_differences("pole -2.68292226e-09 1/s, damping 0.2941, 512 points",
                                       want)
    assert not approx.text_differences("pole -2.68292224e-09 1/s, damping 0.2942, 512 points",
                                       want)              # one unit of the last place
    assert approx.text_differences("pole -2.68292224e-09 1/s, damping 0.2943, 512 points", want)
    assert approx.text_differences("pole -2.68292224e-09 1/s, damping 0.2941, 511 points", want)
    assert not approx.text_differences("pole -2.68e-09", "pole -2.68292224e-09")
    assert approx.text_differences("pole -2.67e-09", "pole -2.68292224e-09")
    assert approx.text_differences("pole -2.68292224e-09 1/s, damping 0.2941, 512 corners",
                                   want)                  # words are compared exactly
    assert approx.text_differences(want + "\nmore", want)  # and lines
    assert not approx.text_differences("-0.0000", "0.0000")


def test_work_counters_are_masked():
    want = "(1980 designs, 31104 corner evaluations) ratio 0.4"
    assert not approx.text_differences("(1980 designs, 31132 corner evaluations) ratio 0.4", want)
    assert approx.text_differences("(1980 designs, 31132 corner evaluations) ratio 0.5", want)


def test_json_floats_with_the_tolerance_and_the_rest_exactly():
    want = {"k": 12.928727817, "n": [1, 2], "ok": True, "name": "k+", "evaluations": 584}
    got = dict(want, k=12.928727817 * (1 + 3e-7), evaluations=590)
    assert approx.json_differences(got, want, rtol_of={"evaluations": 0.05}) == []
    assert approx.json_differences(got, want)             # 590 vs 584 at RTOL
    for bad in (dict(want, k=12.93), dict(want, ok=False), dict(want, name="k-"),
                dict(want, n=[1]), {**want, "extra": 1}, dict(want, ok=1)):
        assert approx.json_differences(bad, want, rtol_of={"evaluations": 0.05}), bad
