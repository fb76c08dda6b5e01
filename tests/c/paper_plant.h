/* The paper's plant, dx/dt = A x + B (u + d(t)), d(t) = AMP sin(FREQ t + PHASE) = cos 2t,
 * integrated exactly as the plant FMU's LinearPlant::advance (crates/control/src/plant.rs):
 * classic RK4 on ceil(h / min(internal_step, 0.1/|A|inf, 0.1/|freq|)) substeps, d(t) at the
 * stage times, the same order of floating-point operations. One copy for the C test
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
/* The upper bound of the RK4 substep: fmu/Plant.toml's value (closed_loop.c takes Plant.fmu's
 * when it is given one). */
static double internal_step = 1e-3;

static double disturbance(double t) { return AMP == 0.0 ? 0.0 : AMP * sin(FREQ * t + PHASE); }

/* out = A x + B input, summed like nalgebra's gemv then axpy. */
static void rate(const double x[N], double input, double out[N]) {
    int i, j;
    for (i = 0; i < N; i++) {
        out[i] = A[i][0] * x[0];
        for (j = 1; j < N; j++) out[i] = A[i][j] * x[j] + out[i];
        out[i] = input * B[i] + out[i];
    }
}

static void rk4(double x[N], double t, double dt, double u) {
    double k1[N], k2[N], k3[N], k4[N], tmp[N];
    int i;
    rate(x, u + 0.0 + disturbance(t), k1);
    for (i = 0; i < N; i++) tmp[i] = 0.5 * dt * k1[i] + x[i];
    rate(tmp, u + 0.0 + disturbance(t + 0.5 * dt), k2);
    for (i = 0; i < N; i++) tmp[i] = 0.5 * dt * k2[i] + x[i];
    rate(tmp, u + 0.0 + disturbance(t + 0.5 * dt), k3);
    for (i = 0; i < N; i++) tmp[i] = dt * k3[i] + x[i];
    rate(tmp, u + 0.0 + disturbance(t + dt), k4);
    for (i = 0; i < N; i++) x[i] = dt / 6.0 * k1[i] + x[i];
    for (i = 0; i < N; i++) x[i] = dt / 3.0 * k2[i] + x[i];
    for (i = 0; i < N; i++) x[i] = dt / 3.0 * k3[i] + x[i];
    for (i = 0; i < N; i++) x[i] = dt / 6.0 * k4[i] + x[i];
}

static unsigned long substeps(double h) {
    double dt = internal_step, a_norm = 0.0, m;
    int i, j;
    for (i = 0; i < N; i++) {
        double row = 0.0;
        for (j = 0; j < N; j++) row += fabs(A[i][j]);
        a_norm = fmax(a_norm, row);
    }
    if (a_norm > 0.0) dt = fmin(dt, 0.1 / a_norm);
    if (AMP != 0.0 && FREQ != 0.0) dt = fmin(dt, 0.1 / fabs(FREQ));
    m = ceil(h / dt);
    return m < 1.0 ? 1UL : (unsigned long)m;
}

static void advance(double x[N], double t, double h, double u) {
    unsigned long m = substeps(h), k;
    double dt = h / (double)m;
    for (k = 0; k < m; k++) rk4(x, t + (double)k * dt, dt, u);
}
#endif
