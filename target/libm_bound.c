/*
 * The host build's libm bound (beyond the paper): the range each output of
 * each emitted function can take when every libm result of the call moves
 * by at most one unit in the last place.
 *
 * The generated C is ISO C99 (no contraction of a * b + c) and IEEE on the
 * host and on the target, so the two builds execute the same roundings;
 * they differ only in the libm results. Two libms whose results are each
 * within one ulp of the true value (faithful) give, for one argument,
 * results at most one ulp apart. The host build links this file with
 * -Wl,--wrap for sin, cos, tan and sincos (the precision's names); the wrappers
 * are transparent until harness_libm_bound() runs, which for every
 * function and case counts the libm calls K of the call and then runs
 * the call 3^K - 1 times more, each libm result moved by -1, 0 or +1 ulp in
 * every combination, and prints the smallest and largest value of each
 * output (the bit patterns): a target output outside that range is not
 * explained by a one-ulp libm difference.
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include "harness.h"

#define MAX_CALLS 12U
#define MAX_OUTS 128U

#ifdef BM_REAL_FLOAT
#define NAME(fn) fn##f
#define NEXT nextafterf
#else
#define NAME(fn) fn
#define NEXT nextafter
#endif
#define REAL_(n) __real_##n
#define WRAP_(n) __wrap_##n
#define REAL(fn) REAL_(fn)
#define WRAPPED(fn) WRAP_(fn)
#define WRAP(fn) bm_real REAL(NAME(fn))(bm_real x); bm_real WRAPPED(NAME(fn))(bm_real x); \
    bm_real WRAPPED(NAME(fn))(bm_real x) { return moved(REAL(NAME(fn))(x)); }

static int active;
static unsigned ncalls;
static signed char shift[MAX_CALLS];

static bm_real moved(bm_real v)
{
    unsigned k;
    if (!active) {
        return v;
    }
    k = ncalls++;
    if (k < MAX_CALLS && shift[k] != 0) {
        v = NEXT(v, shift[k] > 0 ? (bm_real)INFINITY : -(bm_real)INFINITY);
    }
    return v;
}

WRAP(sin)
WRAP(cos)
WRAP(tan)

/* GCC merges sin(x) and cos(x) into one sincos(x) call where the C library
 * has it (glibc): two results, two moves */
void REAL(NAME(sincos))(bm_real x, bm_real *s, bm_real *c);
void WRAPPED(NAME(sincos))(bm_real x, bm_real *s, bm_real *c);
void WRAPPED(NAME(sincos))(bm_real x, bm_real *s, bm_real *c)
{
    REAL(NAME(sincos))(x, s, c);
    *s = moved(*s);
    *c = moved(*c);
}

/* the outputs of fn, flattened */
static unsigned gather(const harness_fn *fn, bm_real *y)
{
    unsigned o, i, n = 0U;
    for (o = 0U; o < fn->nouts; ++o) {
        for (i = 0U; i < fn->outs[o].n && n < MAX_OUTS; ++i) {
            y[n++] = fn->outs[o].data[i];
        }
    }
    return n;
}

/* every combination of moves for fn's case c; lo, hi: the output ranges */
static unsigned long explore(const harness_fn *fn, unsigned c, unsigned ncall, bm_real *lo,
                             bm_real *hi)
{
    bm_real y[MAX_OUTS];
    unsigned long m, total = 1UL, bad = 0UL;
    unsigned k, i, n;
    for (k = 0U; k < ncall; ++k) {
        total *= 3UL;
    }
    for (m = 1UL; m < total; ++m) {
        unsigned long d = m;
        for (k = 0U; k < ncall; ++k) {
            shift[k] = (signed char)((int)(d % 3UL) - 1);
            d /= 3UL;
        }
        ncalls = 0U;
        if (fn->run(c) != 0 || ncalls != ncall) {
            ++bad;
            continue;
        }
        n = gather(fn, y);
        for (i = 0U; i < n; ++i) {
            lo[i] = y[i] < lo[i] ? y[i] : lo[i];
            hi[i] = y[i] > hi[i] ? y[i] : hi[i];
        }
    }
    return bad;
}

void harness_libm_bound(void)
{
    bm_real lo[MAX_OUTS], hi[MAX_OUTS];
    unsigned f, c, i, n, k;
    for (f = 0U; f < harness_nfns; ++f) {
        const harness_fn *fn = &harness_fns[f];
        for (c = 0U; c < fn->ncases; ++c) {
            unsigned long bad = 0UL;
            for (k = 0U; k < MAX_CALLS; ++k) {
                shift[k] = 0;
            }
            active = 1;
            ncalls = 0U;
            (void)fn->run(c);
            k = ncalls;
            n = gather(fn, lo);
            (void)gather(fn, hi);
            if (k <= MAX_CALLS) {
                bad = explore(fn, c, k, lo, hi);
            }
            active = 0;
            printf("BOUND %s %s %u %lu", fn->name, fn->case_names[c], k,
                   k <= MAX_CALLS ? bad : 1UL);
            for (i = 0U; i < n; ++i) {
                harness_print_real(lo[i]);
                harness_print_real(hi[i]);
            }
            putchar('\n');
        }
    }
}
