"""Write ``sim_golden.json``: short nonlinear runs of the paper's spacecraft
under the PD-plus-roll law and the network (the continuous law and the
sampled one), as they were before the wheel-tilt loop was added, as hex
floats. The tests fly the same runs with zero tilt gains and ask for the same
numbers bit for bit.

The file is committed; the test never regenerates it. To regenerate it, run
this script with the toolkit of the commit before the tilt loop first on the
import path, from outside the repository (the current folder comes first on
the import path)::

    mkdir OLD && git archive <commit before the tilt loop> | tar -x -C OLD
    cd SOMEWHERE_ELSE && PYTHONPATH=OLD <repo>/.venv/bin/python <repo>/tests/data/make_sim_golden.py

(OLD and SOMEWHERE_ELSE: folders of your choice.)
"""
import json
from pathlib import Path

import numpy as np

from derive.analysis.plant import config
from derive.analysis.sim import simulate

#: The runs: (name, law, design overrides, duration s, output points).
RUNS = (("continuous", "continuous", {"k": 1.0}, 400.0, 81),
        ("sampled", "sampled", {"k": 1.0, "knut": 2.0e4}, 200.0, None))


def main():
    sc = config.example("paper")
    out = {}
    for name, law, change, T, n in RUNS:
        d = {**sc.gains(), **change}
        kw = {"n": n} if n else {}
        r = simulate.simulate(sc, d, duration=T, law=law, **kw)
        out[name] = {"design": change, "duration": T, "n": n,
                     "t": [float(v).hex() for v in r.t],
                     "x": [[float(v).hex() for v in row] for row in r.x],
                     "h_dot": [float(v).hex() for v in r.h_dot]}
    path = Path(__file__).with_name("sim_golden.json")
    path.write_text(json.dumps(out, separators=(",", ":")) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
