/* Double precision, host against target: the same inputs (an LCG in integers, so both sides
 * make the same bits), each operation computed in C: the compiler's arithmetic (soft-float
 * on the Cortex-M4F) and the maths functions the link gives the C code (glibc on linux64;
 * newlib with -lm -lc -lgcc first on the target, else the copies in the fsmc library's
 * compiler_builtins, which are the Rust libm crate's). One line per case:
 *   p <op> <a bits> <b bits> <result bits>                                              */
#include <math.h>
#include <stdint.h>
#include "out.h"

#define CASES 300
static uint64_t state = 0x853c49e6748fea9bULL;

static uint64_t next(void) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return state;
}

/* Uniform in [lo, hi) from 53 random bits (exact integer-to-double, then IEEE ops). */
static double uniform(double lo, double hi) {
    return lo + (hi - lo) * ((double)(next() >> 11) * 0x1p-53);
}

/* A random finite double of any magnitude between 2^-60 and 2^60, either sign. */
static double wide(void) {
    double m = uniform(1.0, 2.0);
    int e = (int)(next() >> 58) * 2 - 64; /* -64 .. 62 */
    double v = ldexp(m, e);
    return (next() & 1) ? -v : v;
}

static double c_op(unsigned op, double a, double b) {
    volatile double va = a, vb = b; /* computed at run time */
    switch (op) {
        case 0: return va + vb;
        case 1: return va - vb;
        case 2: return va * vb;
        case 3: return va / vb;
        case 4: return sqrt(va);
        case 5: return sin(va);
        case 6: return cos(va);
        case 7: return exp(va);
        case 8: return log(va);
        case 9: return log10(va);
        case 10: return pow(va, vb);
        case 11: return atan2(va, vb);
        default: return hypot(va, vb);
    }
}

static void inputs(unsigned op, int k, double *a, double *b) {
    *a = wide();
    *b = wide();
    switch (op) {
        case 4: case 8: case 9: *a = fabs(*a); break;
        case 5: case 6: /* mostly |a| < 10; every 10th case a large argument */
            *a = (k % 10 == 9) ? uniform(-1e6, 1e6) : uniform(-10.0, 10.0);
            break;
        case 7: *a = uniform(-700.0, 700.0); break;
        case 10: *a = uniform(0.0, 100.0); *b = uniform(-10.0, 10.0); break;
        default: break;
    }
}

int main(void) {
    unsigned op;
    int k;
    for (op = 0; op <= 12; op++) {
        for (k = 0; k < CASES; k++) {
            double a, b;
            inputs(op, k, &a, &b);
            out_str("p ");
            out_uint(op);
            out_str(" ");
            out_bits(a);
            out_str(" ");
            out_bits(b);
            out_str(" ");
            out_bits(c_op(op, a, b));
            out_str("\n");
        }
    }
    out_str("probe: done\n");
    return 0;
}
