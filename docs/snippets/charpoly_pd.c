#include <stdio.h>
#include "bias_momentum.h"

int main(void)
{
    const bm_real p[BM_NP] = {17581.0, 16533.0, 3529.0, 482.0, 7.2722e-5};
    bm_real c[7];
    int rc = bm_charpoly_pd(p, 475.0, 0.0, 20.0, 150.0, 1.0, c);
    printf("rc %d, (31) coefficients:", rc);
    for (int i = 0; i < 7; ++i) printf(" %.6e", (double)c[i]);
    printf("\n");
    return rc;
}
