"""The combined law plus the wheel-tilt loop (beyond the paper): the pivot
rate commanded from roll, ``eta_dot = (K_tp + K_td s / (1 + tau_d s)) phi``
(the spin momentum tilted at ``eta_dot`` gives the yaw torque ``h eta_dot``
of (4))."""
from derive.model.registry import Law, Section, combined
from derive.model.registry.gains import KTD, KTP
from derive.model.registry import sections as laws

_tnum, _tden = laws.tilt_section(filtered=True)

#: Registration order among the bundled laws.
ORDER = 4

LAW = Law(
    name="tilt", title="the combined law and the wheel-tilt loop on roll",
    equation="beyond the paper", gains=combined.LAW.gains + (KTP, KTD),
    sections=combined.SECTIONS + (Section("eta_dot", "phi", _tnum, _tden),), generic=False)
