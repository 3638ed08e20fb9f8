/*
 * Interleaved timing of implementations of the same nonlinear model, all
 * with the bm_dynamics calling convention: the generated bm_dynamics, the
 * same emitted arithmetic without checks, CasADi's Function.generate code
 * (raw, and behind the same checks), hand-written C (with the checks), and
 * the generated bm_dynamics built with libm's sine and cosine (-DBM_TRIG_LIBM,
 * linked as bm_dynamics_libm).
 * The order of the implementations rotates every round, after one warm-up
 * round that is not counted. Benchmark only.
 * Prints, for each implementation: name median_ns_per_call, then
 * ratio_<name> median over the rounds of (its time / CasADi's unchecked time
 * in the same round): on a shared, noisy machine a slow spell hits both
 * members of a round alike, so the per-round ratio is steadier than a ratio
 * of medians. Optional arguments: the number of rounds (at most ROUNDS) and
 * of calls per round (a short run under callgrind counts the instructions of
 * each implementation).
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "bias_momentum.h"

typedef int (*dyn_fn)(const double p[5], const double x[8], const double u[5], double xdot[8]);
int hand_dynamics(const double p[5], const double x[8], const double u[5], double xdot[8]);
int kernel_dynamics(const double p[5], const double x[8], const double u[5], double xdot[8]);
int cas_raw(const double p[5], const double x[8], const double u[5], double xdot[8]);
int cas_checked(const double p[5], const double x[8], const double u[5], double xdot[8]);
int bm_dynamics_libm(const double p[5], const double x[8], const double u[5], double xdot[8]);

#define NS 64
#define ROUNDS 301
#define CALLS 4000
#define NF 6
#define REF 2 /* the reference of the ratios: CasADi, unchecked */

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double d = *(const double *)a - *(const double *)b;
    return (d > 0) - (d < 0);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof(double), cmp);
    return (n % 2 != 0) ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int main(int argc, char **argv)
{
    static double X[NS][8], U[NS][5], out[8];
    static double t[NF][ROUNDS], ratio[ROUNDS];
    const char *names[NF] = {"generated", "kernel", "casadi", "casadi_checked", "hand",
                             "generated_libm"};
    dyn_fn fns[NF] = {bm_dynamics, kernel_dynamics, cas_raw, cas_checked, hand_dynamics,
                      bm_dynamics_libm};
    const double p[5] = {17581.0, 16533.0, 3529.0, 482.0, 7.2722e-5};
    double sum = 0.0;
    int r, i, j, f;
    unsigned int seed = 12345U;
    int rounds = ROUNDS, calls = CALLS;
    if (argc > 2) {
        rounds = atoi(argv[1]);
        calls = atoi(argv[2]);
        if ((rounds < 1) || (rounds > ROUNDS) || (calls < 1)) {
            fprintf(stderr, "usage: bench_dynamics [rounds (1..%d) calls]\n", ROUNDS);
            return 2;
        }
    }
    for (i = 0; i < NS; ++i) {
        for (j = 0; j < 8; ++j) {
            seed = seed * 1103515245U + 12345U;
            X[i][j] = ((double)(seed >> 8) / 16777216.0 - 0.5) * (j < 3 ? 1.0 : 0.1);
        }
        X[i][6] = 475.0;
        for (j = 0; j < 5; ++j) {
            seed = seed * 1103515245U + 12345U;
            U[i][j] = ((double)(seed >> 8) / 16777216.0 - 0.5) * 0.1;
        }
    }
    /* round -1 warms caches, branch predictors and the clock; not counted */
    for (r = -1; r < rounds; ++r) {
        for (j = 0; j < NF; ++j) {
            double t0, t1;
            f = (j + r + NF) % NF;
            t0 = now();
            for (i = 0; i < calls; ++i) {
                fns[f](p, X[i % NS], U[i % NS], out);
                sum += out[i & 7];
            }
            t1 = now();
            if (r >= 0) {
                t[f][r] = (t1 - t0) / calls;
            }
        }
    }
    for (f = 0; f < NF; ++f) {
        for (r = 0; r < rounds; ++r) {
            ratio[r] = t[f][r] / t[REF][r];
        }
        printf("ratio_%s %.4f\n", names[f], median(ratio, rounds));
    }
    for (f = 0; f < NF; ++f) {
        printf("%s %.2f\n", names[f], median(t[f], rounds));
    }
    printf("checksum %.6e\n", sum);
    return 0;
}
