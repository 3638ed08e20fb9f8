/*
 * Test harness: link-time wrappers (-Wl,--wrap=sin,--wrap=cos,--wrap=tan)
 * that record the largest |argument| any libm trigonometric call of the
 * generated library receives, then call the real function.
 */
#include <math.h>

double __real_sin(double x);
double __real_cos(double x);
double __real_tan(double x);
double __wrap_sin(double x);
double __wrap_cos(double x);
double __wrap_tan(double x);
double recorder_max_arg(void);
void recorder_reset(void);

static double max_arg = 0.0;

static void note(double x)
{
    double a = fabs(x);
    if (!(a <= max_arg)) {
        max_arg = a;
    }
}

double __wrap_sin(double x) { note(x); return __real_sin(x); }
double __wrap_cos(double x) { note(x); return __real_cos(x); }
double __wrap_tan(double x) { note(x); return __real_tan(x); }

double recorder_max_arg(void) { return max_arg; }
void recorder_reset(void) { max_arg = 0.0; }
