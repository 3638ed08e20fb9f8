"""The combined law, the one ``tune`` optimises and the flight code flies:
``h_dot = C_pd(s) (theta - theta_ref + k phi) + G_nut(s) phi`` ((25)-(27)
with (37)-(38))."""
from derive.model.registry import Law, Section
from derive.model.registry.gains import K, KD, KNUT, KP, TAU1, TAU2
from derive.model.registry import sections as laws
from derive.model.symbols import k

_num, _den = laws.pd_section(filtered=True)
_nnum, _nden = laws.network_section()

SECTIONS = (Section("h_dot", "theta", _num, _den),
            Section("h_dot", "phi", k * _num, _den),
            Section("h_dot", "theta_ref", -_num, _den),
            Section("h_dot", "phi", _nnum, _nden))

#: Registration order among the bundled laws.
ORDER = 3

LAW = Law(
    name="combined", title="PD law with roll weight and the nutation network",
    equation="(25)-(27), (37)-(38)", gains=(KP, KD, K, KNUT, TAU1, TAU2), sections=SECTIONS,
    generic=False)
