"""The bounds of ``bias_momentum.h`` are the ones the code uses: a library
built from a header whose ``BM_COS_PHI_MIN`` or ``BM_CTRL_PREWARP_MAX`` was
edited behaves by the edited value (the emitted guards name the constants;
they do not repeat their literals).
"""
import math

import pytest

from derive.model.validity import constant
from support import cbuild as cb
from derive.flight.clib import CLib

pytestmark = pytest.mark.skipif(cb.CC is None, reason="no C compiler (gcc/cc) on PATH")

# Table I's spacecraft at rest in the orbit frame (the test's inputs)
P_PAPER = [17581.0, 16533.0, 3529.0, 482.0, 7.2722e-5]


def _library(tmp_path, edits):
    """The model's dynamics and the controller (double) built from a copy of
    generated/c whose header has ``edits`` (``{constant name: new C value}``)
    applied."""
    return CLib(cb.build_shared_edited(tmp_path, edits, ("double",),
                                       functions=("bm_dynamics", "bm_controller"))["double"],
                "double")


def _roll_state(phi):
    return [0.0, phi, 0.0, 0.0, 0.0, P_PAPER[4], 475.0, 0.0]


def _ctrl_params(lib, prewarp):
    dt = 0.5
    return lib.params(kp=20.0, kd=150.0, k=1.0, knut=1e3, tau1=36.0, tau2=36.0, tau_d=dt / 2,
                      dt=dt, hdot_max=0.5, omega_pw=prewarp / dt)


@pytest.mark.slow
def test_editing_the_header_bounds_changes_the_behaviour(clib, tmp_path):
    """|cos(phi)| = cos(1.3) ~ 0.27 and omega_pw dt = 2 are accepted with the
    header as generated and refused with BM_COS_PHI_MIN = 0.5 and
    BM_CTRL_PREWARP_MAX = 1."""
    assert math.cos(1.3) > constant("BM_COS_PHI_MIN").value
    assert 2.0 < constant("BM_CTRL_PREWARP_MAX").value
    edited = _library(tmp_path, {"BM_COS_PHI_MIN": "BM_R(0.5)", "BM_CTRL_PREWARP_MAX": "BM_R(1.0)"})
    u = [0.0] * 5
    assert clib.dynamics(P_PAPER, _roll_state(1.3), u)[0] == cb.BM_OK
    assert edited.dynamics(P_PAPER, _roll_state(1.3), u)[0] == cb.ERROR_CODES["BM_ERR_SINGULAR"]
    assert edited.dynamics(P_PAPER, _roll_state(0.5), u)[0] == cb.BM_OK
    assert clib.lib.bm_ctrl_validate(_ctrl_params(clib, 2.0)) == cb.BM_OK
    assert edited.lib.bm_ctrl_validate(_ctrl_params(edited, 2.0)) == cb.BM_ERR_PARAM
    assert edited.lib.bm_ctrl_validate(_ctrl_params(edited, 0.5)) == cb.BM_OK
