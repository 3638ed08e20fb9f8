/*
 * Benchmark only: CasADi's generated dynamics behind the bm_dynamics calling
 * convention, raw, and with the same validation bm_dynamics performs (finite
 * inputs, inertia guards, Euler-angle singularity, finite outputs), so that
 * the comparison can be made like for like.
 */
#include <math.h>
#include <stddef.h>

int cas_dynamics(const double** arg, double** res, long long int* iw, double* w, int mem);
int cas_raw(const double p[5], const double x[8], const double u[5], double xdot[8]);
int cas_checked(const double p[5], const double x[8], const double u[5], double xdot[8]);

int cas_raw(const double p[5], const double x[8], const double u[5], double xdot[8])
{
    const double *arg[3];
    double *res[1];
    double w[64];
    arg[0] = p; arg[1] = x; arg[2] = u; res[0] = xdot;
    return cas_dynamics(arg, res, NULL, w, 0);
}

int cas_checked(const double p[5], const double x[8], const double u[5], double xdot[8])
{
    size_t i;
    int finite = 1;
    if ((p == NULL) || (x == NULL) || (u == NULL) || (xdot == NULL)) {
        return -1;
    }
    for (i = 0U; i < 5U; ++i) { finite &= (isfinite(p[i]) != 0); }
    for (i = 0U; i < 8U; ++i) { finite &= (isfinite(x[i]) != 0); }
    for (i = 0U; i < 5U; ++i) { finite &= (isfinite(u[i]) != 0); }
    if (finite == 0) { return -2; }
    {
        const double Ix = p[0], Iy = p[1], Iz = p[2], Ixz = p[3];
        if (!((Ix > 0.0) && (Iy > 0.0) && (Iz > 0.0) && (Ix * Iz - Ixz * Ixz > 0.0))) { return -3; }
        if (!((Iy <= Ix + Iz) && (4.0 * Ixz * Ixz + (Ix - Iz) * (Ix - Iz) <= Iy * Iy))) { return -3; }
        if (!(fabs(cos(x[1])) >= 1e-6)) { return -4; }
    }
    (void)cas_raw(p, x, u, xdot);
    for (i = 0U; i < 8U; ++i) { finite &= (isfinite(xdot[i]) != 0); }
    return (finite != 0) ? 0 : -5;
}
