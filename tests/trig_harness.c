/*
 * trig_harness.c -- BM_SIN and BM_COS of bias_momentum.h on the values of a file.
 *
 * Usage: trig_harness IN OUT. IN holds bm_real values (native byte order);
 * OUT receives, for each, BM_SIN(x) then BM_COS(x), as bm_real.
 * Returns 0, or 2 on a file error.
 */
#include <stdio.h>
#include "bias_momentum.h"

int main(int argc, char **argv)
{
    FILE *in;
    FILE *out;
    bm_real x;
    int rc = 0;
    if (argc != 3) {
        return 2;
    }
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if ((in == NULL) || (out == NULL)) {
        rc = 2;
    } else {
        while (fread(&x, sizeof x, 1U, in) == 1U) {
            bm_real v[2];
            v[0] = BM_SIN(x);
            v[1] = BM_COS(x);
            if (fwrite(v, sizeof v[0], 2U, out) != 2U) {
                rc = 2;
                break;
            }
        }
    }
    if (in != NULL) {
        (void)fclose(in);
    }
    if (out != NULL) {
        (void)fclose(out);
    }
    return rc;
}
