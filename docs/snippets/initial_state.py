import numpy as np
from derive.analysis.plant import config
from derive.analysis.sim import simulate
from generated import casadi_model as m

sc = config.example("paper")                        # Table I, eta = 0
x0 = simulate.initial_state(sc, initial_rate=[0.0, 0.0, 0.0])
print(x0[3:6])                                      # [0, 0, omega_0]: inertial rates
A, B, c = m.linear_model(sc.p, sc.h, sc.eta)
Ty = -sc.Iy * float(c[4])                            # the constant roll torque in c
xdot = m.dynamics(sc.p, x0, [0, 0, 0, Ty, 0])       # zero to rounding: an equilibrium
print(np.max(np.abs(np.array(xdot))) < 1e-20)
