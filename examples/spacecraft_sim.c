/*
 * spacecraft_sim.c -- RK4 of the nonlinear model under a held input (see
 * spacecraft_sim.h). Shared by examples/flight_loop.c and the closed-loop
 * test harness tests/ctrl_sim.c: the one copy of the simulated spacecraft.
 */
#include "spacecraft_sim.h"

/* One classical RK4 step of length h; returns BM_OK or the code of the first
 * stage whose bm_dynamics call failed (x is then unchanged). The codes are
 * negative numbers, not bit flags: never combine them with | (-2 | -3 reads
 * as -1, BM_ERR_NULL); keep the first one. */
static int rk4(const bm_real p[BM_NP], bm_real x[BM_NX], const bm_real u[BM_NU], bm_real h)
{
    bm_real k1[BM_NX], k2[BM_NX], k3[BM_NX], k4[BM_NX], xt[BM_NX];
    int i;
    int rc = bm_dynamics(p, x, u, k1);
    if (rc != BM_OK) {
        return rc;
    }
    for (i = 0; i < BM_NX; ++i) { xt[i] = x[i] + BM_R(0.5) * h * k1[i]; }
    rc = bm_dynamics(p, xt, u, k2);
    if (rc != BM_OK) {
        return rc;
    }
    for (i = 0; i < BM_NX; ++i) { xt[i] = x[i] + BM_R(0.5) * h * k2[i]; }
    rc = bm_dynamics(p, xt, u, k3);
    if (rc != BM_OK) {
        return rc;
    }
    for (i = 0; i < BM_NX; ++i) { xt[i] = x[i] + h * k3[i]; }
    rc = bm_dynamics(p, xt, u, k4);
    if (rc != BM_OK) {
        return rc;
    }
    for (i = 0; i < BM_NX; ++i) {
        x[i] += h / BM_R(6.0) * (k1[i] + BM_R(2.0) * k2[i] + BM_R(2.0) * k3[i] + k4[i]);
    }
    return BM_OK;
}

int sim_hold(const bm_real p[BM_NP], bm_real x[BM_NX], const bm_real u[BM_NU], bm_real dt,
             int substeps)
{
    const bm_real h = dt / (bm_real)substeps;
    int j, rc;
    for (j = 0; j < substeps; ++j) {
        rc = rk4(p, x, u, h);
        if (rc != BM_OK) {
            return rc;
        }
    }
    return BM_OK;
}
