"""derive's second process (derive.emit.build._Beside, the report rendered
beside the emitters): its value, its errors, and its death, each as the
caller would see them without it."""
import multiprocessing as mp
import os

import pytest

from derive.emit import build
from derive.errors import InputError, ToolkitError


def test_value_and_time():
    b = build._Beside(lambda: "report text")
    value, seconds = b.result()
    b.close()
    assert value == "report text" and seconds >= 0.0


def test_error_is_raised_as_raised():
    def make():
        raise InputError("x: out of range")
    b = build._Beside(make)
    with pytest.raises(InputError, match="x: out of range"):
        b.result()
    b.close()


@pytest.mark.skipif((os.cpu_count() or 1) < 2 or "fork" not in mp.get_all_start_methods(),
                    reason="no second process here: the report is rendered in this one")
def test_a_process_that_dies_is_one_toolkit_error():
    b = build._Beside(lambda: os._exit(3))
    with pytest.raises(ToolkitError, match="status 3"):
        b.result()
    b.close()
