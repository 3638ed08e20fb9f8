/*
 * Closed-loop test harness: the generated flight controller (bm_ctrl_*) in
 * the loop with the generated nonlinear dynamics (bm_dynamics), integrated by
 * RK4 at a sub-step of the sample period, the command held between samples
 * (examples/spacecraft_sim.c, the simulation of the example flight loop).
 *
 * usage: ctrl_sim Ix Iy Iz Ixz omega_0 h  kp kd k knut tau1 tau2 tau_d dt
 *                 hdot_max omega_pw  t_end substeps wx0 theta0
 *
 * Prints one line per sample: t psi phi theta hdot_cmd h (the state before the step's
 * command is applied, i.e. the measured state at t and the command for
 * [t, t + dt)). Exits 1 on any error code.
 */
#include <stdio.h>
#include <stdlib.h>
#include "bias_momentum.h"
#include "spacecraft_sim.h"

int main(int argc, char **argv)
{
    bm_real p[BM_NP], x[BM_NX] = {0}, u[BM_NU] = {0};
    bm_ctrl_params prm;
    bm_ctrl_state st;
    double a[20];
    long n, steps, sub;
    int i, rc;
    if (argc != 21) {
        fprintf(stderr, "ctrl_sim: 20 arguments expected, got %d\n", argc - 1);
        return 2;
    }
    for (i = 0; i < 20; ++i) { a[i] = strtod(argv[i + 1], NULL); }
    for (i = 0; i < BM_NP; ++i) { p[i] = (bm_real)a[i]; }
    prm.kp = (bm_real)a[6]; prm.kd = (bm_real)a[7]; prm.k = (bm_real)a[8];
    prm.knut = (bm_real)a[9]; prm.tau1 = (bm_real)a[10]; prm.tau2 = (bm_real)a[11];
    prm.tau_d = (bm_real)a[12]; prm.dt = (bm_real)a[13]; prm.hdot_max = (bm_real)a[14];
    prm.omega_pw = (bm_real)a[15];
    prm.ktp = BM_R(0.0); prm.ktd = BM_R(0.0); prm.etadot_max = BM_R(0.0); /* no tilt loop */
    sub = (long)a[17];
    steps = (long)(a[16] / a[13] + 0.5);
    /* orbit-frame rest (w = (0, 0, omega_0)) plus a yaw body rate and a pitch offset */
    x[2] = (bm_real)a[19];
    x[3] = (bm_real)a[18];
    x[5] = p[4];
    x[6] = (bm_real)a[5];
    rc = bm_ctrl_init(&prm, &st);
    if (rc != BM_OK) {
        fprintf(stderr, "ctrl_sim: bm_ctrl_init returned %d\n", rc);
        return 1;
    }
    for (n = 0; n < steps; ++n) {
        bm_real cmd;
        rc = bm_ctrl_step(&prm, &st, x[2], x[1], BM_R(0.0), &cmd);
        if (rc != BM_OK) {
            fprintf(stderr, "ctrl_sim: bm_ctrl_step returned %d at sample %ld\n", rc, n);
            return 1;
        }
        printf("%.6f %.17g %.17g %.17g %.17g %.17g\n", (double)n * a[13], (double)x[0],
               (double)x[1], (double)x[2], (double)cmd, (double)x[6]);
        u[0] = cmd;
        if (sim_hold(p, x, u, prm.dt, (int)sub) != BM_OK) {
            fprintf(stderr, "ctrl_sim: bm_dynamics failed at sample %ld\n", n);
            return 1;
        }
    }
    return 0;
}
