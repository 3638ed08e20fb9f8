"""The one ctypes wrapper of the generated C library: the model functions of
``bias_momentum.h`` (``bm_dynamics`` ... ``bm_charpoly_tilt_full``) and the
flight controller (``bm_ctrl_*``), in double or float, of a shared object
that :func:`derive.flight.build.shared_library` built.

The controller's structures are read from the generated header
(:mod:`derive.codegen.c_header`), so a header that does not match its
documentation fails its callers.
"""
import ctypes
import re

import numpy as np

from derive.codegen.c_backend import C_CONFIG
from derive.codegen import c_header as header
from derive.codegen.c_header import GEN_C


class LinkNames:
    """A ``ctypes.CDLL`` whose public functions are looked up by the names
    users write (``lib.bm_dynamics``): the header maps each to its
    precision's link name (``bm_dynamics_d``, ``bm_dynamics_f``), and the C
    backend's configuration is the one place that says how."""

    def __init__(self, cdll, precision, config=C_CONFIG):
        self._cdll, self._precision, self._config = cdll, precision, config

    def __getattr__(self, name):
        if name.startswith(self._config.prefix):
            name = self._config.link_name(name, self._precision)
        return getattr(self._cdll, name)


class CLib:
    """A shared object of the generated library, with ctypes types (``gen_c``:
    the folder whose header it was built from)."""

    #: Argument kinds of the model functions ("P": pointer to bm_real, "R": bm_real).
    MODEL_SIGNATURES = {
        "bm_dynamics": "PPPP",
        "bm_linear_model": "PRRPPP",
        "bm_transfer_polynomials": "PRPPPP",
        "bm_charpoly_pd": "PRRRRRP",
        "bm_charpoly_nutation": "PRRRRRRRP",
        "bm_charpoly_combined": "PRRRRRRRRP",
        "bm_dynamics_full": "PPPP",
        "bm_linear_model_full": "PRRPPP",
        "bm_charpoly_combined_full": "PRRRRRRRRP",
        "bm_disturbance_polynomials": "PRRRRRRRRPP",
        "bm_disturbance_polynomials_full": "PRRRRRRRRPP",
        "bm_linear_model_tilt": "PRRPPP",
        "bm_linear_model_tilt_full": "PRRPPP",
        "bm_charpoly_tilt": "PRRRRRRRRRRP",
        "bm_charpoly_tilt_full": "PRRRRRRRRRRP",
        "bm_env_torque": "PRRRRRRRP",
    }

    def __init__(self, path, precision="double", gen_c=GEN_C):
        self.precision, self.gen_c = precision, gen_c
        self.real = ctypes.c_float if precision == "float" else ctypes.c_double
        self.dtype = np.float32 if precision == "float" else np.float64
        self.lib = LinkNames(ctypes.CDLL(str(path)), precision)
        self._model_types()
        self._controller_types()

    # ------------------------------------------------------------ model

    def _model_types(self):
        kinds = {"P": ctypes.POINTER(self.real), "R": self.real}
        for name, sig in self.MODEL_SIGNATURES.items():
            try:
                f = getattr(self.lib, name)
            except AttributeError:      # a library of some sources (build_shared_edited)
                continue
            f.argtypes = [kinds[c] for c in sig]
            f.restype = ctypes.c_int

    def arr(self, values, n=None):
        a = np.ascontiguousarray(values if n is None else np.zeros(n), dtype=self.dtype)
        return a, a.ctypes.data_as(ctypes.POINTER(self.real))

    def dynamics(self, p, x, u):
        (pa, pp), (xa, xp), (ua, up) = self.arr(p), self.arr(x), self.arr(u)
        out, op = self.arr(None, 8)
        rc = self.lib.bm_dynamics(pp, xp, up, op)
        return rc, out.astype(float)

    def linear_model(self, p, h, eta):
        pa, pp = self.arr(p)
        A, Ap = self.arr(None, 36)
        B, Bp = self.arr(None, 30)
        c, cp = self.arr(None, 6)
        rc = self.lib.bm_linear_model(pp, h, eta, Ap, Bp, cp)
        return rc, A.reshape(6, 6).astype(float), B.reshape(6, 5).astype(float), c.astype(float)

    def transfer_polynomials(self, p, h):
        pa, pp = self.arr(p)
        outs = [self.arr(None, n) for n in (5, 5, 4, 7)]
        rc = self.lib.bm_transfer_polynomials(pp, h, *[o[1] for o in outs])
        return (rc, *[o[0].astype(float) for o in outs])

    def _charpoly(self, name, n, p, *scalars):
        pa, pp = self.arr(p)
        c, cp = self.arr(None, n)
        rc = getattr(self.lib, name)(pp, *scalars, cp)
        return rc, c.astype(float)

    def charpoly_pd(self, p, h, eta, kp, kd, k):
        return self._charpoly("bm_charpoly_pd", 7, p, h, eta, kp, kd, k)

    def charpoly_nutation(self, p, h, eta, kp, kd, knut, tau1, tau2):
        return self._charpoly("bm_charpoly_nutation", 9, p, h, eta, kp, kd, knut, tau1, tau2)

    def charpoly_combined(self, p, h, eta, kp, kd, k, knut, tau1, tau2):
        return self._charpoly("bm_charpoly_combined", 9, p, h, eta, kp, kd, k, knut, tau1,
                              tau2)

    # the general model (pf of 8 elements): same outputs as dynamics,
    # linear_model, charpoly_combined
    def dynamics_full(self, pf, x, u):
        (pa, pp), (xa, xp), (ua, up) = self.arr(pf), self.arr(x), self.arr(u)
        out, op = self.arr(None, 8)
        return self.lib.bm_dynamics_full(pp, xp, up, op), out.astype(float)

    def linear_model_full(self, pf, h, eta):
        pa, pp = self.arr(pf)
        (A, Ap), (B, Bp), (c, cp) = (self.arr(None, n) for n in (36, 30, 6))
        rc = self.lib.bm_linear_model_full(pp, h, eta, Ap, Bp, cp)
        return rc, A.reshape(6, 6).astype(float), B.reshape(6, 5).astype(float), c.astype(float)

    def charpoly_combined_full(self, pf, *gains):
        return self._charpoly("bm_charpoly_combined_full", 9, pf, *gains)

    def _disturbance(self, name, p, *scalars):
        pa, pp = self.arr(p)
        (den, dp), (num, np_) = self.arr(None, 9), self.arr(None, 81)
        rc = getattr(self.lib, name)(pp, *scalars, dp, np_)
        return rc, den.astype(float), num.reshape(9, 9).astype(float)

    def disturbance_polynomials(self, p, h, eta, kp, kd, k, knut, tau1, tau2):
        """``(rc, den (9,), num (9, 9))``, row ``3 i + j`` from torque j to angle i."""
        return self._disturbance("bm_disturbance_polynomials", p, h, eta, kp, kd, k, knut,
                                 tau1, tau2)

    def disturbance_polynomials_full(self, pf, *gains):
        return self._disturbance("bm_disturbance_polynomials_full", pf, *gains)

    # the wheel-tilt loop: z_t = [z, delta_eta] (7), 10 coefficients
    def _linear_tilt(self, name, p, h, eta):
        pa, pp = self.arr(p)
        (A, Ap), (B, Bp), (c, cp) = (self.arr(None, n) for n in (49, 35, 7))
        rc = getattr(self.lib, name)(pp, h, eta, Ap, Bp, cp)
        return rc, A.reshape(7, 7).astype(float), B.reshape(7, 5).astype(float), c.astype(float)

    def linear_model_tilt(self, p, h, eta):
        return self._linear_tilt("bm_linear_model_tilt", p, h, eta)

    def linear_model_tilt_full(self, pf, h, eta):
        return self._linear_tilt("bm_linear_model_tilt_full", pf, h, eta)

    def charpoly_tilt(self, p, *args):
        return self._charpoly("bm_charpoly_tilt", 10, p, *args)

    def charpoly_tilt_full(self, pf, *args):
        return self._charpoly("bm_charpoly_tilt_full", 10, pf, *args)

    def env_torque(self, x, nu, T, Ti):
        """``(rc, torque (3,))`` of ``bm_env_torque``: the body torque ``T``
        plus the inertially fixed ``Ti`` at orbit angle ``nu`` and attitude ``x[0:3]``."""
        (xa, xp), (out, op) = self.arr(x), self.arr(None, 3)
        rc = self.lib.bm_env_torque(xp, nu, *T, *Ti, op)
        return rc, out.astype(float)

    # ------------------------------------------------------------ controller

    def _controller_types(self):
        real = self.real
        self.param_names = header.struct_fields("bm_ctrl_params", self.gen_c)
        self.ncoef = header.define("BM_CTRL_NCOEF", self.gen_c)
        self.nmem = header.define("BM_CTRL_NMEM", self.gen_c)

        class Params(ctypes.Structure):
            _fields_ = [(n, real) for n in self.param_names]

        fields = []
        for f in header.struct_fields("bm_ctrl_state", self.gen_c):
            m = re.match(r"(\w+)\[(\w+)\]$", f)
            if m:
                fields.append((m.group(1), real * header.define(m.group(2), self.gen_c)))
            else:
                fields.append((f, real))

        class State(ctypes.Structure):
            _fields_ = fields

        self.Params, self.State = Params, State
        P, S = ctypes.POINTER(Params), ctypes.POINTER(State)
        L = self.lib
        if not hasattr(L, "bm_ctrl_init"):
            return                      # a library without the controller's source
        L.bm_ctrl_validate.argtypes = [P]
        L.bm_ctrl_init.argtypes = [P, S]
        L.bm_ctrl_reset.argtypes = [S]
        L.bm_ctrl_step.argtypes = [P, S, real, real, real, ctypes.POINTER(real)]
        L.bm_ctrl_step_tilt.argtypes = [P, S, real, real, real, ctypes.POINTER(real),
                                        ctypes.POINTER(real)]
        for fn in (L.bm_ctrl_validate, L.bm_ctrl_init, L.bm_ctrl_reset, L.bm_ctrl_step,
                   L.bm_ctrl_step_tilt):
            fn.restype = ctypes.c_int

    def params(self, **values):
        prm = self.Params()
        for n, v in values.items():
            if n not in self.param_names:
                raise KeyError(n)
            setattr(prm, n, float(v))
        return prm

    def init(self, prm):
        st = self.State()
        rc = self.lib.bm_ctrl_init(ctypes.byref(prm), ctypes.byref(st))
        return rc, st

    def step(self, prm, st, theta, phi, theta_ref=0.0):
        out = self.real(0.0)
        rc = self.lib.bm_ctrl_step(ctypes.byref(prm), ctypes.byref(st), theta, phi,
                                   theta_ref, ctypes.byref(out))
        return rc, out.value

    def step_tilt(self, prm, st, theta, phi, theta_ref=0.0):
        """``bm_ctrl_step_tilt``: ``(code, hdot_cmd, etadot_cmd)``."""
        hd, ed = self.real(0.0), self.real(0.0)
        rc = self.lib.bm_ctrl_step_tilt(ctypes.byref(prm), ctypes.byref(st), theta, phi,
                                        theta_ref, ctypes.byref(hd), ctypes.byref(ed))
        return rc, hd.value, ed.value

    def run(self, prm, st, theta, phi, theta_ref=None):
        """Step through sequences; returns (codes, commands) as lists."""
        theta_ref = [0.0] * len(theta) if theta_ref is None else theta_ref
        codes, cmds = [], []
        for a, b, c in zip(theta, phi, theta_ref):
            rc, u = self.step(prm, st, float(a), float(b), float(c))
            codes.append(rc)
            cmds.append(u)
        return codes, cmds
