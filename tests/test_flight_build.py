"""``derive.flight``: the package's one C build helper and the header it
reads. A missing compiler or a failing compile is one ToolkitError (what
``make validate`` prints as its one line); the shared object it builds is
the library the one ctypes wrapper calls."""
import pytest

from derive.errors import ToolkitError
from derive.codegen import c_header as header
from derive.flight import build
from derive.flight.clib import CLib


def test_no_compiler_is_one_error(tmp_path, monkeypatch):
    monkeypatch.setattr(build, "CC", None)
    with pytest.raises(ToolkitError, match="no C compiler"):
        build.shared_library(tmp_path)


def test_a_failing_compile_names_the_folder_and_precision(tmp_path):
    (tmp_path / "bias_momentum.h").write_text("#error broken\n")
    (tmp_path / "bm_x.c").write_text('#include "bias_momentum.h"\n')
    with pytest.raises(ToolkitError, match=r"compiling .* \(float\) failed: .*broken") as err:
        build.shared_library(tmp_path / "..", "float", functions=("bm_x",), gen_c=tmp_path)
    assert "\n" not in str(err.value)


def test_controller_library_through_the_wrapper(tmp_path):
    """The controller's source alone, built with the strict flags and called
    through the wrapper: a zero design is rejected by init with the header's
    parameter error, the structures are the header's."""
    so = build.shared_library(tmp_path, "double", functions=("bm_controller",))
    clib = CLib(so, "double")
    assert clib.param_names == header.struct_fields("bm_ctrl_params")
    assert not hasattr(clib.lib, "bm_dynamics")            # only what was built
    rc, _ = clib.init(clib.params())
    assert rc == header.error_codes()["BM_ERR_PARAM"]


def test_header_lookups_fail_by_name():
    with pytest.raises(LookupError, match="BM_NO_SUCH"):
        header.define("BM_NO_SUCH")
    with pytest.raises(LookupError, match="no_struct"):
        header.struct_fields("no_struct")
