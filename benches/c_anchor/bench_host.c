/*
 * bench_host.c: an independent C host for two FSMC FMUs with the same variables (the Rust
 * FSMC.fmu and the C build of fsmc.c beside it), loaded into one process with dlopen.
 *
 *   bench_host compare RUST_DIR C_DIR PLANT_DIR
 *       closed loops with Plant.fmu (the project master's Jacobi scheme): every output of
 *       both controllers and both plants compared bit for bit at every communication point,
 *       in several scenarios (the paper loop, other x0, set points, actuator limits, another
 *       design, sample_period = 0, steps finer and coarser than Ts); then a list of refused
 *       calls that both FMUs must refuse with fmi2Error. Exit 0 only if all agree.
 *   bench_host time RUST_DIR C_DIR [--bursts N] [--burst S] [--varying] [--plant PLANT_DIR]
 *       the sample of one communication step, fmi2SetReal(x[1], x[2]) + fmi2DoStep(t, 1 ms)
 *       + fmi2GetReal(u, omega, sigma_hat, d_hat), timed with clock_gettime over bursts of S
 *       samples (default 2000), N pairs of bursts (default 20000) alternating between the two
 *       FMUs (which goes first alternates too); prints the fastest burst, the 10 % quantile
 *       and the median of each, per sample, and their ratios. --varying feeds x from a
 *       trajectory that changes every sample (the law then runs twice per sample in both
 *       FMUs, as in a closed loop: once for the step, once for the outputs read after it);
 *       the default holds x (as benches/overhead.rs does). --plant adds Plant.fmu's
 *       set u + fmi2DoStep + get x, d to the alternation.
 *   bench_host count DIR N [--varying]
 *       N samples of one FMU after its setup, nothing else: under callgrind,
 *       (Ir(2N) - Ir(N)) / N is the instruction count of one sample (callgrind.sh).
 *
 * Build: cc -std=c11 -O2 bench_host.c -o bench_host -ldl -lm (build_host.sh; run.sh does it all).
 */
#define _XOPEN_SOURCE 700
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmu.h"

#define H 1e-3

static int failures = 0;
#define CHECK(cond, ...)                                                                     \
    do {                                                                                     \
        if (!(cond)) {                                                                       \
            fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__);                             \
            fprintf(stderr, __VA_ARGS__);                                                    \
            fprintf(stderr, "\n");                                                           \
            failures++;                                                                      \
        }                                                                                    \
    } while (0)

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* ---------------------------------------------------------------------------------------
 * compare: closed loops, bit for bit. */

typedef struct {
    const char *name;
    double h, stop;
    Setting fsmc[12];
    size_t n_fsmc;
    Setting plant[12];
    size_t n_plant;
} Scenario;

/* One controller + plant pair in the Jacobi loop. */
typedef struct {
    const Fmu *fsmc, *plant;
    fmi2Component cf, cp;
    fmi2ValueReference f_out[4], f_in[2], p_out[3], p_u;
    double fo[4], po[3];
} Loop;

static void loop_start(Loop *l, const Fmu *fsmc, const Fmu *plant, const Scenario *s,
                       const char *tag) {
    static const char *const F_OUT[4] = {"u", "omega", "sigma_hat", "d_hat"};
    static const char *const P_OUT[3] = {"x[1]", "x[2]", "d"};
    fmi2Status st;
    int i;
    char name[64];
    l->fsmc = fsmc;
    l->plant = plant;
    for (i = 0; i < 4; i++) l->f_out[i] = fmu_vr(fsmc, F_OUT[i]);
    for (i = 0; i < 3; i++) l->p_out[i] = fmu_vr(plant, P_OUT[i]);
    l->f_in[0] = fmu_vr(fsmc, "x[1]");
    l->f_in[1] = fmu_vr(fsmc, "x[2]");
    l->p_u = fmu_vr(plant, "u");
    snprintf(name, sizeof name, "FSMC-%s", tag);
    l->cf = fmu_start(fsmc, name, s->fsmc, s->n_fsmc, 0.0, &st);
    CHECK(st == fmi2OK, "%s: %s: initialization returned %d", s->name, name, (int)st);
    snprintf(name, sizeof name, "Plant-%s", tag);
    l->cp = fmu_start(plant, name, s->plant, s->n_plant, 0.0, &st);
    CHECK(st == fmi2OK, "%s: %s: initialization returned %d", s->name, name, (int)st);
}

/* Outputs at t, inputs, outputs again (what the project's master records); 0 if all OK. */
static int loop_exchange(Loop *l) {
    int st = 0;
    st |= l->fsmc->get_real(l->cf, l->f_out, 4, l->fo);
    st |= l->plant->get_real(l->cp, l->p_out, 3, l->po);
    st |= l->fsmc->set_real(l->cf, l->f_in, 2, l->po);
    st |= l->plant->set_real(l->cp, &l->p_u, 1, &l->fo[0]);
    st |= l->fsmc->get_real(l->cf, l->f_out, 4, l->fo);
    st |= l->plant->get_real(l->cp, l->p_out, 3, l->po);
    return st;
}

static int loop_step(Loop *l, double t, double h) {
    return l->fsmc->do_step(l->cf, t, h, fmi2True) | l->plant->do_step(l->cp, t, h, fmi2True);
}

static void loop_end(Loop *l) {
    l->fsmc->terminate(l->cf);
    l->fsmc->free_instance(l->cf);
    l->plant->terminate(l->cp);
    l->plant->free_instance(l->cp);
}

static void run_scenario(const Fmu *rust, const Fmu *c, const Fmu *plant, const Scenario *s) {
    Loop a, b;
    long k, steps = lround(s->stop / s->h);
    double largest_x = 0.0, final_norm = 0.0, max_u = 0.0;
    int before = failures;
    loop_start(&a, rust, plant, s, "rust");
    loop_start(&b, c, plant, s, "c");
    if (failures != before) return;
    for (k = 0; k <= steps; k++) {
        double t = (double)k * s->h;
        int i, sa = loop_exchange(&a), sb = loop_exchange(&b);
        if (sa != 0 || sb != 0) {
            CHECK(0, "%s: t = %g: a get or set was not fmi2OK (Rust %d, C %d)", s->name, t, sa,
                  sb);
            break;
        }
        for (i = 0; i < 4; i++)
            if (!same_bits(a.fo[i], b.fo[i])) {
                CHECK(0, "%s: t = %.6f: FSMC output %d: Rust %.17g, C %.17g", s->name, t, i,
                      a.fo[i], b.fo[i]);
                break;
            }
        for (i = 0; i < 3; i++)
            if (!same_bits(a.po[i], b.po[i])) {
                CHECK(0, "%s: t = %.6f: plant output %d: with Rust %.17g, with C %.17g", s->name,
                      t, i, a.po[i], b.po[i]);
                break;
            }
        if (failures != before) break;
        if (fabs(a.po[0]) > largest_x) largest_x = fabs(a.po[0]);
        if (fabs(a.fo[0]) > max_u) max_u = fabs(a.fo[0]);
        final_norm = sqrt(a.po[0] * a.po[0] + a.po[1] * a.po[1]);
        if (k == steps) break;
        sa = loop_step(&a, t, s->h);
        sb = loop_step(&b, t, s->h);
        if (sa != 0 || sb != 0) {
            CHECK(0, "%s: t = %g: fmi2DoStep was not fmi2OK (Rust %d, C %d)", s->name, t, sa,
                  sb);
            break;
        }
    }
    loop_end(&a);
    loop_end(&b);
    if (failures == before)
        printf("ok: %-44s %6ld steps bit-identical; |x(end)| = %.3e, max |u| = %.4f\n", s->name,
               steps + 1, final_norm, max_u);
}

/* One refused call: both FMUs must answer it with the same status (fmi2Error). */
typedef struct {
    const char *name;
    Setting settings[4];
    size_t n;
    double stop;
    int call; /* what is called after initialization */
    fmi2Status expected;
} Refusal;

enum {
    CALL_NONE,
    SET_NAN,
    SET_INF,
    SET_OUTPUT,
    SET_PARAMETER,
    SET_UNKNOWN,
    SET_NULL,
    GET_UNKNOWN,
    GET_NULL,
    STEP_WRONG_TIME,
    STEP_ZERO,
    STEP_NAN,
    STEP_HUGE,
    STEP_PAST_STOP,
    LAW_OVERFLOW_GET,
    LAW_OVERFLOW_STEP,
    STEP_AFTER_ERROR
};

static fmi2Status refused_call(const Fmu *f, fmi2Component c, int call) {
    fmi2ValueReference x1 = fmu_vr(f, "x[1]"), u = fmu_vr(f, "u"), lambda = fmu_vr(f, "lambda");
    fmi2ValueReference unknown = 31, outs[4] = {0, 1, 2, 3};
    double v = 0.0, y[4], big[2] = {1e308, 1e308};
    fmi2ValueReference xs[2] = {x1, x1 + 1};
    switch (call) {
    case CALL_NONE: return fmi2OK;
    case SET_NAN: v = NAN; return f->set_real(c, &x1, 1, &v);
    case SET_INF: v = INFINITY; return f->set_real(c, &x1, 1, &v);
    case SET_OUTPUT: return f->set_real(c, &u, 1, &v);
    case SET_PARAMETER: v = 3.0; return f->set_real(c, &lambda, 1, &v);
    case SET_UNKNOWN: return f->set_real(c, &unknown, 1, &v);
    case SET_NULL: return f->set_real(c, &x1, 1, NULL);
    case GET_UNKNOWN: return f->get_real(c, &unknown, 1, y);
    case GET_NULL: return f->get_real(c, outs, 4, NULL);
    case STEP_WRONG_TIME: return f->do_step(c, 0.5, H, fmi2True);
    case STEP_ZERO: return f->do_step(c, 0.0, 0.0, fmi2True);
    case STEP_NAN: return f->do_step(c, 0.0, NAN, fmi2True);
    case STEP_HUGE: return f->do_step(c, 0.0, 1e5, fmi2True);
    case STEP_PAST_STOP: return f->do_step(c, 0.0, 0.02, fmi2True);
    case LAW_OVERFLOW_GET:
        if (f->set_real(c, xs, 2, big) != fmi2OK) return fmi2Fatal;
        return f->get_real(c, outs, 4, y);
    case LAW_OVERFLOW_STEP:
        if (f->set_real(c, xs, 2, big) != fmi2OK) return fmi2Fatal;
        return f->do_step(c, 0.0, H, fmi2True);
    case STEP_AFTER_ERROR:
        f->do_step(c, 0.5, H, fmi2True);
        return f->do_step(c, 0.0, H, fmi2True);
    default: return fmi2Fatal;
    }
}

static void run_refusals(const Fmu *rust, const Fmu *c) {
    static const Refusal CASES[] = {
        {"set x[1] = NaN", {{0}}, 0, 0, SET_NAN, fmi2Error},
        {"set x[1] = inf", {{0}}, 0, 0, SET_INF, fmi2Error},
        {"set the output u", {{0}}, 0, 0, SET_OUTPUT, fmi2Error},
        {"set the fixed parameter lambda after init", {{0}}, 0, 0, SET_PARAMETER, fmi2Error},
        {"set an unknown value reference", {{0}}, 0, 0, SET_UNKNOWN, fmi2Error},
        {"set with a NULL value array", {{0}}, 0, 0, SET_NULL, fmi2Error},
        {"get an unknown value reference", {{0}}, 0, 0, GET_UNKNOWN, fmi2Error},
        {"get into a NULL value array", {{0}}, 0, 0, GET_NULL, fmi2Error},
        {"step at a wrong communication point", {{0}}, 0, 0, STEP_WRONG_TIME, fmi2Error},
        {"step of h = 0", {{0}}, 0, 0, STEP_ZERO, fmi2Error},
        {"step of h = NaN", {{0}}, 0, 0, STEP_NAN, fmi2Error},
        {"step of 1e8 samples", {{0}}, 0, 0, STEP_HUGE, fmi2Error},
        {"step past the stop time", {{0}}, 0, 0.01, STEP_PAST_STOP, fmi2Error},
        {"get with a law that overflows (x = 1e308)", {{0}}, 0, 0, LAW_OVERFLOW_GET, fmi2Error},
        {"step with a law that overflows (x = 1e308)", {{0}}, 0, 0, LAW_OVERFLOW_STEP, fmi2Error},
        {"step after an error", {{0}}, 0, 0, STEP_AFTER_ERROR, fmi2Error},
        {"sample_period = 0 and a step with Ts*a > 2",
         {{"sample_period", 0.0}}, 1, 0, STEP_ZERO + 100, fmi2Error},
        {"CB = 0 (C = [0, 1])", {{"C[1]", 0.0}}, 1, 0, CALL_NONE, fmi2Error},
        {"u_min > u_max", {{"u_min", 1.0}, {"u_max", -1.0}}, 2, 0, CALL_NONE, fmi2Error},
        {"sample_period with Ts*a > 2", {{"sample_period", 0.03}}, 1, 0, CALL_NONE, fmi2Error},
        {"not minimum phase (A[2,1] = -1: zero at +1)", {{"A[2,1]", -1.0}}, 1, 0, CALL_NONE,
         fmi2Error},
    };
    size_t i;
    logger_quiet = 1;
    for (i = 0; i < sizeof CASES / sizeof CASES[0]; i++) {
        const Refusal *r = &CASES[i];
        fmi2Status sa, sb, ia, ib;
        fmi2Component ca = fmu_start(rust, "FSMC-rust", r->settings, r->n, r->stop, &ia);
        fmi2Component cb = fmu_start(c, "FSMC-c", r->settings, r->n, r->stop, &ib);
        if (r->call == CALL_NONE) {
            sa = ia;
            sb = ib;
        } else if (ia != fmi2OK || ib != fmi2OK) {
            sa = ia;
            sb = ib;
            CHECK(0, "%s: initialization returned %d (Rust), %d (C)", r->name, (int)ia, (int)ib);
        } else if (r->call == STEP_ZERO + 100) {
            sa = rust->do_step(ca, 0.0, 0.03, fmi2True);
            sb = c->do_step(cb, 0.0, 0.03, fmi2True);
        } else {
            sa = refused_call(rust, ca, r->call);
            sb = refused_call(c, cb, r->call);
        }
        CHECK(sa == r->expected && sb == r->expected,
              "%s: Rust returned %d, C returned %d, expected %d", r->name, (int)sa, (int)sb,
              (int)r->expected);
        if (sa == r->expected && sb == r->expected)
            printf("ok: refused by both with fmi2Error: %s\n", r->name);
        rust->free_instance(ca);
        c->free_instance(cb);
    }
    logger_quiet = 0;
}

static int compare(const char *rust_dir, const char *c_dir, const char *plant_dir) {
    Fmu rust, c, plant;
    size_t i;
    /* Another design: non-integer law terms (A, B, C with a stable zero, controllable). */
    static const Scenario SCENARIOS[] = {
        {"paper loop, 10 s at 1 ms", 1e-3, 10.0, {{0}}, 0, {{0}}, 0},
        {"x0 = (-2, 1.5)", 1e-3, 10.0, {{0}}, 0, {{"x0[1]", -2.0}, {"x0[2]", 1.5}}, 2},
        {"x_ref = (0.1, -0.1), x0 = (0.5, -0.7)",
         1e-3,
         10.0,
         {{"x_ref[1]", 0.1}, {"x_ref[2]", -0.1}},
         2,
         {{"x0[1]", 0.5}, {"x0[2]", -0.7}},
         2},
        {"actuator limits u in [-3, 2.5]",
         1e-3,
         10.0,
         {{"u_min", -3.0}, {"u_max", 2.5}},
         2,
         {{0}},
         0},
        {"another design (non-integer law terms)",
         1e-3,
         10.0,
         {{"A[1,1]", -1.1},
          {"A[1,2]", 0.53},
          {"A[2,1]", 0.37},
          {"A[2,2]", -2.3},
          {"B[1]", 0.7},
          {"B[2]", 0.21},
          {"C[1]", 1.3},
          {"C[2]", 0.43},
          {"lambda", 1.7},
          {"gamma", 3.1},
          {"delta", 9.5}},
         11,
         {{"A[1,1]", -1.1},
          {"A[1,2]", 0.53},
          {"A[2,1]", 0.37},
          {"A[2,2]", -2.3},
          {"B[1]", 0.7},
          {"B[2]", 0.21},
          {"x0[1]", 0.9},
          {"x0[2]", -1.2}},
         8},
        {"sample_period = 0 (one sample per step)", 1e-3, 10.0, {{"sample_period", 0.0}}, 1,
         {{0}}, 0},
        {"sample_period = 0, h = 2 ms", 2e-3, 10.0, {{"sample_period", 0.0}}, 1, {{0}}, 0},
        {"h = 0.25 ms against Ts = 1 ms (held outputs)", 2.5e-4, 10.0, {{0}}, 0, {{0}}, 0},
        {"h = 2.5 ms against Ts = 1 ms (several samples)", 2.5e-3, 10.0, {{0}}, 0, {{0}}, 0},
        {"h = 10 ms against Ts = 1 ms", 1e-2, 10.0, {{0}}, 0, {{0}}, 0},
        {"Ts = 10 ms, h = 1 ms (Ts*a = 1.02: warns)", 1e-3, 10.0, {{"sample_period", 0.01}}, 1,
         {{0}}, 0},
    };
    fmu_load(&rust, rust_dir);
    fmu_load(&c, c_dir);
    fmu_load(&plant, plant_dir);
    logger_quiet = 1; /* the warnings (several samples, Ts*a >= 1) are expected here */
    for (i = 0; i < sizeof SCENARIOS / sizeof SCENARIOS[0]; i++)
        run_scenario(&rust, &c, &plant, &SCENARIOS[i]);
    logger_quiet = 0;
    run_refusals(&rust, &c);
    fmu_unload(&rust);
    fmu_unload(&c);
    fmu_unload(&plant);
    if (failures != 0) {
        fprintf(stderr, "compare: %d failure(s)\n", failures);
        return 1;
    }
    printf("compare: the two FSMC FMUs agree bit for bit\n");
    return 0;
}

/* ---------------------------------------------------------------------------------------
 * time and count: the sample of one communication step. */

#define TRAJECTORY 4096

/* x fed to the controller: held at (0.3, 0.2), or varying every sample. */
static double trajectory[TRAJECTORY][2];

static void make_trajectory(int varying) {
    int k;
    for (k = 0; k < TRAJECTORY; k++) {
        double s = 2.0 * 3.141592653589793 * k / TRAJECTORY;
        trajectory[k][0] = varying ? 0.3 * cos(s) : 0.3;
        trajectory[k][1] = varying ? 0.2 * sin(3.0 * s) : 0.2;
    }
}

typedef struct {
    const Fmu *fmu;
    fmi2Component c;
    fmi2ValueReference in[2], out[4];
    double y[4];
    double t;
    unsigned k;
    int status;
} Sample;

static void sample_start(Sample *s, const Fmu *fmu, const char *name) {
    fmi2Status st;
    s->fmu = fmu;
    s->c = fmu_start(fmu, name, NULL, 0, 0.0, &st);
    if (st != fmi2OK) {
        fprintf(stderr, "%s: initialization returned %d\n", fmu->dir, (int)st);
        exit(1);
    }
    s->in[0] = fmu_vr(fmu, "x[1]");
    s->in[1] = fmu_vr(fmu, "x[2]");
    s->out[0] = fmu_vr(fmu, "u");
    s->out[1] = fmu_vr(fmu, "omega");
    s->out[2] = fmu_vr(fmu, "sigma_hat");
    s->out[3] = fmu_vr(fmu, "d_hat");
    s->t = 0.0;
    s->k = 0;
    s->status = 0;
}

/* What a host does every communication step for the controller; statuses OR-ed. The inline
 * loop body is the same for both FMUs: only the function pointers differ. */
static inline void sample_run(Sample *s) {
    const Fmu *f = s->fmu;
    const double *x = trajectory[s->k++ % TRAJECTORY];
    s->status |= f->set_real(s->c, s->in, 2, x) | f->do_step(s->c, s->t, H, fmi2True) |
                 f->get_real(s->c, s->out, 4, s->y);
    s->t += H;
}

/* The plant's communication step: set u, step, get x and d. */
typedef struct {
    const Fmu *fmu;
    fmi2Component c;
    fmi2ValueReference u, out[3];
    double y[3], t;
    int status;
} PlantStep;

static void plant_start(PlantStep *p, const Fmu *fmu) {
    fmi2Status st;
    p->fmu = fmu;
    p->c = fmu_start(fmu, "Plant", NULL, 0, 0.0, &st);
    if (st != fmi2OK) {
        fprintf(stderr, "%s: initialization returned %d\n", fmu->dir, (int)st);
        exit(1);
    }
    p->u = fmu_vr(fmu, "u");
    p->out[0] = fmu_vr(fmu, "x[1]");
    p->out[1] = fmu_vr(fmu, "x[2]");
    p->out[2] = fmu_vr(fmu, "d");
    p->t = 0.0;
    p->status = 0;
}

static inline void plant_run(PlantStep *p, unsigned k) {
    const Fmu *f = p->fmu;
    /* A bounded u, so that the plant's unstable mode does not run away within a burst. */
    double u = -2.0 * p->y[0] - 1.0 * p->y[1] + 0.01 * (double)(k % 7);
    p->status |= f->set_real(p->c, &p->u, 1, &u) | f->do_step(p->c, p->t, H, fmi2True) |
                 f->get_real(p->c, p->out, 3, p->y);
    p->t += H;
}

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double quantile(const double *sorted, size_t n, double q) {
    return sorted[(size_t)llround((double)(n - 1) * q)];
}

static int timing(const char *rust_dir, const char *c_dir, const char *plant_dir, long bursts,
                  long burst, int varying) {
    Fmu rust, c, plant;
    Sample a, b;
    PlantStep p;
    double *ta = malloc(sizeof(double) * (size_t)bursts), *tb = malloc(sizeof(double) * (size_t)bursts);
    double *tp = malloc(sizeof(double) * (size_t)bursts);
    long i, j;
    int cases = plant_dir != NULL ? 3 : 2;
    if (ta == NULL || tb == NULL || tp == NULL) return 1;
    make_trajectory(varying);
    fmu_load(&rust, rust_dir);
    fmu_load(&c, c_dir);
    sample_start(&a, &rust, "FSMC-rust");
    sample_start(&b, &c, "FSMC-c");
    if (plant_dir != NULL) {
        fmu_load(&plant, plant_dir);
        plant_start(&p, &plant);
    }
    /* Warm-up: one burst of each. */
    for (j = 0; j < burst; j++) {
        sample_run(&a);
        sample_run(&b);
    }
    for (i = 0; i < bursts; i++) {
        int order;
        for (order = 0; order < cases; order++) {
            int which = (int)((i + order) % cases);
            double start = now_ns();
            if (which == 0) {
                for (j = 0; j < burst; j++) sample_run(&a);
                ta[i] = (now_ns() - start) / (double)burst;
            } else if (which == 1) {
                for (j = 0; j < burst; j++) sample_run(&b);
                tb[i] = (now_ns() - start) / (double)burst;
            } else {
                for (j = 0; j < burst; j++) plant_run(&p, (unsigned)j);
                tp[i] = (now_ns() - start) / (double)burst;
            }
        }
    }
    if (a.status != 0 || b.status != 0 || (plant_dir != NULL && p.status != 0)) {
        fprintf(stderr, "a call was not fmi2OK (Rust %d, C %d)\n", a.status, b.status);
        return 1;
    }
    /* Both controllers ran the same inputs the same number of times: the same outputs. */
    for (j = 0; j < 4; j++)
        if (!same_bits(a.y[j], b.y[j])) {
            fprintf(stderr, "the two FMUs disagree: output %ld %.17g against %.17g\n", j,
                    a.y[j], b.y[j]);
            return 1;
        }
    qsort(ta, (size_t)bursts, sizeof *ta, by_value);
    qsort(tb, (size_t)bursts, sizeof *tb, by_value);
    printf("%ld pairs of bursts of %ld samples (x %s), ns per sample: set x + fmi2DoStep + get "
           "4 outputs\n",
           bursts, burst, varying ? "varying every sample" : "held");
    printf("%-34s %9s %9s %9s\n", "case", "fastest", "10 %", "median");
    printf("%-34s %9.2f %9.2f %9.2f\n", "FSMC.fmu (Rust)", ta[0], quantile(ta, (size_t)bursts, 0.1),
           quantile(ta, (size_t)bursts, 0.5));
    printf("%-34s %9.2f %9.2f %9.2f\n", "FSMC_C.fmu (C)", tb[0], quantile(tb, (size_t)bursts, 0.1),
           quantile(tb, (size_t)bursts, 0.5));
    printf("%-34s %9.3f %9.3f %9.3f   (target <= 1.0)\n", "ratio Rust / C", ta[0] / tb[0],
           quantile(ta, (size_t)bursts, 0.1) / quantile(tb, (size_t)bursts, 0.1),
           quantile(ta, (size_t)bursts, 0.5) / quantile(tb, (size_t)bursts, 0.5));
    if (plant_dir != NULL) {
        qsort(tp, (size_t)bursts, sizeof *tp, by_value);
        printf("%-34s %9.2f %9.2f %9.2f\n", "Plant.fmu set u + DoStep + get 3", tp[0],
               quantile(tp, (size_t)bursts, 0.1), quantile(tp, (size_t)bursts, 0.5));
        printf("%-34s %9.3f %9.3f %9.3f\n", "ratio Plant / FSMC.fmu", tp[0] / ta[0],
               quantile(tp, (size_t)bursts, 0.1) / quantile(ta, (size_t)bursts, 0.1),
               quantile(tp, (size_t)bursts, 0.5) / quantile(ta, (size_t)bursts, 0.5));
        plant.free_instance(p.c);
        fmu_unload(&plant);
    }
    rust.free_instance(a.c);
    c.free_instance(b.c);
    fmu_unload(&rust);
    fmu_unload(&c);
    free(ta);
    free(tb);
    free(tp);
    return 0;
}

static int count(const char *dir, long n, int varying) {
    Fmu f;
    long j;
    make_trajectory(varying);
    fmu_load(&f, dir);
    if (strstr(f.xml, "<ScalarVariable name=\"sigma_hat\"") != NULL) {
        Sample s;
        sample_start(&s, &f, "FSMC");
        for (j = 0; j < n; j++) sample_run(&s);
        if (s.status != 0) return 1;
        f.free_instance(s.c);
    } else {
        PlantStep p;
        plant_start(&p, &f);
        for (j = 0; j < n; j++) plant_run(&p, (unsigned)j);
        if (p.status != 0) return 1;
        f.free_instance(p.c);
    }
    fmu_unload(&f);
    return 0;
}

static long number_after(int argc, char **argv, const char *flag, long fallback) {
    int i;
    for (i = 0; i + 1 < argc; i++)
        if (strcmp(argv[i], flag) == 0) {
            char *end;
            long v = strtol(argv[i + 1], &end, 10);
            if (*end != '\0' || v <= 0) {
                fprintf(stderr, "%s needs a positive integer, got '%s'\n", flag, argv[i + 1]);
                exit(2);
            }
            return v;
        }
    return fallback;
}

static const char *text_after(int argc, char **argv, const char *flag) {
    int i;
    for (i = 0; i + 1 < argc; i++)
        if (strcmp(argv[i], flag) == 0) return argv[i + 1];
    return NULL;
}

static int has_flag(int argc, char **argv, const char *flag) {
    int i;
    for (i = 0; i < argc; i++)
        if (strcmp(argv[i], flag) == 0) return 1;
    return 0;
}

int main(int argc, char **argv) {
    if (argc >= 5 && strcmp(argv[1], "compare") == 0) return compare(argv[2], argv[3], argv[4]);
    if (argc >= 4 && strcmp(argv[1], "time") == 0)
        return timing(argv[2], argv[3], text_after(argc, argv, "--plant"),
                      number_after(argc, argv, "--bursts", 20000),
                      number_after(argc, argv, "--burst", 2000), has_flag(argc, argv, "--varying"));
    if (argc >= 4 && strcmp(argv[1], "count") == 0) {
        char *end;
        long n = strtol(argv[3], &end, 10);
        if (*end != '\0' || n <= 0) {
            fprintf(stderr, "count: N must be a positive integer, got '%s'\n", argv[3]);
            return 2;
        }
        return count(argv[2], n, has_flag(argc, argv, "--varying"));
    }
    fprintf(stderr,
            "usage: %s compare RUST_DIR C_DIR PLANT_DIR\n"
            "       %s time RUST_DIR C_DIR [--bursts N] [--burst S] [--varying] [--plant DIR]\n"
            "       %s count DIR N [--varying]\n",
            argv[0], argv[0], argv[0]);
    return 2;
}
