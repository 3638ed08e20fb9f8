import numpy as np
from generated import casadi_model as m
p = [17581, 16533, 3529, 482, 7.2722e-5]                 # Ix, Iy, Iz, Ixz, omega_0
c = m.charpoly_pd(p, 475, 0, 20, 150, 1.0)                 # (31): h, eta, kp, kd, k
print(np.roots(np.array(c).ravel()))
