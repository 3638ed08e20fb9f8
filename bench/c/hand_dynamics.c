/*
 * Hand-written reference of the nonlinear model (spec: exact kinematics,
 * Euler's equation (3)-(6)), written directly from the equations with the
 * same input checks as the generated bm_dynamics, to measure how close the
 * generated code comes to careful hand-written C. Benchmark only.
 */
#include <math.h>
#include <stddef.h>

int hand_dynamics(const double p[5], const double x[8], const double u[5], double xdot[8]);

int hand_dynamics(const double p[5], const double x[8], const double u[5], double xdot[8])
{
    size_t i;
    if ((p == NULL) || (x == NULL) || (u == NULL) || (xdot == NULL)) {
        return -1;
    }
    for (i = 0U; i < 5U; ++i) {
        if (!isfinite(p[i]) || !isfinite(u[i])) {
            return -2;
        }
    }
    for (i = 0U; i < 8U; ++i) {
        if (!isfinite(x[i])) {
            return -2;
        }
    }
    {
        const double Ix = p[0], Iy = p[1], Iz = p[2], Ixz = p[3], w0 = p[4];
        const double wx = x[3], wy = x[4], wz = x[5], h = x[6];
        const double det = Ix * Iz - Ixz * Ixz;
        if (!((Ix > 0.0) && (Iy > 0.0) && (Iz > 0.0) && (det > 0.0))) {
            return -3;
        }
        if (!((Iy <= Ix + Iz) && ((Ix - Iz) * (Ix - Iz) + 4.0 * Ixz * Ixz <= Iy * Iy))) {
            return -3;
        }
        {
            const double sps = sin(x[0]), cps = cos(x[0]);
            const double sph = sin(x[1]), cph = cos(x[1]);
            const double se = sin(x[7]), ce = cos(x[7]);
            if (!(fabs(cph) >= 1.0e-6)) {
                return -4;
            }
            {
                /* rates relative to the orbit frame: w - C_bo (0, 0, w0) */
                const double rx = wx + w0 * sph;
                const double ry = wy - w0 * sps * cph;
                const double rz = wz - w0 * cps * cph;
                const double thd = (sps * ry + cps * rz) / cph;
                /* H = I w + h a, a = (sin eta, 0, cos eta) */
                const double Hx = Ix * wx - Ixz * wz + h * se;
                const double Hy = Iy * wy;
                const double Hz = Iz * wz - Ixz * wx + h * ce;
                const double hd = u[0], ed = u[1];
                /* T - w x H - h_dot a - h eta_dot a' */
                const double mx = u[2] - (wy * Hz - wz * Hy) - hd * se - h * ed * ce;
                const double my = u[3] - (wz * Hx - wx * Hz);
                const double mz = u[4] - (wx * Hy - wy * Hx) - hd * ce + h * ed * se;
                const double inv = 1.0 / det;
                xdot[0] = rx + sph * thd;
                xdot[1] = cps * ry - sps * rz;
                xdot[2] = thd;
                xdot[3] = (Iz * mx + Ixz * mz) * inv;
                xdot[4] = my / Iy;
                xdot[5] = (Ixz * mx + Ix * mz) * inv;
                xdot[6] = hd;
                xdot[7] = ed;
            }
        }
    }
    for (i = 0U; i < 8U; ++i) {
        if (!isfinite(xdot[i])) {
            return -5;
        }
    }
    return 0;
}
