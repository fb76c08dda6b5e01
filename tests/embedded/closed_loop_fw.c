/* The paper's closed loop through the fsmc_* C API, the plant integrated in C (tests/c/paper_plant.h),
 * for the Cortex-M firmware (out.h = semihost.c, the static library, -DFSMC_EMBEDDED) and for
 * linux64 (out.h = host_out.c, libfsmc.so). Prints machine-readable lines that run.sh
 * compares between the two builds:
 *   design <case> <status> <message>    a bad design: status code and message
 *   u <k> <bits>                        u at sample k (every 500th), the 64 bits in hex
 *   x <bits> <bits>                     the state at t = 10 s
 *   ticks ...                           clock ticks per fsmc_step (see out.h)
 * Exit status 0 when every check passed. */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "fsmc.h"
#include "out.h"
#ifdef FSMC_EMBEDDED
#include "fsmc_embedded.h"
#endif
#include "paper_plant.h"

#define H 0.001
#define STEPS 10000

static int failures = 0;

static void check(int ok, const char *what) {
    if (!ok) {
        out_str("FAIL: ");
        out_str(what);
        out_str("\n");
        failures++;
    }
}

static void design_case(const char *name, const FsmcDesign *d, double ts, FsmcStatus expected) {
    FsmcController *ctrl = (FsmcController *)&ctrl; /* must be overwritten */
    FsmcStatus st = fsmc_create(d, ts, &ctrl);
    out_str("design ");
    out_str(name);
    out_str(" ");
    out_uint((uint32_t)st);
    out_str(" ");
    out_str(st == FSMC_OK ? "" : fsmc_last_error());
    out_str("\n");
    check(st == expected, name);
    if (st == FSMC_OK || st == FSMC_WARNING)
        fsmc_free(ctrl);
    else
        check(ctrl == NULL, "controller NULL after a refused design");
}

static void bad_designs(void) {
    static const double a[4] = {2.0, 0.0, 1.0, 0.0}, b[2] = {1.0, 0.0};
    static const double c_zero_cb[2] = {0.0, 1.0}, c_origin[2] = {1.0, 0.0},
                        c_unstable[2] = {1.0, -1.0}, c_ok[2] = {1.0, 1.0};
    static double a_nan[4] = {2.0, 0.0, 1.0, 0.0};
    FsmcDesign d = {2, a, b, c_zero_cb, 2.0, 2.0, 16.08, 100.0, 1.2, 0.5, 0.0};
    a_nan[2] = NAN;
    design_case("zero_cb", &d, H, FSMC_INVALID_DESIGN);
    d.c = c_origin;
    design_case("zero_at_origin", &d, H, FSMC_INVALID_DESIGN);
    d.c = c_unstable;
    design_case("zero_at_plus_1", &d, H, FSMC_INVALID_DESIGN);
    d.c = c_ok;
    d.delta = -1.0;
    design_case("negative_delta", &d, H, FSMC_INVALID_DESIGN);
    d.delta = 16.08;
    d.a = a_nan;
    design_case("nan_in_a", &d, H, FSMC_INVALID_DESIGN);
    d.a = a;
    design_case("ts_unstable", &d, 2.0 / 102.4, FSMC_INVALID_DESIGN);
    design_case("ts_oscillates", &d, 1.5 / 102.4, FSMC_WARNING);
    design_case("ts_zero", &d, 0.0, FSMC_INVALID_DESIGN);
    design_case("null_design", NULL, H, FSMC_INVALID_ARGUMENT);
    d.b = NULL;
    design_case("null_b", &d, H, FSMC_INVALID_ARGUMENT);
    d.b = b;
    d.n = 0;
    design_case("n_zero", &d, H, FSMC_INVALID_DESIGN);
}

/* Higher orders: chain-form designs whose zeros are the roots of C's polynomial, and dense
 * pseudo-random designs (exact binary fractions from an integer generator: the same bits on
 * both platforms). A refused design's message prints its unstable zeros with every digit, so
 * equal messages mean equal eigenvalue computations. A design that is accepted is stepped
 * 200 times on x' = A x + B u (explicit Euler, + and * only) and prints the final u's bits. */
#define MAX_N 8
static uint32_t lcg_state = 12345u;
static double entry(void) {
    lcg_state = lcg_state * 1664525u + 1013904223u;
    return (double)((int32_t)((lcg_state >> 8) % 2001u) - 1000) / 256.0;
}

static void order_case(const char *name, size_t n, const double *a, const double *b, const double *c) {
    FsmcDesign d = {n, a, b, c, 2.0, 2.0, 16.08, 100.0, 1.2, 0.5, 0.0};
    FsmcController *ctrl = NULL;
    FsmcSignals s = {0.0, 0.0, 0.0, 0.0};
    double x[MAX_N], dx[MAX_N];
    size_t i, j;
    int k;
    FsmcStatus st = fsmc_create(&d, 1e-4, &ctrl);
    out_str("design ");
    out_str(name);
    out_str(" ");
    out_uint((uint32_t)st);
    out_str(" ");
    if (st != FSMC_OK) {
        out_str(fsmc_last_error());
        out_str("\n");
        return;
    }
    for (i = 0; i < n; i++) x[i] = 0.01 * (double)(i + 1);
    for (k = 0; k < 200 && st == FSMC_OK; k++) {
        st = fsmc_step(ctrl, x, NULL, n, &s);
        for (i = 0; i < n; i++) {
            dx[i] = b[i] * s.u;
            for (j = 0; j < n; j++) dx[i] += a[i * n + j] * x[j];
        }
        for (i = 0; i < n; i++) x[i] += 1e-4 * dx[i];
    }
    out_str("after 200 steps: status ");
    out_uint((uint32_t)st);
    out_str(", u bits ");
    out_bits(s.u);
    out_str("\n");
    fsmc_free(ctrl);
}

static void higher_orders(void) {
    static const double a3[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0}, b3[3] = {1, 0, 0};
    static const double c3_stable[3] = {2, 3, 1}, c3_complex_unstable[3] = {1, -1, 1};
    static const double a4[16] = {0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0}, b4[4] = {1, 0, 0, 0};
    static const double c4_zeros_123[4] = {1, -6, 11, -6};
    static double a[MAX_N * MAX_N], b[MAX_N], c[MAX_N];
    static const size_t dense[] = {4, 6, 8};
    static const char *const dense_names[] = {"dense_n4", "dense_n6", "dense_n8"};
    size_t k, i;
    order_case("chain_n3_stable", 3, a3, b3, c3_stable);
    order_case("chain_n3_complex_unstable", 3, a3, b3, c3_complex_unstable);
    order_case("chain_n4_zeros_1_2_3", 4, a4, b4, c4_zeros_123);
    for (k = 0; k < 3; k++) {
        size_t n = dense[k];
        for (i = 0; i < n * n; i++) a[i] = entry();
        for (i = 0; i < n; i++) b[i] = entry();
        for (i = 0; i < n; i++) c[i] = entry();
        order_case(dense_names[k], n, a, b, c);
    }
}

#ifdef FSMC_EMBEDDED
/* What only the embedded build has: the order limit, the pool, exact pointer checks. */
static void embedded_checks(void) {
    static const double a[4] = {2.0, 0.0, 1.0, 0.0}, b[2] = {1.0, 0.0}, c[2] = {1.0, 1.0};
    FsmcDesign d = {FSMC_MAX_ORDER + 1, a, b, c, 2.0, 2.0, 16.08, 100.0, 1.2, 0.5, 0.0};
    FsmcController *pool[FSMC_POOL_SIZE + 1];
    FsmcController *foreign = (FsmcController *)(void *)&d;
    int i;
    check(fsmc_create(&d, H, &pool[0]) == FSMC_INVALID_ARGUMENT, "n > FSMC_MAX_ORDER refused");
    out_str("embedded n_too_large ");
    out_str(fsmc_last_error());
    out_str("\n");
    d.n = 2;
    for (i = 0; i < FSMC_POOL_SIZE; i++) check(fsmc_create(&d, H, &pool[i]) == FSMC_OK, "pool slot");
    check(fsmc_create(&d, H, &pool[FSMC_POOL_SIZE]) == FSMC_INVALID_ARGUMENT, "pool exhausted");
    out_str("embedded pool_full ");
    out_str(fsmc_last_error());
    out_str("\n");
    fsmc_free(pool[0]);
    fsmc_free(pool[0]); /* harmless on the target: the slot is no longer live */
    check(fsmc_order(pool[0]) == 0, "freed controller refused");
    check(fsmc_order(foreign) == 0, "foreign pointer refused");
    check(fsmc_create(&d, H, &pool[0]) == FSMC_OK, "slot reused");
    for (i = 0; i < FSMC_POOL_SIZE; i++) fsmc_free(pool[i]);
    out_str("embedded controller_size ");
    out_uint((uint32_t)fsmc_controller_size());
    out_str("\n");
}
#endif

int main(void) {
    static const double a[N * N] = {2.0, 0.0, 1.0, 0.0}, b[N] = {1.0, 0.0}, c[N] = {1.0, 1.0};
    const FsmcDesign design = {N, a, b, c, 2.0, 2.0, 16.08, 100.0, 1.2, 0.5, 0.0};
    FsmcController *ctrl = NULL;
    FsmcSignals s;
    FsmcStatus st;
    double x[N], max_norm_after_6 = 0.0;
    uint32_t ticks_total = 0, ticks_max = 0, ticks_min = 0xFFFFFFFFu, overhead, t0, t1;
    uint32_t stack_create, stack_step = 0;
    int k;

    clock_start();
    t0 = clock_ticks();
    t1 = clock_ticks();
    overhead = (t1 - t0) & 0x00FFFFFFu;
    out_str("fsmc ");
    out_str(fsmc_version());
    out_str("\n");
    stack_paint(); /* measured after the paper's design: every fsmc_create of this program */
    bad_designs();
    higher_orders();
#ifdef FSMC_EMBEDDED
    embedded_checks();
#endif
    st = fsmc_create(&design, H, &ctrl);
    stack_create = stack_used();
    check(st == FSMC_OK, "fsmc_create of the paper's design");
    if (st != FSMC_OK) out_exit(1);
    check(fsmc_order(ctrl) == N, "fsmc_order");
    check(fsmc_sample_period(ctrl) == H, "fsmc_sample_period");
    memcpy(x, X0, sizeof x);
    for (k = 0; k <= STEPS; k++) {
        double t = 0.0 + (double)k * H, norm;
        uint32_t dt;
        if (k == 1) stack_paint();
        t0 = clock_ticks();
        st = fsmc_step(ctrl, x, NULL, N, &s);
        t1 = clock_ticks();
        if (k == 1) stack_step = stack_used();
        dt = ((t1 - t0) & 0x00FFFFFFu) - overhead;
        ticks_total += dt;
        if (dt > ticks_max) ticks_max = dt;
        if (dt < ticks_min) ticks_min = dt;
        if (st != FSMC_OK) {
            check(0, "fsmc_step");
            out_str(fsmc_message(ctrl));
            out_str("\n");
            break;
        }
        if (k % 500 == 0) {
            out_str("u ");
            out_uint((uint32_t)k);
            out_str(" ");
            out_bits(s.u);
            out_str("\n");
        }
        norm = sqrt(x[0] * x[0] + x[1] * x[1]);
        if (t >= 6.0 - 1e-9 && norm > max_norm_after_6) max_norm_after_6 = norm;
        if (k == STEPS) break;
        advance(x, t, H, s.u);
    }
    out_str("x ");
    out_bits(x[0]);
    out_str(" ");
    out_bits(x[1]);
    out_str("\n");
    check(max_norm_after_6 < 0.05, "|x| < 0.05 from t = 6 s on");
    out_str("ticks steps ");
    out_uint((uint32_t)(STEPS + 1));
    out_str(" total ");
    out_uint(ticks_total);
    out_str(" min ");
    out_uint(ticks_min);
    out_str(" max ");
    out_uint(ticks_max);
    out_str("\n");
    out_str("stack fsmc_create ");
    out_uint(stack_create);
    out_str(" fsmc_step ");
    out_uint(stack_step);
    out_str("\n");

    check(fsmc_reset(ctrl) == FSMC_OK, "fsmc_reset");
    check(fsmc_signals(ctrl, &s) == FSMC_OK && s.u == 0.0, "u = u0 after reset");
    check(fsmc_step(ctrl, x, NULL, N + 1, &s) == FSMC_INVALID_ARGUMENT, "wrong n refused");
    out_str("design wrong_n 2 ");
    out_str(fsmc_message(ctrl));
    out_str("\n");
    fsmc_free(ctrl);
    out_str(failures == 0 ? "closed_loop: OK\n" : "closed_loop: FAILED\n");
    return failures == 0 ? 0 : 1;
}
