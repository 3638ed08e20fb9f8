"""The nutation control network on roll (37)-(38): ``h_dot = C_pd(s)
(theta - theta_ref) + G_nut(s) phi``, ``G_nut = K_nut s / ((1 + tau1 s)(1 +
tau2 s))``; its closed loop is (41)."""
from derive.model.registry import Law, Section
from derive.model.registry.gains import KD, KNUT, KP, TAU1, TAU2
from derive.model.registry import sections as laws

_num, _den = laws.pd_section(filtered=True)
_nnum, _nden = laws.network_section()

#: Registration order among the bundled laws.
ORDER = 2

LAW = Law(
    name="nutation", title="PD law on pitch and the nutation network on roll",
    equation="(37)-(38), (41)",
    gains=(KP, KD, KNUT, TAU1, TAU2),
    sections=(Section("h_dot", "theta", _num, _den),
              Section("h_dot", "theta_ref", -_num, _den),
              Section("h_dot", "phi", _nnum, _nden)),
    generic=False)
