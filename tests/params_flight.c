/*
 * The emitted parameters header flown: `analyze --emit-params` writes
 * flight_params.h (BM_CTRL_PARAMS_INIT, BM_CTRL_PARAMS_TILT); this program
 * initialises the generated flight controller with it and flies it on the
 * simulated spacecraft of the examples (examples/spacecraft_sim.c: RK4 on
 * bm_dynamics, the command held over each sample).
 *
 * usage: params_flight Ix Iy Iz Ixz omega_0 h eta wx0 wy0 wz0 samples substeps
 *
 * Prints "params" and the 13 fields of bm_ctrl_params as read by C, then one
 * line per sample n = 0 .. samples: t x[0..7] hdot_cmd etadot_cmd (the state
 * at t and the commands for [t, t + dt); the last line's commands are those
 * the final state gives). Exits 1 on any error code.
 */
#include <stdio.h>
#include <stdlib.h>
#include "flight_params.h"
#include "spacecraft_sim.h"

static void print_line(long n, const bm_ctrl_params *prm, const bm_real *x, bm_real hd,
                       bm_real ed)
{
    int i;
    printf("%.17g", (double)n * (double)prm->dt);
    for (i = 0; i < BM_NX; ++i) {
        printf(" %.17g", (double)x[i]);
    }
    printf(" %.17g %.17g\n", (double)hd, (double)ed);
}

static int step(const bm_ctrl_params *prm, bm_ctrl_state *st, const bm_real *x, bm_real *hd,
                bm_real *ed)
{
#if BM_CTRL_PARAMS_TILT
    return bm_ctrl_step_tilt(prm, st, x[2], x[1], BM_R(0.0), hd, ed);
#else
    *ed = BM_R(0.0);
    return bm_ctrl_step(prm, st, x[2], x[1], BM_R(0.0), hd);
#endif
}

int main(int argc, char **argv)
{
    const bm_ctrl_params prm = BM_CTRL_PARAMS_INIT;
    bm_ctrl_state st;
    bm_real p[BM_NP], x[BM_NX] = {0}, u[BM_NU] = {0}, hd = BM_R(0.0), ed = BM_R(0.0);
    double a[12];
    long n, samples;
    int i, rc;
    if (argc != 13) {
        fprintf(stderr, "params_flight: 12 arguments expected, got %d\n", argc - 1);
        return 2;
    }
    for (i = 0; i < 12; ++i) { a[i] = strtod(argv[i + 1], NULL); }
    for (i = 0; i < BM_NP; ++i) { p[i] = (bm_real)a[i]; }
    printf("params %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
           (double)prm.kp, (double)prm.kd, (double)prm.k, (double)prm.knut, (double)prm.tau1,
           (double)prm.tau2, (double)prm.tau_d, (double)prm.dt, (double)prm.hdot_max,
           (double)prm.omega_pw, (double)prm.ktp, (double)prm.ktd, (double)prm.etadot_max);
    /* at rest in the orbit frame (zero attitude) plus the relative rate */
    x[3] = (bm_real)a[7];
    x[4] = (bm_real)a[8];
    x[5] = (bm_real)(a[9] + a[4]);
    x[6] = (bm_real)a[5];
    x[7] = (bm_real)a[6];
    samples = (long)a[10];
    rc = bm_ctrl_init(&prm, &st);
    if (rc != BM_OK) {
        fprintf(stderr, "params_flight: bm_ctrl_init returned %d\n", rc);
        return 1;
    }
    for (n = 0; n <= samples; ++n) {
        rc = step(&prm, &st, x, &hd, &ed);
        if (rc != BM_OK) {
            fprintf(stderr, "params_flight: step returned %d at sample %ld\n", rc, n);
            return 1;
        }
        print_line(n, &prm, x, hd, ed);
        if (n == samples) {
            break;
        }
        u[0] = hd;
        u[1] = ed;
        if (sim_hold(p, x, u, prm.dt, (int)a[11]) != BM_OK) {
            fprintf(stderr, "params_flight: bm_dynamics failed at sample %ld\n", n);
            return 1;
        }
    }
    return 0;
}
