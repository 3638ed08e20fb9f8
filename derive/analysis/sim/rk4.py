"""The one fixed-step integrator of the sampled loops: classic fourth-order
Runge-Kutta with the inputs held over the step (a zero-order hold), on
CasADi expressions or numpy arrays alike."""


def rk4(f, y, h, n):
    """``y`` after ``n`` classic RK4 steps of length ``h`` of ``y' = f(y)``."""
    for _ in range(n):
        k1 = f(y)
        k2 = f(y + h / 2 * k1)
        k3 = f(y + h / 2 * k2)
        k4 = f(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y
