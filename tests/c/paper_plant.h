/* The paper's plant, dx/dt = A x + B (u + d(t)), d(t) = AMP sin(FREQ t + PHASE) = cos 2t,
 * stepped exactly in closed form (the plant FMU's step is exact too, from a matrix
 * exponential: crates/control/src/exact_plant.rs). One copy for the C test
 * programs: tests/c/closed_loop.c (linux64) and tests/embedded/closed_loop_fw.c (linux64 and
 * the Cortex-M firmware). */
#ifndef PAPER_PLANT_H
#define PAPER_PLANT_H
#include <math.h>

#define N 2
static const double A[N][N] = {{2.0, 0.0}, {1.0, 0.0}};
static const double B[N] = {1.0, 0.0};
static const double X0[N] = {1.0, 1.0};
static const double AMP = 1.0, FREQ = 2.0, PHASE = 1.5707963267948966;
/* The exact step of this plant over [t, t + h] with u held, in closed form (written out here,
 * independently of the FMU's matrix exponential): with x1p(s) = ALPHA sin(th) + BETA cos(th),
 * th = FREQ s + PHASE, the particular solution of dx1/dt = 2 x1 + u + AMP sin(th), and
 * K = x1(t) + u/2 - x1p(t):
 *   x1(t + h) = K e^{2h} - u/2 + x1p(t + h)
 *   x2(t + h) = x2(t) + K (e^{2h} - 1)/2 - u h/2 + P(t + h) - P(t),
 * P(s) = (-ALPHA cos(th) + BETA sin(th)) / FREQ (an antiderivative of x1p; FREQ != 0). */
static void advance(double x[N], double t, double h, double u) {
    const double den = 4.0 + FREQ * FREQ;
    const double alpha = -2.0 * AMP / den, beta = -AMP * FREQ / den;
    const double th0 = FREQ * t + PHASE, th1 = FREQ * (t + h) + PHASE;
    const double x1p0 = alpha * sin(th0) + beta * cos(th0);
    const double x1p1 = alpha * sin(th1) + beta * cos(th1);
    const double p0 = (-alpha * cos(th0) + beta * sin(th0)) / FREQ;
    const double p1 = (-alpha * cos(th1) + beta * sin(th1)) / FREQ;
    const double em1 = expm1(2.0 * h); /* e^{2h} - 1 without cancellation */
    const double k = x[0] + 0.5 * u - x1p0;
    x[1] = x[1] + k * 0.5 * em1 - 0.5 * u * h + (p1 - p0);
    x[0] = k * em1 + k - 0.5 * u + x1p1;
}

#endif
