"""The gains the bundled laws share, each once: the PD law (27) with the
roll weight of (25), the nutation network (37), the wheel-tilt loop. Their
ranges are the validity table's (:mod:`derive.model.validity`), their
defaults the paper's design (Sec. IV, :mod:`derive.model.paper`)."""
from derive.model.registry import Gain
from derive.model import paper, validity
from derive.model.symbols import k, kd, knut, kp, ktd, ktp, tau1, tau2


def _max(name):
    return validity.constant(name).value


def _symmetric(name, symbol, limit, default, doc):
    c = validity.constant(limit)
    return Gain(name, symbol, c.unit, -c.value, c.value, float(default), doc)


KP = _symmetric("kp", kp, "BM_KP_MAX", paper.PAPER_GAINS["kp"], "proportional gain of (27)")
KD = _symmetric("kd", kd, "BM_KD_MAX", paper.PAPER_GAINS["kd"], "derivative gain of (27)")
K = _symmetric("k", k, "BM_K_MAX", paper.PAPER_K, "roll weight of the error (25)")
KNUT = _symmetric("knut", knut, "BM_KNUT_MAX", paper.PAPER_NETWORK["knut"],
                  "gain of the nutation network (37)")
TAU1, TAU2 = (Gain(n, sym, "s", _max("BM_TAU_MIN"), _max("BM_TAU_MAX"),
                   float(paper.PAPER_NETWORK[n]), f"time constant {i} of the network (37)")
              for i, (n, sym) in enumerate((("tau1", tau1), ("tau2", tau2)), start=1))
KTP = _symmetric("ktp", ktp, "BM_KTP_MAX", 0.0, "wheel-tilt gain on roll")
KTD = _symmetric("ktd", ktd, "BM_KTD_MAX", 0.0, "wheel-tilt gain on the roll rate")
