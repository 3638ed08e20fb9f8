"""Write ``ctrl_golden.json``: commands of the zero-tilt flight controller
(the C ``bm_ctrl_step`` as it was before the wheel-tilt loop was added) on
fixed random parameter sets and sample sequences, in double, as hex floats.

The tests compare today's ``bm_ctrl_step`` and ``bm_ctrl_step_tilt`` (tilt
gains zero) with these commands bit for bit. The file is committed; the test
never regenerates it. To regenerate it, from the repository root::

    git show <commit before the tilt loop>:generated/c/bm_controller.c > OLD/bm_controller.c
    git show <same commit>:generated/c/bias_momentum.h > OLD/bias_momentum.h
    .venv/bin/python tests/data/make_ctrl_golden.py OLD

(OLD: a folder of your choice).
(the folder holds the two files of the zero-tilt controller; its
``bm_ctrl_params`` has the ten fields ``PARAMS`` below).
"""
import ctypes
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

#: The fields of the zero-tilt ``bm_ctrl_params``, in order.
PARAMS = ("kp", "kd", "k", "knut", "tau1", "tau2", "tau_d", "dt", "hdot_max", "omega_pw")
#: Sets and samples per set.
SETS, SAMPLES = 8, 200


def random_params(rng):
    """A valid, varied parameter set of the zero-tilt controller."""
    dt = float(rng.choice([0.05, 0.25, 0.5, 1.0]))
    tau1, tau2 = rng.uniform(0.5, 80.0, size=2)
    return dict(kp=rng.uniform(0.1, 50.0), kd=rng.uniform(1.0, 300.0),
                k=rng.uniform(-2.0, 2.0), knut=rng.uniform(-2e4, 2e4), tau1=tau1,
                tau2=tau2, tau_d=rng.uniform(0.1, 3.0) * dt, dt=dt,
                hdot_max=rng.uniform(0.05, 5.0),
                omega_pw=float(rng.uniform(0.001, 0.8) / dt) if rng.random() < 0.5 else 0.0)


def main(folder):
    folder = Path(folder)
    with tempfile.TemporaryDirectory() as tmp:
        lib = Path(tmp) / "libold.so"
        subprocess.run(["gcc", "-std=c99", "-O2", "-fPIC", "-shared", f"-I{folder}",
                        str(folder / "bm_controller.c"), "-lm", "-o", str(lib)], check=True)
        L = ctypes.CDLL(str(lib))
        real = ctypes.c_double

        class Params(ctypes.Structure):
            _fields_ = [(n, real) for n in PARAMS]

        class State(ctypes.Structure):       # larger than the old state: room to spare
            _fields_ = [("buf", real * 64)]

        rng = np.random.default_rng(20261213)
        runs = []
        for _ in range(SETS):
            d = random_params(rng)
            prm, st = Params(**d), State()
            assert L.bm_ctrl_init(ctypes.byref(prm), ctypes.byref(st)) == 0, d
            n = np.arange(SAMPLES)
            theta = 2e-3 * np.sin(0.07 * n) + rng.normal(0, 2e-4, SAMPLES)
            phi = 1e-3 * np.cos(0.05 * n) + rng.normal(0, 2e-4, SAMPLES)
            ref = np.where(n > SAMPLES // 2, 1e-3, 0.0)
            out, cmds = real(0.0), []
            for a, b, c in zip(theta, phi, ref):
                assert L.bm_ctrl_step(ctypes.byref(prm), ctypes.byref(st), real(a), real(b),
                                      real(c), ctypes.byref(out)) == 0
                cmds.append(out.value)
            runs.append({"params": {k: float(v).hex() for k, v in d.items()},
                         "theta": [float(x).hex() for x in theta],
                         "phi": [float(x).hex() for x in phi],
                         "theta_ref": [float(x).hex() for x in ref],
                         "hdot_cmd": [float(x).hex() for x in cmds]})
    out = Path(__file__).with_name("ctrl_golden.json")
    out.write_text(json.dumps({"about": "zero-tilt bm_ctrl_step commands, double, hex; "
                               "see make_ctrl_golden.py", "runs": runs}, separators=(",", ":")) + "\n")
    print(f"wrote {out} ({SETS} sets x {SAMPLES} samples)")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "generated/c")
