/*
 * spacecraft_sim.h -- the simulated spacecraft of the examples and of the
 * closed-loop test harness: the library's nonlinear model (bm_dynamics)
 * integrated by classical fourth-order Runge-Kutta, the input held over the
 * sample period (zero-order hold, as the flight controller commands it).
 *
 * Not flight code: a stand-in for the vehicle around bm_ctrl_step.
 */
#ifndef SPACECRAFT_SIM_H
#define SPACECRAFT_SIM_H

#include "bias_momentum.h"

/* Advance x by dt with the input u held, in `substeps` RK4 steps of
 * dt / substeps. Returns BM_OK, or the code of the first bm_dynamics call
 * that failed (x is then not to be used). */
int sim_hold(const bm_real p[BM_NP], bm_real x[BM_NX], const bm_real u[BM_NU], bm_real dt,
             int substeps);

#endif /* SPACECRAFT_SIM_H */
