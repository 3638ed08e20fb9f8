/*
 * The target harness's main: every emitted function on each of its input
 * cases, then two closed loops of the flight controller on a plant recurrence
 * (bm_ctrl_step, and bm_ctrl_step_tilt with nonzero wheel-tilt gains);
 * outputs are printed as the bit patterns of the reals (hex), so the host
 * build of the same harness can be compared bit for bit.
 *
 * On the target (__arm__) it also measures, per call, the peak stack
 * (the stack below the caller painted with a pattern, the high-water mark
 * found after the call) and the executed instructions: QEMU's -icount
 * shift=0 advances the virtual clock by 1 ns per instruction and SysTick
 * counts that clock, so the ticks of N calls minus those of N calls of an
 * empty function, times the instructions per tick (calibrated on a block
 * of 1000 nops), over N, is the instruction count of one call.
 */
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include "harness.h"

#define REPEAT 256U

void harness_print_real(bm_real v)
{
    unsigned char b[sizeof(bm_real)];
    size_t i;
    memcpy(b, &v, sizeof b);
    putchar(' ');
    for (i = sizeof b; i > 0U; --i) { /* little-endian on both: most significant first */
        printf("%02x", (unsigned)b[i - 1U]);
    }
}

#ifdef __arm__
#define SYST_CSR (*(volatile uint32_t *)0xE000E010UL)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014UL)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018UL)
#define PATTERN 0xA5C3E17BUL

extern uint32_t __stack_limit;

static uint32_t ticks(void)
{
    return 0xFFFFFFU - SYST_CVR; /* counts up */
}

static void timer_start(void)
{
    SYST_RVR = 0xFFFFFFU;
    SYST_CVR = 0U;
    SYST_CSR = 5U; /* processor clock, enabled, no interrupt */
    while (SYST_CVR == 0U) {
    }
}

static int noop(unsigned which)
{
    return (int)which;
}

static int nops1000(unsigned which)
{
    __asm volatile (".rept 1000\n\tnop\n\t.endr" ::: "memory");
    return (int)which;
}

/* ticks of REPEAT calls (the 24-bit counter never wraps within one) */
static uint32_t time_calls(int (*run)(unsigned), unsigned which)
{
    uint32_t t0, t1;
    unsigned k;
    t0 = ticks();
    for (k = 0U; k < REPEAT; ++k) {
        (void)run(which);
    }
    t1 = ticks();
    return (t1 - t0) & 0xFFFFFFU;
}

static double insn_per_tick;

static void calibrate(void)
{
    uint32_t base = time_calls(noop, 0U), nop = time_calls(nops1000, 0U);
    insn_per_tick = 1000.0 * (double)REPEAT / (double)(nop - base);
    printf("CAL %lu\n", (unsigned long)(insn_per_tick * 1000.0 + 0.5));
}

static unsigned long instructions(int (*run)(unsigned), unsigned which)
{
    uint32_t base = time_calls(noop, which), t = time_calls(run, which);
    return (unsigned long)((double)(t - base) * insn_per_tick / (double)REPEAT + 0.5);
}

/* peak stack of one call: everything below the stack pointer painted,
 * the call made, the lowest word changed found */
static __attribute__((noinline)) unsigned long peak_stack(int (*run)(unsigned), unsigned which)
{
    uint32_t *sp;
    uint32_t *p;
    __asm volatile ("mov %0, sp" : "=r"(sp));
    for (p = &__stack_limit; p < sp; ++p) {
        *p = PATTERN;
    }
    (void)run(which);
    for (p = &__stack_limit; p < sp && *p == PATTERN; ++p) {
    }
    return (unsigned long)((uintptr_t)sp - (uintptr_t)p);
}

/* BM_SIN, BM_COS (the header's own) and libm's tan over the accepted
 * arguments: sine and cosine on [0, BM_ANGLE_MAX]
 * (a grid, and the multiples of pi/2, where the argument reduction works
 * hardest), tangent on [0, BM_CTRL_PREWARP_MAX / 2] (the controller's
 * prewarp); the largest count, its argument, and the count at the bound */
#define SWEEP 1024U
static volatile bm_real libm_arg;
static volatile bm_real libm_sink;

static int call_sin(unsigned which) { (void)which; libm_sink = BM_SIN(libm_arg); return 0; }
static int call_cos(unsigned which) { (void)which; libm_sink = BM_COS(libm_arg); return 0; }
static int call_tan(unsigned which) { (void)which; libm_sink = BM_TAN(libm_arg); return 0; }

static void sweep(const char *name, int (*call)(unsigned), bm_real bound, unsigned nquarter)
{
    unsigned long best = 0UL, n;
    bm_real best_x = (bm_real)0, x;
    unsigned k;
    for (k = 0U; k <= SWEEP + nquarter; ++k) {
        x = k <= SWEEP ? bound * (bm_real)k / (bm_real)SWEEP
                       : bound * (bm_real)(k - SWEEP) / (bm_real)nquarter;
        libm_arg = x;
        n = instructions(call, 0U);
        if (n > best) {
            best = n;
            best_x = x;
        }
    }
    libm_arg = bound;
    printf("LIBM %s %lu %lu", name, best, instructions(call, 0U));
    harness_print_real(best_x);
    putchar('\n');
}

static void run_libm(void)
{
    sweep("sin", call_sin, BM_ANGLE_MAX, 8U);
    sweep("cos", call_cos, BM_ANGLE_MAX, 8U);
    sweep("tan", call_tan, BM_CTRL_PREWARP_MAX / (bm_real)2, 1U);
}
#endif

static void run_functions(void)
{
    unsigned f, c, o, i;
    for (f = 0U; f < harness_nfns; ++f) {
        const harness_fn *fn = &harness_fns[f];
        for (c = 0U; c < fn->ncases; ++c) {
            int rc = fn->run(c);
            printf("OUT %s %s %d", fn->name, fn->case_names[c], rc);
            for (o = 0U; o < fn->nouts; ++o) {
                for (i = 0U; i < fn->outs[o].n; ++i) {
                    harness_print_real(fn->outs[o].data[i]);
                }
            }
            putchar('\n');
#ifdef __arm__
            printf("STACK %s %s %lu\n", fn->name, fn->case_names[c], peak_stack(fn->run, c));
            printf("INSN %s %s %lu\n", fn->name, fn->case_names[c], instructions(fn->run, c));
#endif
        }
    }
}

static bm_ctrl_params ctrl_prm;
static bm_ctrl_state ctrl_st;
static bm_real ctrl_sample[3];
static bm_real ctrl_out;
static bm_real ctrl_eta_out;

static int ctrl_init_case(unsigned which)
{
    (void)which;
    return bm_ctrl_init(&ctrl_prm, &ctrl_st);
}

static int ctrl_step_case(unsigned which)
{
    (void)which;
    return bm_ctrl_step(&ctrl_prm, &ctrl_st, ctrl_sample[0], ctrl_sample[1], ctrl_sample[2],
                        &ctrl_out);
}

static int ctrl_step_tilt_case(unsigned which)
{
    (void)which;
    return bm_ctrl_step_tilt(&ctrl_prm, &ctrl_st, ctrl_sample[0], ctrl_sample[1],
                             ctrl_sample[2], &ctrl_out, &ctrl_eta_out);
}

#ifdef __arm__
/* stack and instructions of one call on a typical sample (the loop's last
 * state) and on the largest accepted measurements */
static void measure_step(const char *name, int (*step)(unsigned), bm_real theta, bm_real phi)
{
    ctrl_sample[0] = theta;
    ctrl_sample[1] = phi;
    ctrl_sample[2] = (bm_real)0;
    printf("STACK %s typical %lu\n", name, peak_stack(step, 0U));
    printf("INSN %s typical %lu\n", name, instructions(step, 0U));
    ctrl_sample[0] = BM_MEAS_MAX;
    ctrl_sample[1] = -BM_MEAS_MAX;
    ctrl_sample[2] = BM_MEAS_MAX;
    printf("STACK %s worst+ %lu\n", name, peak_stack(step, 0U));
    printf("INSN %s worst+ %lu\n", name, instructions(step, 0U));
}
#endif

/* One closed loop, its lines tagged `tag` (CTRL: bm_ctrl_step; TILT:
 * bm_ctrl_step_tilt, which also prints the pivot rate command and the
 * pivot's deviation, its integral).
 * pitch: theta'' = -hdot / Iz (13); roll: a lightly damped oscillator */
static void run_loop(const char *tag, void (*params)(bm_ctrl_params *), int tilt)
{
    const bm_real iz = harness_plant[0], dt = harness_plant[1];
    const bm_real a1 = harness_plant[4], a2 = harness_plant[5];
    bm_real theta = harness_plant[2], rate = (bm_real)0, phi = harness_plant[3], phi_prev = phi;
    bm_real eta = (bm_real)0;
    unsigned k;
    int rc;
    params(&ctrl_prm);
    rc = bm_ctrl_init(&ctrl_prm, &ctrl_st);
    printf("%s init %d", tag, rc);
    for (k = 0U; k < (unsigned)BM_CTRL_NCOEF; ++k) {
        harness_print_real(ctrl_st.coef[k]);
    }
    putchar('\n');
    for (k = 0U; k < harness_ctrl_steps; ++k) {
        bm_real next;
        ctrl_sample[0] = theta;
        ctrl_sample[1] = phi;
        ctrl_sample[2] = (bm_real)0;
        rc = tilt ? ctrl_step_tilt_case(0U) : ctrl_step_case(0U);
        printf("%s %u %d", tag, k, rc);
        harness_print_real(ctrl_out);
        harness_print_real(theta);
        if (tilt) {
            eta = eta + ctrl_eta_out * dt;
            harness_print_real(ctrl_eta_out);
            harness_print_real(eta);
        }
        putchar('\n');
        rate = rate - ctrl_out / iz * dt;
        theta = theta + rate * dt;
        next = a1 * phi - a2 * phi_prev;
        phi_prev = phi;
        phi = next;
    }
#ifdef __arm__
    if (tilt) {
        measure_step("bm_ctrl_step_tilt", ctrl_step_tilt_case, theta, phi);
    } else {
        printf("STACK bm_ctrl_init typical %lu\n", peak_stack(ctrl_init_case, 0U));
        printf("INSN bm_ctrl_init typical %lu\n", instructions(ctrl_init_case, 0U));
        measure_step("bm_ctrl_step", ctrl_step_case, theta, phi);
    }
#else
    (void)ctrl_init_case;
#endif
}

int main(void)
{
#ifdef __arm__
    timer_start();
    calibrate();
#endif
    printf("BEGIN %u\n", (unsigned)sizeof(bm_real));
    run_functions();
    run_loop("CTRL", harness_ctrl_params, 0);
    run_loop("TILT", harness_ctrl_params_tilt, 1);
#ifdef __arm__
    run_libm();
#else
    harness_libm_bound();
#endif
    printf("END\n");
    return 0;
}
