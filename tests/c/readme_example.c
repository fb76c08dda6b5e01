#include <stdio.h>
#include "fsmc.h"

int main(void) {
    const double a[] = {2, 0, 1, 0}, b[] = {1, 0}, c[] = {1, 1}; /* the paper's example */
    FsmcDesign d = {2, a, b, c, 2.0, 2.0, 16.08, 100.0, 1.2, 0.5, 0.0};
    FsmcController *ctrl;
    FsmcSignals s;
    double x[] = {1, 1}, ts = 0.001;
    if (fsmc_create(&d, ts, &ctrl) > FSMC_WARNING) { puts(fsmc_last_error()); return 1; }
    for (int k = 0; k < 8000; k++) {                 /* 8 s of x' = A x + B u (Euler) */
        if (fsmc_step(ctrl, x, NULL, 2, &s) != FSMC_OK) return 1;
        double x0 = x[0];
        x[0] += ts * (2 * x0 + s.u);
        x[1] += ts * x0;
    }
    printf("x = (%.4f, %.4f), u = %.4f\n", x[0], x[1], s.u);
    fsmc_free(ctrl);
    return 0;
}
