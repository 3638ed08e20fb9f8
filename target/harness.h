/*
 * The target harness: a table of the emitted functions (rendered from the
 * function list into cases.c by `make target`), each with its input cases
 * (typical first, then the worst cases) and its outputs.
 */
#ifndef HARNESS_H
#define HARNESS_H

#include "bias_momentum.h"

typedef struct {
    bm_real *data;
    unsigned n;
} harness_out;

typedef struct {
    const char *name;
    unsigned ncases;
    const char *const *case_names;
    int (*run)(unsigned which);
    const harness_out *outs;
    unsigned nouts;
} harness_fn;

extern const harness_fn harness_fns[];
extern const unsigned harness_nfns;

/* the closed loops: controller parameters (without and with the wheel-tilt
 * section) and the plant's constants */
void harness_ctrl_params(bm_ctrl_params *prm);
void harness_ctrl_params_tilt(bm_ctrl_params *prm);
extern const bm_real harness_plant[];
extern const unsigned harness_ctrl_steps;

/* a real's bit pattern (hex, most significant first) after a space */
void harness_print_real(bm_real v);

/* the host build only (target/libm_bound.c): each output's range when
 * every libm result of the call moves by up to one ulp */
void harness_libm_bound(void);

#endif
