/*
 * flight_loop.c -- an example flight loop around the generated controller.
 *
 * The paper's design (IEEE TAES 38(1), 2002, Table I and Sec. III): Ix = 17581,
 * Iy = 16533, Iz = 3529, Ixz = 482 (in-lbf-s^2), h = 475 (in-lbf-s),
 * omega_0 = 7.2722e-5 rad/s, KP = 20, KD = 150, sampled at dt = 0.5 s with a
 * derivative filter tau_d = dt/2. Two runs from the same nutating start (a
 * yaw body rate of 1e-4 rad/s):
 *
 *   1. PD on pitch with weighted roll, |k| = 1 (Fig. 7);
 *   2. PD on pitch plus the nutation control network, |K_nut| = 1e3,
 *      tau1 = tau2 = 1 / omega_nut, prewarped at omega_nut;
 *   3. run 1 plus the wheel-tilt loop (beyond the paper), K_tp = 1e-8 1/s,
 *      K_td = -0.5: a tilt design must call bm_ctrl_step_tilt, which returns
 *      the pivot rate command beside the wheel's (u[1] of bm_dynamics).
 *      Its gains are not computed here: K_tp > 0 keeps the pivot's own mode
 *      stable and K_td = -0.5 lowers the nutation frequency (about 0.0196
 *      rad/s) at a damping ratio of about 2 % -- the eigenvalues of the
 *      linear closed loop with the pivot as a state, for this vehicle; do
 *      that analysis for yours.
 *
 * The signs of k and K_nut that damp nutation are not assumed: they are
 * computed at start-up from the closed-loop characteristic polynomials (31)
 * and (41) of the library (bm_charpoly_pd, bm_charpoly_nutation), by locating
 * the nutation root with Newton's method. The "spacecraft" is the library's
 * nonlinear model (bm_dynamics) integrated by RK4 (spacecraft_sim.c, the
 * simulation the closed-loop tests fly too); on a real vehicle the loop
 * body is: read theta and phi, call bm_ctrl_step (bm_ctrl_step_tilt with a
 * tilt design), command the wheel (and the pivot).
 *
 * A sensor glitch (a NaN roll sample) at t = 1000 s shows the hold: the step
 * returns BM_ERR_NONFINITE and repeats the last command.
 *
 * Build and run: make c-example (C99, strict warnings, double and float).
 */
#include <math.h>
#include <stdio.h>
#include "bias_momentum.h"
#include "spacecraft_sim.h"

#define T_END 6000.0          /* simulated time [s] */
#define SUBSTEPS 5            /* RK4 sub-steps per sample */
#define N_SAMPLES 12000       /* T_END / dt */
#define GLITCH_SAMPLE 2000    /* t = 1000 s */

static const bm_real P_PAPER[BM_NP] = {BM_R(17581.0), BM_R(16533.0), BM_R(3529.0),
                                       BM_R(482.0), BM_R(7.2722e-5)};
static const bm_real H_PAPER = BM_R(475.0);

/* ---- design-time helpers (double precision, not flight code) ---------- */

/* Newton's method for a root of the real polynomial c (descending, degree n)
 * from the start (re, im); returns 0 on convergence. */
static int newton_root(const double *c, int n, double *re, double *im)
{
    int it, i;
    for (it = 0; it < 100; ++it) {
        double pr = c[0], pi = 0.0, dr = 0.0, di = 0.0, den, sr, si, tr;
        for (i = 1; i <= n; ++i) {
            tr = dr * *re - di * *im + pr;      /* p' = p' s + p */
            di = dr * *im + di * *re + pi;
            dr = tr;
            tr = pr * *re - pi * *im + c[i];    /* p = p s + c_i */
            pi = pr * *im + pi * *re;
            pr = tr;
        }
        den = dr * dr + di * di;
        if (!(den > 0.0)) {
            return 1;
        }
        sr = (pr * dr + pi * di) / den;         /* step = p / p' */
        si = (pi * dr - pr * di) / den;
        *re -= sr;
        *im -= si;
        if (fabs(sr) + fabs(si) < 1e-15 * (fabs(*re) + fabs(*im))) {
            return 0;
        }
    }
    return 1;
}

static void to_double(const bm_real *c, double *d, int n)
{
    int i;
    for (i = 0; i <= n; ++i) {
        d[i] = (double)c[i];
    }
}

/* Nutation root of the open loop (Gamma of (22)), from h / sqrt(Ix Iy). */
static int nutation_frequency(double *omega)
{
    bm_real de[5], a[5], b[4], g[7];
    double c[7], re = 0.0;
    *omega = (double)H_PAPER / sqrt((double)P_PAPER[0] * (double)P_PAPER[1]);
    if (bm_transfer_polynomials(P_PAPER, H_PAPER, de, a, b, g) != BM_OK) {
        return 1;
    }
    to_double(g, c, 6);
    return newton_root(c, 6, &re, omega);
}

/* Real part of the nutation root of (31) at roll weight k. */
static int re_nutation_pd(bm_real k, double omega, double *re)
{
    bm_real c7[7];
    double c[7], im = omega;
    *re = 0.0;
    if (bm_charpoly_pd(P_PAPER, H_PAPER, BM_R(0.0), BM_R(20.0), BM_R(150.0), k, c7) != BM_OK) {
        return 1;
    }
    to_double(c7, c, 6);
    return newton_root(c, 6, re, &im);
}

/* Real part of the nutation root of (41) at network gain knut. */
static int re_nutation_net(bm_real knut, bm_real tau, double omega, double *re)
{
    bm_real c9[9];
    double c[9], im = omega;
    *re = 0.0;
    if (bm_charpoly_nutation(P_PAPER, H_PAPER, BM_R(0.0), BM_R(20.0), BM_R(150.0), knut, tau,
                             tau, c9) != BM_OK) {
        return 1;
    }
    to_double(c9, c, 8);
    return newton_root(c, 8, re, &im);
}

/* Half the peak-to-peak roll over [t0, t0 + period). */
static double roll_amplitude(const float *roll, double dt, double t0, double period)
{
    long i0 = (long)(t0 / dt), i1 = (long)((t0 + period) / dt), i;
    double lo = 1e30, hi = -1e30;
    for (i = i0; i < i1 && i < N_SAMPLES; ++i) {
        lo = fmin(lo, (double)roll[i]);
        hi = fmax(hi, (double)roll[i]);
    }
    return 0.5 * (hi - lo);
}

/* The flight loop: one controller, one simulated spacecraft; roll_log
 * (N_SAMPLES values) records the roll for the summary. */
static int fly(const char *title, const bm_ctrl_params *prm, double period, float *roll_log)
{
    bm_ctrl_state st;
    bm_real x[BM_NX] = {BM_R(0.0)}, u[BM_NU] = {BM_R(0.0)};
    double a0, a1;
    long n;
    int rc;
    const int tilt = (prm->ktp != BM_R(0.0)) || (prm->ktd != BM_R(0.0));

    rc = bm_ctrl_init(prm, &st);
    if (rc != BM_OK) {
        printf("%s: bm_ctrl_init refused the parameters (%d)\n", title, rc);
        return 1;
    }
    x[3] = BM_R(1e-4);              /* yaw body rate: nutation */
    x[5] = P_PAPER[4];              /* orbit rate about pitch */
    x[6] = H_PAPER;
    printf("\n%s\n  k = %g, K_nut = %g, tau1 = tau2 = %g s, omega_pw = %g rad/s\n", title,
           (double)prm->k, (double)prm->knut, (double)prm->tau1, (double)prm->omega_pw);
    if (tilt != 0) {
        printf("  K_tp = %g 1/s, K_td = %g, etadot_max = %g rad/s\n", (double)prm->ktp,
               (double)prm->ktd, (double)prm->etadot_max);
    }
    printf("  %8s %12s %12s %12s %12s\n", "t [s]", "yaw [rad]", "roll [rad]", "pitch [rad]",
           "hdot_cmd");
    for (n = 0; n < N_SAMPLES; ++n) {
        bm_real theta = x[2], phi = x[1], cmd = BM_R(0.0), pivot = BM_R(0.0);
        if (n == GLITCH_SAMPLE) {
            phi = (bm_real)NAN;     /* a corrupted roll sample */
        }
        if (tilt != 0) {            /* a tilt design: both commands */
            rc = bm_ctrl_step_tilt(prm, &st, theta, phi, BM_R(0.0), &cmd, &pivot);
        } else {
            rc = bm_ctrl_step(prm, &st, theta, phi, BM_R(0.0), &cmd);
        }
        if (rc == BM_ERR_NONFINITE) {
            printf("  %8.1f bad roll sample: step returned %d, held commands %.6g, %.6g\n",
                   (double)n * (double)prm->dt, rc, (double)cmd, (double)pivot);
        } else if (rc != BM_OK) {
            printf("  bm_ctrl_step failed (%d)\n", rc);
            return 1;
        } else {
            /* ok */
        }
        roll_log[n] = (float)x[1];
        if (n % 1000 == 0) {
            printf("  %8.1f %12.4e %12.4e %12.4e %12.4e\n", (double)n * (double)prm->dt,
                   (double)x[0], (double)x[1], (double)x[2], (double)cmd);
        }
        u[0] = cmd;                 /* wheel momentum rate; the body gets -cmd */
        u[1] = pivot;               /* pivot rate (0 without the tilt loop) */
        if (sim_hold(P_PAPER, x, u, prm->dt, SUBSTEPS) != BM_OK) {
            printf("  bm_dynamics failed\n");
            return 1;
        }
    }
    a0 = roll_amplitude(roll_log, (double)prm->dt, 2.0 * period, period);
    a1 = roll_amplitude(roll_log, (double)prm->dt, T_END - period, period);
    printf("  roll nutation amplitude %.3e rad at t = %.0f s, %.3e rad at t = %.0f s\n", a0,
           2.0 * period, a1, T_END - period);
    if (!(a1 < 0.5 * a0)) {
        printf("  nutation NOT damped\n");
        return 1;
    }
    printf("  nutation damped (ratio %.3f)\n", a1 / a0);
    return 0;
}

int main(void)
{
    bm_ctrl_params prm;
    float roll_log[N_SAMPLES];
    double omega, re_p, re_m, period;
    int fail = 0;

    if (nutation_frequency(&omega) != 0) {
        printf("could not locate the nutation frequency\n");
        return 1;
    }
    period = 2.0 * 3.14159265358979323846 / omega;
    printf("bias-momentum flight loop example (%s precision)\n",
           sizeof(bm_real) == sizeof(float) ? "single" : "double");
    printf("open-loop nutation: %.6g rad/s (period %.1f s)\n", omega, period);

    /* 1. PD on pitch with roll weight: which sign of k damps nutation? (31) */
    if (re_nutation_pd(BM_R(1.0), omega, &re_p) != 0 ||
        re_nutation_pd(BM_R(-1.0), omega, &re_m) != 0) {
        printf("could not locate the nutation root of (31)\n");
        return 1;
    }
    printf("(31): Re(nutation root) = %.4g 1/s at k = +1, %.4g 1/s at k = -1\n", re_p, re_m);
    prm.kp = BM_R(20.0);
    prm.kd = BM_R(150.0);
    prm.k = (re_p < 0.0) ? BM_R(1.0) : BM_R(-1.0);
    prm.knut = BM_R(0.0);
    prm.tau1 = BM_R(0.0);
    prm.tau2 = BM_R(0.0);
    prm.dt = BM_R(0.5);
    prm.tau_d = prm.dt / BM_R(2.0);
    prm.hdot_max = BM_R(1.0);       /* an illustrative wheel torque limit [in-lbf] */
    prm.omega_pw = BM_R(0.0);
    prm.ktp = BM_R(0.0);            /* no tilt loop in runs 1 and 2 */
    prm.ktd = BM_R(0.0);
    prm.etadot_max = BM_R(0.0);
    if ((re_p < 0.0) == (re_m < 0.0)) {
        printf("neither or both signs of k damp nutation: no design\n");
        return 1;
    }
    fail |= fly("1. PD on pitch with weighted roll, (25)-(27)", &prm, period, roll_log);

    /* 2. the nutation control network: which sign of K_nut damps? (41) */
    prm.k = BM_R(0.0);
    prm.tau1 = (bm_real)(1.0 / omega);
    prm.tau2 = prm.tau1;
    prm.omega_pw = (bm_real)omega;
    if (re_nutation_net(BM_R(1e3), prm.tau1, omega, &re_p) != 0 ||
        re_nutation_net(BM_R(-1e3), prm.tau1, omega, &re_m) != 0) {
        printf("could not locate the nutation root of (41)\n");
        return 1;
    }
    printf("\n(41): Re(nutation root) = %.4g 1/s at K_nut = +1e3, %.4g 1/s at K_nut = -1e3\n",
           re_p, re_m);
    if ((re_p < 0.0) == (re_m < 0.0)) {
        printf("neither or both signs of K_nut damp nutation: no design\n");
        return 1;
    }
    prm.knut = (re_p < 0.0) ? BM_R(1e3) : BM_R(-1e3);
    fail |= fly("2. PD on pitch plus the nutation control network, (37)-(38)", &prm, period,
                roll_log);

    /* 3. run 1 with the wheel-tilt loop (beyond the paper): bm_ctrl_step_tilt */
    prm.k = (re_nutation_pd(BM_R(1.0), omega, &re_p) == 0 && re_p < 0.0) ? BM_R(1.0)
                                                                         : BM_R(-1.0);
    prm.knut = BM_R(0.0);
    prm.tau1 = BM_R(0.0);
    prm.tau2 = BM_R(0.0);
    prm.omega_pw = BM_R(0.0);
    prm.ktp = BM_R(1e-8);
    prm.ktd = BM_R(-0.5);
    prm.etadot_max = BM_R(1e-3);    /* an illustrative pivot rate limit [rad/s] */
    fail |= fly("3. run 1 plus the wheel-tilt loop, bm_ctrl_step_tilt", &prm,
                2.0 * 3.14159265358979323846 / 0.0196, roll_log);
    return fail;
}
