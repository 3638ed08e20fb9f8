"""Simulation: the nonlinear closed loops (simulate), any registered law flown (law_sim),
the cross-check against Basilisk (validate), the warnings of implausible input and runs
(plausibility)."""
