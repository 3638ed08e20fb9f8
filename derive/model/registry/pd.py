"""The PD-plus-roll law (25)-(27): ``h_dot = C_pd(s) (theta - theta_ref + k
phi)``, ``C_pd = KP + KD s / (1 + tau_d s)`` (the ideal ``KP + KD s`` of (27)
at ``tau_d = 0``); its closed loop is (31)."""
from derive.model.registry import Law, Section
from derive.model.registry.gains import K, KD, KP
from derive.model.registry import sections as laws
from derive.model.symbols import k

_num, _den = laws.pd_section(filtered=True)

#: Registration order among the bundled laws.
ORDER = 1

LAW = Law(
    name="pd", title="PD law on the pitch error with roll weight", equation="(25)-(27), (31)",
    gains=(KP, KD, K),
    sections=(Section("h_dot", "theta", _num, _den),
              Section("h_dot", "phi", k * _num, _den),
              Section("h_dot", "theta_ref", -_num, _den)),
    generic=False)
