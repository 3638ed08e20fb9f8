"""Monte Carlo campaigns with the flight C in the loop (beyond the paper):
the ``[montecarlo]`` table (:mod:`derive.campaign.spec`) and one run of the
closed loop, the emitted ``bm_dynamics_full`` and the flight controller
compiled together (:mod:`derive.campaign.runs`)."""
