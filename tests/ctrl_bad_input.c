/*
 * Bad-input harness for the whole generated library, run under
 * -fsanitize=address,undefined: NULL pointers, NaN and infinities, inputs
 * of absurd size, invalid inertia and controller parameters, aliasing. Every
 * call must return a negative code (or BM_OK with finite outputs), leave every
 * output finite, and never touch memory it does not own.
 *
 * Exits 0 when every check holds; prints the failed checks otherwise.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "bias_momentum.h"

/* Inputs of absurd size (finite) and an overflowing gain / sample period pair. */
#ifdef BM_REAL_FLOAT
#define BIG BM_R(3e38)
#define HUGE_GAIN BM_R(1e30)
#define TINY_DT BM_R(1e-38)
#else
#define BIG BM_R(1e308)
#define HUGE_GAIN BM_R(1e300)
#define TINY_DT BM_R(1e-300)
#endif

static int failures = 0;

#define CHECK(cond) do { if (!(cond)) { ++failures; \
    fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); } } while (0)

static int all_finite(const bm_real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

static int all_zero(const bm_real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (v[i] != BM_R(0.0)) {
            return 0;
        }
    }
    return 1;
}

/* An error must zero the outputs; success must leave them finite. */
static void check_outputs(int rc, const bm_real *v, int n)
{
    CHECK(all_finite(v, n));
    if (rc != BM_OK) {
        CHECK(rc < 0);
        CHECK(all_zero(v, n));
    }
}

static const bm_real P0[BM_NP] = {BM_R(17581.0), BM_R(16533.0), BM_R(3529.0), BM_R(482.0),
                                  BM_R(7.2722e-5)};

static void model_functions(void)
{
    bm_real p[BM_NP], x[BM_NX], u[BM_NU], xdot[BM_NX];
    bm_real A[BM_NZ * BM_NZ], B[BM_NZ * BM_NU], c[BM_NZ];
    bm_real de[5], a[5], b[4], g[7], c7[7], c9[9];
    const bm_real bad[] = {(bm_real)NAN, (bm_real)INFINITY, -(bm_real)INFINITY};
    int i, j, rc;

    memcpy(p, P0, sizeof p);
    memset(x, 0, sizeof x);
    memset(u, 0, sizeof u);
    x[5] = p[4];
    x[6] = BM_R(475.0);

    /* good inputs work */
    rc = bm_dynamics(p, x, u, xdot);
    CHECK(rc == BM_OK);
    check_outputs(rc, xdot, BM_NX);

    /* NULL pointers, every position */
    CHECK(bm_dynamics(NULL, x, u, xdot) == BM_ERR_NULL);
    CHECK(all_zero(xdot, BM_NX));
    CHECK(bm_dynamics(p, NULL, u, xdot) == BM_ERR_NULL);
    CHECK(bm_dynamics(p, x, NULL, xdot) == BM_ERR_NULL);
    CHECK(bm_dynamics(p, x, u, NULL) == BM_ERR_NULL);
    CHECK(bm_linear_model(NULL, BM_R(475.0), BM_R(0.0), A, B, c) == BM_ERR_NULL);
    CHECK(bm_linear_model(p, BM_R(475.0), BM_R(0.0), NULL, B, c) == BM_ERR_NULL);
    CHECK(all_zero(B, BM_NZ * BM_NU) && all_zero(c, BM_NZ));
    CHECK(bm_linear_model(p, BM_R(475.0), BM_R(0.0), A, NULL, c) == BM_ERR_NULL);
    CHECK(bm_linear_model(p, BM_R(475.0), BM_R(0.0), A, B, NULL) == BM_ERR_NULL);
    CHECK(bm_transfer_polynomials(NULL, BM_R(475.0), de, a, b, g) == BM_ERR_NULL);
    CHECK(bm_transfer_polynomials(p, BM_R(475.0), de, a, NULL, g) == BM_ERR_NULL);
    CHECK(bm_charpoly_pd(NULL, BM_R(475.0), BM_R(0.0), BM_R(20.0), BM_R(150.0), BM_R(1.0), c7)
          == BM_ERR_NULL);
    CHECK(bm_charpoly_pd(p, BM_R(475.0), BM_R(0.0), BM_R(20.0), BM_R(150.0), BM_R(1.0), NULL)
          == BM_ERR_NULL);
    CHECK(bm_charpoly_nutation(p, BM_R(475.0), BM_R(0.0), BM_R(20.0), BM_R(150.0), BM_R(1e3),
                               BM_R(36.0), BM_R(36.0), NULL) == BM_ERR_NULL);

    /* non-finite values in every array element and every scalar */
    for (j = 0; j < 3; ++j) {
        for (i = 0; i < BM_NP; ++i) {
            memcpy(p, P0, sizeof p);
            p[i] = bad[j];
            rc = bm_dynamics(p, x, u, xdot);
            CHECK(rc == BM_ERR_NONFINITE);
            check_outputs(rc, xdot, BM_NX);
            rc = bm_linear_model(p, BM_R(475.0), BM_R(0.0), A, B, c);
            CHECK(rc == BM_ERR_NONFINITE);
            check_outputs(rc, A, BM_NZ * BM_NZ);
            rc = bm_charpoly_nutation(p, BM_R(475.0), BM_R(0.0), BM_R(20.0), BM_R(150.0),
                                      BM_R(1e3), BM_R(36.0), BM_R(36.0), c9);
            CHECK(rc == BM_ERR_NONFINITE);
            check_outputs(rc, c9, 9);
        }
        memcpy(p, P0, sizeof p);
        for (i = 0; i < BM_NX; ++i) {
            bm_real keep = x[i];
            x[i] = bad[j];
            rc = bm_dynamics(p, x, u, xdot);
            CHECK(rc == BM_ERR_NONFINITE);
            check_outputs(rc, xdot, BM_NX);
            x[i] = keep;
        }
        for (i = 0; i < BM_NU; ++i) {
            u[i] = bad[j];
            rc = bm_dynamics(p, x, u, xdot);
            CHECK(rc == BM_ERR_NONFINITE);
            check_outputs(rc, xdot, BM_NX);
            u[i] = BM_R(0.0);
        }
        rc = bm_transfer_polynomials(p, bad[j], de, a, b, g);
        CHECK(rc == BM_ERR_NONFINITE);
        check_outputs(rc, g, 7);
        rc = bm_charpoly_pd(p, BM_R(475.0), bad[j], BM_R(20.0), BM_R(150.0), BM_R(1.0), c7);
        CHECK(rc == BM_ERR_NONFINITE);
        check_outputs(rc, c7, 7);
        rc = bm_charpoly_pd(p, BM_R(475.0), BM_R(0.0), BM_R(20.0), BM_R(150.0), bad[j], c7);
        CHECK(rc == BM_ERR_NONFINITE);
        rc = bm_charpoly_nutation(p, BM_R(475.0), BM_R(0.0), BM_R(20.0), BM_R(150.0),
                                  BM_R(1e3), bad[j], BM_R(36.0), c9);
        CHECK(rc == BM_ERR_NONFINITE);
        check_outputs(rc, c9, 9);
    }

    /* inertia outside the documented range, then inertia that no body has */
    memcpy(p, P0, sizeof p);
    p[0] = BM_R(-1.0);
    rc = bm_dynamics(p, x, u, xdot);
    CHECK(rc == BM_ERR_RANGE);
    check_outputs(rc, xdot, BM_NX);
    p[0] = BIG;
    rc = bm_dynamics(p, x, u, xdot);
    CHECK(rc == BM_ERR_RANGE);
    check_outputs(rc, xdot, BM_NX);
    memcpy(p, P0, sizeof p);
    p[1] = p[0] + p[2] + BM_R(1.0);         /* Iy > Ix + Iz */
    rc = bm_dynamics(p, x, u, xdot);
    CHECK(rc == BM_ERR_INERTIA);
    check_outputs(rc, xdot, BM_NX);
    memcpy(p, P0, sizeof p);
    p[3] = BM_R(1e5);                       /* Ix Iz < Ixz^2 */
    rc = bm_linear_model(p, BM_R(475.0), BM_R(0.0), A, B, c);
    CHECK(rc == BM_ERR_INERTIA);
    check_outputs(rc, B, BM_NZ * BM_NU);
    memcpy(p, P0, sizeof p);
    p[1] = BM_R(1e5);                       /* Iy > Ix + Iz */
    rc = bm_charpoly_pd(p, BM_R(475.0), BM_R(0.0), BM_R(20.0), BM_R(150.0), BM_R(1.0), c7);
    CHECK(rc == BM_ERR_INERTIA);
    check_outputs(rc, c7, 7);

    /* Euler-angle singularity */
    memcpy(p, P0, sizeof p);
    x[1] = BM_R(1.5707963267948966);
    rc = bm_dynamics(p, x, u, xdot);
    CHECK(rc == BM_ERR_SINGULAR || rc == BM_OK);
    check_outputs(rc, xdot, BM_NX);
    x[1] = BM_R(0.0);

    /* absurd sizes: out of the documented range, rejected with zeroed outputs */
    for (i = 0; i < BM_NX; ++i) {
        bm_real keep = x[i];
        x[i] = BIG;
        rc = bm_dynamics(p, x, u, xdot);
        CHECK(rc == BM_ERR_RANGE);
        check_outputs(rc, xdot, BM_NX);
        x[i] = keep;
    }
    for (i = 0; i < BM_NU; ++i) {
        bm_real keep = u[i];
        u[i] = BIG;
        rc = bm_dynamics(p, x, u, xdot);
        CHECK(rc == BM_ERR_RANGE);
        check_outputs(rc, xdot, BM_NX);
        u[i] = keep;
    }
    u[0] = BM_R(0.0);
    rc = bm_linear_model(p, BIG, BM_R(0.0), A, B, c);
    CHECK(rc == BM_ERR_RANGE);
    check_outputs(rc, A, BM_NZ * BM_NZ);
    rc = bm_transfer_polynomials(p, BIG, de, a, b, g);
    CHECK(rc == BM_ERR_RANGE);
    check_outputs(rc, g, 7);
    rc = bm_charpoly_pd(p, BIG, BM_R(0.0), BIG, BIG, BIG, c7);
    CHECK(rc == BM_ERR_RANGE);
    check_outputs(rc, c7, 7);
    rc = bm_charpoly_nutation(p, BIG, BM_R(1.0), BIG, BIG, BIG,
                              BIG, BIG, c9);
    CHECK(rc == BM_ERR_RANGE);
    check_outputs(rc, c9, 9);
}

static void paper_params(bm_ctrl_params *prm)
{
    memset(prm, 0, sizeof *prm);
    prm->kp = BM_R(20.0);
    prm->kd = BM_R(150.0);
    prm->k = BM_R(1.0);
    prm->knut = BM_R(1e3);
    prm->tau1 = BM_R(36.0);
    prm->tau2 = BM_R(36.0);
    prm->tau_d = BM_R(0.25);
    prm->dt = BM_R(0.5);
    prm->hdot_max = BM_R(0.5);
    prm->omega_pw = BM_R(0.0278);
}

static void controller(void)
{
    bm_ctrl_params prm;
    bm_ctrl_state st, copy;
    bm_real cmd = BM_R(0.0), *fields[10];
    const bm_real bad[] = {(bm_real)NAN, (bm_real)INFINITY, -(bm_real)INFINITY};
    int i, j, rc;

    paper_params(&prm);
    fields[0] = &prm.kp; fields[1] = &prm.kd; fields[2] = &prm.k; fields[3] = &prm.knut;
    fields[4] = &prm.tau1; fields[5] = &prm.tau2; fields[6] = &prm.tau_d;
    fields[7] = &prm.dt; fields[8] = &prm.hdot_max; fields[9] = &prm.omega_pw;

    CHECK(bm_ctrl_validate(NULL) == BM_ERR_NULL);
    CHECK(bm_ctrl_init(NULL, &st) == BM_ERR_NULL);
    CHECK(bm_ctrl_init(&prm, NULL) == BM_ERR_NULL);
    CHECK(bm_ctrl_reset(NULL) == BM_ERR_NULL);
    CHECK(bm_ctrl_step(&prm, &st, BM_R(0.0), BM_R(0.0), BM_R(0.0), NULL) == BM_ERR_NULL);
    CHECK(bm_ctrl_step(NULL, NULL, BM_R(0.0), BM_R(0.0), BM_R(0.0), &cmd) == BM_ERR_NULL);
    CHECK(cmd == BM_R(0.0));

    /* every field non-finite, every field out of range */
    for (j = 0; j < 3; ++j) {
        for (i = 0; i < 10; ++i) {
            bm_real keep = *fields[i];
            *fields[i] = bad[j];
            CHECK(bm_ctrl_validate(&prm) == BM_ERR_NONFINITE);
            CHECK(bm_ctrl_init(&prm, &st) == BM_ERR_NONFINITE);
            /* the step checks the limit it reads (hdot_max); the other fields
               were validated by init, which cleared the state: the step commands 0 */
            CHECK(bm_ctrl_step(&prm, &st, BM_R(0.01), BM_R(0.01), BM_R(0.0), &cmd)
                  == (i == 8 ? BM_ERR_NONFINITE : BM_OK));
            CHECK(cmd == BM_R(0.0));
            *fields[i] = keep;
        }
    }
    for (i = 4; i < 10; ++i) {
        bm_real keep = *fields[i];
        *fields[i] = (i == 7 || i == 8) ? BM_R(0.0) : BM_R(-1.0);
        CHECK(bm_ctrl_validate(&prm) == BM_ERR_PARAM);
        CHECK(bm_ctrl_init(&prm, &st) == BM_ERR_PARAM);
        *fields[i] = keep;
    }
    prm.omega_pw = BM_R(100.0);             /* above the Nyquist frequency */
    CHECK(bm_ctrl_init(&prm, &st) == BM_ERR_PARAM);
    paper_params(&prm);

    /* a zeroed (never initialised) state commands zero */
    memset(&st, 0, sizeof st);
    rc = bm_ctrl_step(&prm, &st, BM_R(0.1), BM_R(0.1), BM_R(0.0), &cmd);
    CHECK(rc == BM_OK && cmd == BM_R(0.0));

    /* parameters whose coefficients would overflow are out of range */
    prm.dt = TINY_DT;
    CHECK(bm_ctrl_init(&prm, &st) == BM_ERR_PARAM);
    paper_params(&prm);
    prm.kd = HUGE_GAIN;
    CHECK(bm_ctrl_init(&prm, &st) == BM_ERR_PARAM);
    paper_params(&prm);
    /* a network or derivative without its time constants never settles */
    prm.tau1 = BM_R(0.0);
    CHECK(bm_ctrl_init(&prm, &st) == BM_ERR_PARAM);
    paper_params(&prm);
    prm.tau_d = BM_R(0.0);
    CHECK(bm_ctrl_init(&prm, &st) == BM_ERR_PARAM);
    paper_params(&prm);

    /* bad samples: held command, untouched memory */
    CHECK(bm_ctrl_init(&prm, &st) == BM_OK);
    for (i = 0; i < 50; ++i) {
        rc = bm_ctrl_step(&prm, &st, BM_R(0.001) * (bm_real)i, BM_R(0.002), BM_R(0.0), &cmd);
        CHECK(rc == BM_OK && isfinite(cmd));
    }
    for (j = 0; j < 3; ++j) {
        bm_real held = cmd;
        memcpy(&copy, &st, sizeof st);
        rc = bm_ctrl_step(&prm, &st, bad[j], BM_R(0.0), BM_R(0.0), &cmd);
        CHECK(rc == BM_ERR_NONFINITE && cmd == held);
        rc = bm_ctrl_step(&prm, &st, BM_R(0.0), bad[j], BM_R(0.0), &cmd);
        CHECK(rc == BM_ERR_NONFINITE && cmd == held);
        rc = bm_ctrl_step(&prm, &st, BM_R(0.0), BM_R(0.0), bad[j], &cmd);
        CHECK(rc == BM_ERR_NONFINITE && cmd == held);
        rc = bm_ctrl_step(&prm, &st, BIG, -BIG, -BIG, &cmd);
        CHECK(rc == BM_ERR_RANGE && cmd == held);
        rc = bm_ctrl_step(&prm, &st, BM_R(0.0), BM_R(4.0), BM_R(0.0), &cmd);
        CHECK(rc == BM_ERR_RANGE && cmd == held);
        CHECK(memcmp(&copy, &st, sizeof st) == 0);
        /* a bad hdot_max at step time */
        prm.hdot_max = bad[j];
        rc = bm_ctrl_step(&prm, &st, BM_R(0.0), BM_R(0.0), BM_R(0.0), &cmd);
        CHECK(rc == BM_ERR_NONFINITE && cmd == held);
        prm.hdot_max = BM_R(-1.0);
        rc = bm_ctrl_step(&prm, &st, BM_R(0.0), BM_R(0.0), BM_R(0.0), &cmd);
        CHECK(rc == BM_ERR_PARAM && cmd == held);
        paper_params(&prm);
        CHECK(memcmp(&copy, &st, sizeof st) == 0);
    }

    /* saturation both ways, exact limits */
    rc = bm_ctrl_step(&prm, &st, BM_R(3.0), BM_R(0.0), BM_R(0.0), &cmd);
    CHECK(rc == BM_OK && cmd == prm.hdot_max);
    rc = bm_ctrl_step(&prm, &st, BM_R(-3.0), BM_R(0.0), BM_R(0.0), &cmd);
    CHECK(rc == BM_OK && cmd == -prm.hdot_max);

    /* the output may alias the state's held command */
    rc = bm_ctrl_step(&prm, &st, BM_R(0.001), BM_R(0.0), BM_R(0.0), &st.hdot_last);
    CHECK(rc == BM_OK && isfinite(st.hdot_last));
    CHECK(bm_ctrl_reset(&st) == BM_OK);
    CHECK(all_zero(st.mem, BM_CTRL_NMEM) && st.hdot_last == BM_R(0.0));
    CHECK(!all_zero(st.coef, BM_CTRL_NCOEF));
}

int main(void)
{
    model_functions();
    controller();
    if (failures != 0) {
        fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    puts("bad-input harness: all checks passed");
    return 0;
}
