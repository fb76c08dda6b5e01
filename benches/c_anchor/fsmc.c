/*
 * fsmc.c: the filtered sliding mode controller of docs/maths.md ("Sampled time") as a minimal
 * FMI 2.0 Co-Simulation FMU in C, for n = 2 and the law `fsmc` only. It has the variables of
 * the project's FSMC.fmu for n = 2 (names, value references, causalities, variabilities,
 * start values: modelDescription.xml beside this file), the controller's own sample clock
 * (docs/sample-clock.md: t_k = t_0 + k*Ts from an integer counter, the membership tolerance,
 * held outputs between samples, sample_period = 0 for one sample per step) and, on every
 * call of a sample, the checks the Rust FMU makes (docs/fmus.md, docs/reliability.md).
 *
 * Why it exists: a benchmark anchor. The same law and the same FMI checks written directly
 * in C show what the Rust FMI layer costs against C, not only against the bare Rust law.
 *
 * The floating-point operations of the law are those of Fsmc::evaluate/advance in the same
 * order, so that a closed loop with Plant.fmu is bit-identical to one with FSMC.fmu. Build
 * with -ffp-contract=off (no fused multiply-add: Rust never contracts).
 *
 * Not implemented (each refused with fmi2Error and a message, declared in the
 * modelDescription): the laws smc, boundary_layer, super_twisting; FMU states
 * (canGetAndSetFMUstate="false"); the fmuResourceLocation is accepted and not used.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_types.h"

#define EXPORT __attribute__((visibility("default")))
#define COLD __attribute__((cold, noinline))
#define LIKELY(x) __builtin_expect(!!(x), 1)
#define UNLIKELY(x) __builtin_expect(!!(x), 0)

#define GUID "{8c3f6a52-0d4e-4b71-9f28-c5e1a7b90d36}"
#define MAGIC 0x46534d43u /* "FSMC" */

/* ---------------------------------------------------------------------------------------
 * Variables: the value references of FSMC.fmu for n = 2. */

enum {
    VR_U = 0,
    VR_OMEGA = 1,
    VR_SIGMA_HAT = 2,
    VR_D_HAT = 3,
    VR_X = 4,     /* x[1], x[2] */
    VR_X_REF = 6, /* x_ref[1], x_ref[2] */
    VR_A = 8,     /* A[1,1], A[1,2], A[2,1], A[2,2] (row-major) */
    VR_B = 12,
    VR_C = 14,
    VR_LAMBDA = 16,
    VR_GAMMA = 17,
    VR_DELTA = 18,
    VR_BETA = 19,
    VR_RHO = 20,
    VR_EPSILON = 21,
    VR_U0 = 22,
    VR_LAW = 23,
    VR_K = 24,
    VR_DELTA_C = 25,
    VR_PHI = 26,
    VR_STA_L = 27,
    VR_U_MIN = 28,
    VR_U_MAX = 29,
    VR_SAMPLE_PERIOD = 30,
    NVARS = 31
};

/* What may be done with a variable (as the Rust layer's Access flags). */
#define A_REAL 1u
#define A_INTEGER 2u
#define A_SET_BEFORE_INIT 4u
#define A_SET_AFTER_INIT 8u
#define A_PARAMETER 16u
#define A_ENUMERATION 32u

#define OUT A_REAL
#define IN (A_REAL | A_SET_BEFORE_INIT | A_SET_AFTER_INIT)
#define PAR (A_REAL | A_SET_BEFORE_INIT | A_PARAMETER)

static const char *const NAMES[NVARS] = {
    "u",      "omega",   "sigma_hat", "d_hat",   "x[1]",    "x[2]",    "x_ref[1]", "x_ref[2]",
    "A[1,1]", "A[1,2]",  "A[2,1]",    "A[2,2]",  "B[1]",    "B[2]",    "C[1]",     "C[2]",
    "lambda", "gamma",   "delta",     "beta",    "rho",     "epsilon", "u0",       "law",
    "k",      "delta_c", "phi",       "sta_L",   "u_min",   "u_max",   "sample_period"};

static const unsigned char ACCESS[NVARS] = {
    OUT, OUT, OUT, OUT, IN,  IN,  IN,  IN,  PAR, PAR, PAR,
    PAR, PAR, PAR, PAR, PAR, PAR, PAR, PAR, PAR, PAR, PAR,
    PAR, A_INTEGER | A_SET_BEFORE_INIT | A_PARAMETER | A_ENUMERATION,
    PAR, PAR, PAR, PAR, PAR, PAR, PAR};

static const double START[NVARS] = {0, 0, 0, 0, 0, 0, 0, 0,
                                    2, 0, 1, 0, /* A */
                                    1, 0,       /* B */
                                    1, 1,       /* C */
                                    2, 2, 16.08, 100, 1.2, 0.5, 0, /* gains, u0 */
                                    1,                             /* law = fsmc */
                                    2, 1.5, 0.05, 5,               /* k, delta_c, phi, sta_L */
                                    -1e300, 1e300,                 /* u_min, u_max */
                                    0.001};                        /* sample_period */

/* The Law enumeration: fsmc = 1, smc = 2, boundary_layer = 3, super_twisting = 4. */
static const char *const LAW_NAMES[5] = {"?", "fsmc", "smc", "boundary_layer",
                                         "super_twisting"};

/* ---------------------------------------------------------------------------------------
 * The FMI 2.0 Co-Simulation state machine. */

enum {
    S_INSTANTIATED = 1 << 0,
    S_INIT = 1 << 1,
    S_STEP_COMPLETE = 1 << 2,
    S_STEP_IN_PROGRESS = 1 << 3,
    S_STEP_FAILED = 1 << 4,
    S_STEP_CANCELED = 1 << 5,
    S_TERMINATED = 1 << 6,
    S_ERROR = 1 << 7,
    S_FATAL = 1 << 8
};

static const char *state_name(unsigned s) {
    switch (s) {
    case S_INSTANTIATED: return "Instantiated";
    case S_INIT: return "InitializationMode";
    case S_STEP_COMPLETE: return "StepComplete";
    case S_STEP_IN_PROGRESS: return "StepInProgress";
    case S_STEP_FAILED: return "StepFailed";
    case S_STEP_CANCELED: return "StepCanceled";
    case S_TERMINATED: return "Terminated";
    case S_ERROR: return "Error";
    default: return "Fatal";
    }
}

#define FREE_STATES                                                                          \
    (S_INSTANTIATED | S_INIT | S_STEP_COMPLETE | S_STEP_FAILED | S_STEP_CANCELED |           \
     S_TERMINATED | S_ERROR)
#define GET_STATES (S_INIT | S_STEP_COMPLETE | S_STEP_FAILED | S_STEP_CANCELED | S_TERMINATED | S_ERROR)
#define SET_STATES (S_INSTANTIATED | S_INIT | S_STEP_COMPLETE)
#define STATUS_STATES (S_STEP_COMPLETE | S_STEP_IN_PROGRESS | S_STEP_FAILED | S_TERMINATED)

/* ---------------------------------------------------------------------------------------
 * The controller (docs/maths.md): the rows precomputed from the design, the state, and the
 * sample clock (docs/sample-clock.md). */

typedef struct {
    double u, omega, sigma_hat, d_hat;
} Signals;

/* One evaluation of the law at the current state: the signals and what advancing needs. */
typedef struct {
    Signals s;
    double z_hat, z_hat_rate;
} Evaluation;

/* The most samples one step may take; the relative snap of the membership tolerance. */
#define MAX_SAMPLES_PER_STEP 10000000.0
#define SNAP 1e-2
#define MAX_COUNTER 9007199254740992.0 /* 2^53 */

typedef struct {
    double period, longest_step, start;
    int has_start;
    uint64_t next;
    int due;
} Clock;

typedef struct {
    unsigned magic;
    unsigned state;
    char *name;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    int logging_on;
    int categories_on[4];
    double start_time, time, stop_time, last_successful_time;
    int config_stale, outputs_stale;
    double values[NVARS];
    double previous[4];

    /* The configured controller. */
    int running;
    double c[2], ca[2], surface[2], surface_rate[2];
    double cb, surface_rate_u, gamma, delta, beta, rho, epsilon, u0, u_min, u_max;
    double bandwidth;
    double u, z_hat;
    int started;
    int has_clock;
    Clock clock;
    Signals held;
    double checked_step;
    int told_several_samples, told_estimator;
    /* The evaluation of the last calculation at a sample instant (reused by the step). */
    int have_evaluation;
    Evaluation evaluation;
} Instance;

static const char *const CATEGORIES[4] = {"logEvents", "logStatusWarning", "logStatusError",
                                          "logStatusFatal"};

/* ---------------------------------------------------------------------------------------
 * Logging and refusals (cold). */

/* The message through the host's logger; '%' doubled, because it is the format string. */
COLD static void emit(Instance *m, fmi2Status status, int category, const char *text) {
    char escaped[2048];
    size_t i = 0;
    const char *p;
    if (m->logger == NULL) return;
    for (p = text; *p != '\0' && i + 2 < sizeof escaped; p++) {
        escaped[i++] = *p;
        if (*p == '%') escaped[i++] = '%';
    }
    escaped[i] = '\0';
    m->logger(m->environment, m->name, status, CATEGORIES[category], escaped);
}

COLD static void log_error(Instance *m, const char *function, const char *fmt, ...) {
    char text[1536];
    int n = snprintf(text, sizeof text, "%s: ", function);
    va_list args;
    va_start(args, fmt);
    vsnprintf(text + n, sizeof text - (size_t)n, fmt, args);
    va_end(args);
    emit(m, fmi2Error, 2, text);
}

/* A warning is logged (logStatusWarning) and the call still returns fmi2OK. */
COLD static void log_warning(Instance *m, const char *fmt, ...) {
    char text[1536];
    va_list args;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    emit(m, fmi2Warning, 1, text);
}

COLD static void log_info(Instance *m, const char *fmt, ...) {
    char text[1536];
    va_list args;
    if (!(m->logging_on && m->categories_on[0])) return;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    emit(m, fmi2OK, 0, text);
}

/* Logs the error and moves to the Error state (Fatal stays Fatal). */
COLD static fmi2Status fail(Instance *m, const char *function, const char *fmt, ...) {
    char text[1536];
    va_list args;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    log_error(m, function, "%s", text);
    if (m->state != S_FATAL) m->state = S_ERROR;
    return fmi2Error;
}

COLD static fmi2Status illegal(Instance *m, const char *function) {
    return fail(m, function, "illegal call in state %s", state_name(m->state));
}

/* The instance behind `c`, if it is one of ours. */
static inline Instance *component(fmi2Component c) {
    Instance *m = (Instance *)c;
    if (c == NULL || (uintptr_t)c % _Alignof(Instance) != 0) return NULL;
    return m->magic == MAGIC ? m : NULL;
}

/* 0 if `p` is a usable array of `n` elements of `size` bytes and alignment `align`. */
static inline int array_fault(const void *p, size_t n, size_t size, size_t align) {
    if (n == 0) return 0;
    if (p == NULL) return 1;
    if ((uintptr_t)p % align != 0) return 2;
    if (n > (size_t)PTRDIFF_MAX / size) return 3;
    return 0;
}

COLD static fmi2Status refuse_array(Instance *m, const char *function, const char *what,
                                    int fault, size_t n, unsigned allowed) {
    if (!(m->state & allowed)) return illegal(m, function);
    if (fault == 1) return fail(m, function, "%s is NULL but its length is %zu", what, n);
    if (fault == 2) return fail(m, function, "%s is not aligned", what);
    return fail(m, function, "%s: length %zu is too large", what, n);
}

/* ---------------------------------------------------------------------------------------
 * The FMU's own time (docs/sample-clock.md, "The FMU's own time"). */

/* The spacing of doubles at x: the exponent bits of |x| times 2^-52 (0 at 0, inf for inf/NaN). */
static inline double ulp(double x) {
    uint64_t bits;
    double a = fabs(x), r;
    memcpy(&bits, &a, sizeof bits);
    bits &= 0x7ff0000000000000ull;
    memcpy(&r, &bits, sizeof r);
    return r * 2.220446049250313e-16;
}

static inline double time_tolerance(double t, double h) {
    return 1e-6 * h + 4.0 * ulp(fabs(t) + fabs(h));
}

/* ---------------------------------------------------------------------------------------
 * The law (docs/maths.md, "Sampled time"), in the operation order of Fsmc::evaluate. */

static inline double sgn(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

/* r·(x − x_ref); the sum of two terms is the Rust iterator's sum from −0 exactly. */
static inline double dot_error(const double r[2], const double *x, const double *x_ref) {
    return r[0] * (x[0] - x_ref[0]) + r[1] * (x[1] - x_ref[1]);
}

static inline void evaluate(const Instance *m, Evaluation *out) {
    const double *x = m->values + VR_X, *x_ref = m->values + VR_X_REF;
    double z = dot_error(m->c, x, x_ref);
    double z_hat = m->started ? m->z_hat : z;
    double e = z - z_hat;
    double v = sgn(m->cb) * m->rho * e / (fabs(e) + m->epsilon);
    double d_hat = m->beta * e / m->cb + v;
    double sigma_hat = dot_error(m->surface, x, x_ref) + m->cb * (m->u + d_hat);
    double omega = (-dot_error(m->surface_rate, x, x_ref) - m->surface_rate_u * m->u -
                    m->gamma * sigma_hat - m->delta * sgn(sigma_hat)) /
                   m->cb;
    out->s.u = m->u;
    out->s.omega = omega;
    out->s.sigma_hat = sigma_hat;
    out->s.d_hat = d_hat;
    out->z_hat = z_hat;
    out->z_hat_rate = dot_error(m->ca, x, x_ref) + m->beta * e + m->cb * (m->u + v);
}

COLD static void not_finite_message(const Evaluation *ev, double ts, char *out, size_t len) {
    snprintf(out, len,
             "the law is not finite at this sample (omega = %.6g, sigma_hat = %.6g, d_hat = "
             "%.6g, next z_hat = %.6g): x or x_ref is too large for this design, or the step "
             "of %.6g s too long; the step is refused, nothing changed",
             ev->s.omega, ev->s.sigma_hat, ev->s.d_hat, ev->z_hat + ts * ev->z_hat_rate, ts);
}

/* One sample of `ts` seconds with `ev` (of the current state). Refused before anything
 * changes if a signal or the next estimator state is not finite (the clamp would turn an
 * infinite omega into a finite u). 0 on success. */
static inline int sample(Instance *m, const Evaluation *ev, double ts, char *why, size_t len) {
    double next_z_hat = ev->z_hat + ts * ev->z_hat_rate;
    double u;
    if (UNLIKELY(!(isfinite(ev->s.omega) & isfinite(ev->s.sigma_hat) & isfinite(ev->s.d_hat) &
                   isfinite(next_z_hat)))) {
        not_finite_message(ev, ts, why, len);
        return 1;
    }
    u = m->u + ts * ev->s.omega;
    if (u < m->u_min) u = m->u_min;
    if (u > m->u_max) u = m->u_max;
    m->u = u;
    m->z_hat = next_z_hat;
    m->started = 1;
    m->held = ev->s;
    return 0;
}

/* ---------------------------------------------------------------------------------------
 * The sample clock (docs/sample-clock.md, src/control/sample_clock.rs). */

static inline double instant(const Clock *c, uint64_t k) {
    return c->start + (double)(int64_t)k * c->period;
}

/* The samples of the step [t, t + h) with the FMU's time tolerance: their number in *taken,
 * the counter moved past them. -1 (nothing changed) for a step of too many samples, -2 for a
 * clock whose next sample lies more than the longest step before t (a restored clock may lag
 * the step arbitrarily far: the catch-up is bounded as well). */
static inline int clock_step(Clock *c, double t, double h, double time_tol, uint64_t *taken) {
    double shorter, snap, tol, end, at;
    uint64_t k;
    if (UNLIKELY(isnan(h) || h > c->longest_step)) return -1;
    shorter = h < c->period ? h : c->period;
    snap = SNAP * shorter;
    tol = time_tol > snap ? time_tol : snap;
    if (!c->has_start) {
        c->start = t;
        c->has_start = 1;
    }
    end = t + h;
    k = c->next + (uint64_t)c->due;
    at = instant(c, k);
    if (UNLIKELY(at < t - c->longest_step)) return -2;
    while (at < end - tol) {
        k++;
        at = instant(c, k);
    }
    *taken = k - c->next;
    c->next = k;
    c->due = at <= end + tol;
    return 0;
}

/* ---------------------------------------------------------------------------------------
 * Configuration (at fmi2ExitInitializationMode): the design checks of Design::new for n = 2,
 * the law, the sample period, the actuator limits. 0 on success, else the reason in `why`. */

/* x scaled by a power of two so that max |entries| lies in [0.5, 1) (exact). */
static int exponent_of(const double *v, int n) {
    double largest = 0.0;
    int i, e = 0;
    for (i = 0; i < n; i++)
        if (fabs(v[i]) > largest) largest = fabs(v[i]);
    if (largest == 0.0) return 0;
    frexp(largest, &e);
    return e;
}

COLD static int configure(Instance *m, char *why, size_t len) {
    const double *v = m->values;
    const double *a = v + VR_A, *b = v + VR_B, *c = v + VR_C;
    double lambda = v[VR_LAMBDA], law = v[VR_LAW];
    double as[4], bs[2], cs[2], cb_scaled, terms, a_norm, zero, ts, product;
    double ca[2], surface[2], surface_rate[2], cb, surface_rate_u, bandwidth;
    int i, ea, eb, ec;
    static const char *const GAIN_NAMES[6] = {"lambda", "gamma", "delta",
                                              "beta",   "rho",   "epsilon"};

    /* Sizes are fixed (n = 2); values finite (set checks them, start values are). */
    for (i = VR_A; i <= VR_U0; i++)
        if (!isfinite(v[i])) {
            snprintf(why, len, "%s = %g is not finite", NAMES[i], v[i]);
            return 1;
        }
    for (i = 0; i < 6; i++)
        if (!(v[VR_LAMBDA + i] > 0.0)) {
            snprintf(why, len, "%s = %.6g must be positive", GAIN_NAMES[i], v[VR_LAMBDA + i]);
            return 1;
        }
    /* CB != 0 relative to its terms, on copies scaled by powers of two. */
    ea = exponent_of(a, 4);
    eb = exponent_of(b, 2);
    ec = exponent_of(c, 2);
    for (i = 0; i < 4; i++) as[i] = ldexp(a[i], -ea);
    for (i = 0; i < 2; i++) {
        bs[i] = ldexp(b[i], -eb);
        cs[i] = ldexp(c[i], -ec);
    }
    cb_scaled = cs[0] * bs[0] + cs[1] * bs[1];
    terms = fabs(cs[0] * bs[0]) + fabs(cs[1] * bs[1]);
    if (terms == 0.0 || fabs(cb_scaled) <= 1e-10 * terms) {
        snprintf(why, len,
                 "C*B = %.6g is zero relative to its terms (|C*B| / sum|C_i B_i| = %.6g, "
                 "needs more than 1e-10): the law divides by C*B",
                 ldexp(cb_scaled, eb + ec), terms == 0.0 ? 0.0 : fabs(cb_scaled) / terms);
        return 1;
    }
    cb = c[0] * b[0] + c[1] * b[1];
    if (!isnormal(cb)) {
        snprintf(why, len, "C*B = %g is out of the range of normal doubles", cb);
        return 1;
    }
    /* The law's rows, as Design's law_terms computes them. */
    for (i = 0; i < 2; i++) ca[i] = c[0] * a[i] + c[1] * a[2 + i];
    for (i = 0; i < 2; i++) surface[i] = ca[i] + c[i] * lambda;
    for (i = 0; i < 2; i++) surface_rate[i] = (ca[0] * a[i] + ca[1] * a[2 + i]) + ca[i] * lambda;
    surface_rate_u = (ca[0] * b[0] + ca[1] * b[1]) + lambda * cb;
    bandwidth = v[VR_BETA] + fabs(cb) * v[VR_RHO] / v[VR_EPSILON];
    if (!(isfinite(ca[0]) && isfinite(ca[1]) && isfinite(surface[0]) && isfinite(surface[1]) &&
          isfinite(surface_rate[0]) && isfinite(surface_rate[1]) && isfinite(surface_rate_u) &&
          isfinite(bandwidth))) {
        snprintf(why, len, "the law's rows (C*A, C*A + lambda*C, C*A^2 + lambda*C*A, "
                           "C*A*B + lambda*C*B, the estimator bandwidth) overflow");
        return 1;
    }
    /* Minimum phase: the one zero of (A, B, C) for n = 2 is the trace of
     * A_eq = A - B (CB)^-1 CA (C A_eq = 0, so its other eigenvalue is 0). Scaled A. */
    a_norm = sqrt(as[0] * as[0] + as[1] * as[1] + as[2] * as[2] + as[3] * as[3]);
    {
        double cas[2], cabs;
        cas[0] = cs[0] * as[0] + cs[1] * as[2];
        cas[1] = cs[0] * as[1] + cs[1] * as[3];
        cabs = cas[0] * bs[0] + cas[1] * bs[1];
        zero = as[0] + as[3] - cabs / cb_scaled;
    }
    if (!(zero < -1e-10 * a_norm)) {
        snprintf(why, len,
                 "not minimum phase: the zero of (A, B, C) is %.6g (needs a real part below "
                 "-1e-10*|A|)",
                 ldexp(zero, ea));
        return 1;
    }
    /* Controllable (A, B): the orthogonal staircase for n = 2. */
    {
        double nb = sqrt(bs[0] * bs[0] + bs[1] * bs[1]), q[2], w[2], p;
        int pass;
        q[0] = bs[0] / nb;
        q[1] = bs[1] / nb;
        w[0] = as[0] * q[0] + as[1] * q[1];
        w[1] = as[2] * q[0] + as[3] * q[1];
        for (pass = 0; pass < 2; pass++) {
            p = q[0] * w[0] + q[1] * w[1];
            w[0] -= p * q[0];
            w[1] -= p * q[1];
        }
        if (!(sqrt(w[0] * w[0] + w[1] * w[1]) > 1e-10 * a_norm)) {
            snprintf(why, len, "(A, B) is not controllable");
            return 1;
        }
    }
    /* The law. */
    if (!(law >= 1.0 && law <= 4.0 && law == floor(law))) {
        snprintf(why, len,
                 "law = %g: expected one of fsmc = 1, smc = 2, boundary_layer = 3, "
                 "super_twisting = 4",
                 law);
        return 1;
    }
    for (i = VR_K; i <= VR_STA_L; i++) {
        int ok = isfinite(v[i]) && (i == VR_K ? v[i] >= 0.0 : v[i] > 0.0);
        if (!ok) {
            snprintf(why, len, "%s = %g: must be finite and %s", NAMES[i], v[i],
                     i == VR_K ? ">= 0" : "> 0");
            return 1;
        }
    }
    if (law != 1.0) {
        snprintf(why, len, "law = %d (%s): this C build implements the law fsmc only",
                 (int)law, LAW_NAMES[(int)law]);
        return 1;
    }
    /* The sample period and the estimator's limit Ts*a < 2 (a warning at >= 1). */
    ts = v[VR_SAMPLE_PERIOD];
    if (!(isfinite(ts) && ts >= 0.0)) {
        snprintf(why, len,
                 "sample_period = %.6g: must be a positive number of seconds, or 0 (every "
                 "communication step is one sample)",
                 ts);
        return 1;
    }
    product = ts * bandwidth;
    if (ts > 0.0 && product >= 2.0) {
        snprintf(why, len,
                 "sample period %.6g s: Ts*a = %.6g >= 2, the discrete disturbance estimator "
                 "is unstable (a = beta + |CB|*rho/epsilon = %.6g rad/s); use Ts < %.6g s",
                 ts, product, bandwidth, 2.0 / bandwidth);
        return 1;
    }
    /* Actuator limits. */
    if (!(v[VR_U_MIN] < v[VR_U_MAX])) {
        snprintf(why, len, "the actuator limits u_min = %.6g, u_max = %.6g need u_min < u_max",
                 v[VR_U_MIN], v[VR_U_MAX]);
        return 1;
    }
    if (!(v[VR_U0] >= v[VR_U_MIN] && v[VR_U0] <= v[VR_U_MAX])) {
        snprintf(why, len, "u0 = %.6g lies outside the actuator limits [u_min, u_max] = [%.6g, %.6g]",
                 v[VR_U0], v[VR_U_MIN], v[VR_U_MAX]);
        return 1;
    }
    if (ts > 0.0 && product >= 1.0)
        log_warning(m,
                    "sample period %.6g s: Ts*a = %.6g >= 1, the disturbance estimate "
                    "alternates in sign from sample to sample while it decays",
                    ts, product);

    for (i = 0; i < 2; i++) {
        m->c[i] = c[i];
        m->ca[i] = ca[i];
        m->surface[i] = surface[i];
        m->surface_rate[i] = surface_rate[i];
    }
    m->cb = cb;
    m->surface_rate_u = surface_rate_u;
    m->gamma = v[VR_GAMMA];
    m->delta = v[VR_DELTA];
    m->beta = v[VR_BETA];
    m->rho = v[VR_RHO];
    m->epsilon = v[VR_EPSILON];
    m->u0 = v[VR_U0];
    m->u_min = v[VR_U_MIN];
    m->u_max = v[VR_U_MAX];
    m->bandwidth = bandwidth;
    m->u = m->u0;
    m->z_hat = 0.0;
    m->started = 0;
    /* The law at the set point (first sample, u = u0) must be finite. */
    {
        double saved[4];
        Evaluation ev;
        memcpy(saved, m->values + VR_X, sizeof saved);
        memset(m->values + VR_X, 0, sizeof saved);
        evaluate(m, &ev);
        memcpy(m->values + VR_X, saved, sizeof saved);
        if (!(isfinite(ev.s.omega) && isfinite(ev.s.sigma_hat) && isfinite(ev.s.d_hat) &&
              isfinite(ev.z_hat_rate))) {
            snprintf(why, len, "the law is not finite at the set point (omega = %.6g)",
                     ev.s.omega);
            return 1;
        }
    }
    m->has_clock = ts > 0.0;
    m->clock.period = ts;
    m->clock.longest_step = MAX_SAMPLES_PER_STEP * ts;
    m->clock.start = 0.0;
    m->clock.has_start = 0;
    m->clock.next = 0;
    m->clock.due = 1;
    m->held.u = m->u0;
    m->held.omega = m->held.sigma_hat = m->held.d_hat = 0.0;
    m->checked_step = NAN;
    m->told_several_samples = m->told_estimator = 0;
    m->have_evaluation = 0;
    m->running = 1;
    log_info(m, "law fsmc, %s %.6g s; design: CB = %.6g, estimator bandwidth a = %.6g rad/s, "
                "zero: %.6g",
             ts > 0.0 ? "sample period" : "one sample per communication step, sample_period =",
             ts, cb, bandwidth, ldexp(zero, ea));
    return 0;
}

/* ---------------------------------------------------------------------------------------
 * Outputs: calculated when read after a change, with the non-finite check. */

/* The outputs at a communication point: at a sample instant that sample's, for the inputs
 * as set now; between samples the last sample's (held). `+ 0.0` writes a zero as +0. */
static inline void calculate(Instance *m) {
    Signals s;
    if (!m->running) return;
    if (!m->has_clock || m->clock.due) {
        evaluate(m, &m->evaluation);
        m->have_evaluation = 1;
        s = m->evaluation.s;
    } else {
        m->have_evaluation = 0;
        s = m->held;
    }
    m->values[VR_U] = s.u + 0.0;
    m->values[VR_OMEGA] = s.omega + 0.0;
    m->values[VR_SIGMA_HAT] = s.sigma_hat + 0.0;
    m->values[VR_D_HAT] = s.d_hat + 0.0;
}

/* Before the first sample: u = u0, the other outputs 0. */
static void calculate_initial(Instance *m) {
    m->values[VR_U] = m->values[VR_U0] + 0.0;
    m->values[VR_OMEGA] = m->values[VR_SIGMA_HAT] = m->values[VR_D_HAT] = 0.0;
    m->have_evaluation = 0;
}

static inline int any_non_finite4(const double *v) {
    return !(isfinite(v[0]) & isfinite(v[1]) & isfinite(v[2]) & isfinite(v[3]));
}

/* Puts the outputs back as they were and says which one was not finite. */
COLD static void reject_calculation(Instance *m, char *why, size_t len) {
    int i;
    for (i = 0; i < 4; i++)
        if (!isfinite(m->values[i])) {
            snprintf(why, len, "%s (vr %d) became %g at t = %.17g: the model left its valid range",
                     NAMES[i], i, m->values[i], m->time);
            break;
        }
    memcpy(m->values, m->previous, sizeof m->previous);
}

/* Configures if parameters changed, recalculates if outputs are stale; 0 on success. */
static inline int refresh(Instance *m, char *why, size_t len) {
    if (UNLIKELY(m->config_stale)) {
        char reason[1024];
        if (configure(m, reason, sizeof reason) != 0) {
            snprintf(why, len, "invalid parameters: %s", reason);
            return 1;
        }
        m->config_stale = 0;
        m->outputs_stale = 1;
    }
    if (m->outputs_stale) {
        memcpy(m->previous, m->values, sizeof m->previous);
        calculate(m);
        if (UNLIKELY(any_non_finite4(m->values))) {
            reject_calculation(m, why, len);
            return 1;
        }
        m->outputs_stale = 0;
    }
    return 0;
}

/* ---------------------------------------------------------------------------------------
 * Instantiation and the state machine. */

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String instance_name, fmi2Type fmu_type,
                                     fmi2String guid, fmi2String resource_location,
                                     const fmi2CallbackFunctions *functions,
                                     fmi2Boolean visible, fmi2Boolean logging_on) {
    Instance *m;
    const char *name = instance_name != NULL ? instance_name : "(unnamed)";
    (void)visible;
    (void)resource_location; /* no resources */
    if (functions == NULL) return NULL;
    if (instance_name == NULL || fmu_type != fmi2CoSimulation || guid == NULL ||
        strcmp(guid, GUID) != 0) {
        if (functions->logger != NULL) {
            char text[512];
            snprintf(text, sizeof text, "fmi2Instantiate: %s",
                     instance_name == NULL ? "instanceName is NULL"
                     : fmu_type != fmi2CoSimulation
                         ? "fmuType is not supported: this FMU implements Co-Simulation (1) only"
                     : guid == NULL ? "fmuGUID is NULL"
                                    : "fmuGUID does not match this FMU's modelDescription");
            functions->logger(functions->componentEnvironment, name, fmi2Error,
                              "logStatusError", text);
        }
        return NULL;
    }
    m = calloc(1, sizeof *m);
    if (m == NULL) return NULL;
    m->name = malloc(strlen(name) + 1);
    if (m->name == NULL) {
        free(m);
        return NULL;
    }
    strcpy(m->name, name);
    m->magic = MAGIC;
    m->state = S_INSTANTIATED;
    m->logger = functions->logger;
    m->environment = functions->componentEnvironment;
    m->logging_on = logging_on != fmi2False;
    m->categories_on[0] = m->categories_on[1] = m->categories_on[2] = m->categories_on[3] = 1;
    memcpy(m->values, START, sizeof START);
    m->stop_time = INFINITY;
    m->config_stale = m->outputs_stale = 1;
    return m;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    Instance *m = component(c);
    if (m == NULL) return;
    if (!(m->state & FREE_STATES)) {
        log_error(m, "fmi2FreeInstance", "illegal call in state %s", state_name(m->state));
        return;
    }
    m->magic = 0;
    free(m->name);
    free(m);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                      const fmi2String categories[]) {
    Instance *m = component(c);
    int enabled[4], i;
    size_t k;
    if (m == NULL) return fmi2Error;
    if (!(m->state & (FREE_STATES | S_STEP_IN_PROGRESS))) return illegal(m, "fmi2SetDebugLogging");
    if (n != 0 && categories == NULL)
        return fail(m, "fmi2SetDebugLogging", "categories is NULL but its length is %zu", n);
    for (i = 0; i < 4; i++) enabled[i] = n == 0;
    for (k = 0; k < n; k++) {
        int found = -1;
        for (i = 0; i < 4; i++)
            if (categories[k] != NULL && strcmp(categories[k], CATEGORIES[i]) == 0) found = i;
        if (found < 0) {
            log_error(m, "fmi2SetDebugLogging",
                      "unknown log category \"%s\" (declared: logEvents, logStatusWarning, "
                      "logStatusError, logStatusFatal); nothing changed",
                      categories[k] != NULL ? categories[k] : "(NULL)");
            return fmi2Error;
        }
        enabled[found] = 1;
    }
    m->logging_on = on != fmi2False;
    memcpy(m->categories_on, enabled, sizeof enabled);
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined,
                                      fmi2Real tolerance, fmi2Real start, fmi2Boolean stop_defined,
                                      fmi2Real stop) {
    Instance *m = component(c);
    const char *f = "fmi2SetupExperiment";
    if (m == NULL) return fmi2Error;
    if (m->state != S_INSTANTIATED) return illegal(m, f);
    if (!isfinite(start)) return fail(m, f, "start time %g is not finite", start);
    if (stop_defined && (isnan(stop) || stop < start))
        return fail(m, f, "stop time %g is before start time %g", stop, start);
    if (tolerance_defined && !(isfinite(tolerance) && tolerance > 0.0))
        return fail(m, f, "tolerance %g must be positive", tolerance);
    m->start_time = m->time = m->last_successful_time = start;
    m->stop_time = stop_defined ? stop : INFINITY;
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *m = component(c);
    if (m == NULL) return fmi2Error;
    if (m->state != S_INSTANTIATED) return illegal(m, "fmi2EnterInitializationMode");
    m->state = S_INIT;
    m->time = m->start_time;
    m->config_stale = m->outputs_stale = 1;
    log_info(m, "initialization mode at t = %g", m->time);
    return fmi2OK;
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *m = component(c);
    char why[1536];
    if (m == NULL) return fmi2Error;
    if (m->state != S_INIT) return illegal(m, "fmi2ExitInitializationMode");
    m->outputs_stale = 1;
    if (refresh(m, why, sizeof why) != 0) return fail(m, "fmi2ExitInitializationMode", "%s", why);
    m->state = S_STEP_COMPLETE;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *m = component(c);
    if (m == NULL) return fmi2Error;
    if (!(m->state & (S_STEP_COMPLETE | S_STEP_FAILED))) return illegal(m, "fmi2Terminate");
    m->state = S_TERMINATED;
    log_info(m, "terminated at t = %g", m->time);
    return fmi2OK;
}

EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    Instance *m = component(c);
    if (m == NULL) return fmi2Error;
    if (!(m->state & FREE_STATES)) return illegal(m, "fmi2Reset");
    memcpy(m->values, START, sizeof START);
    m->state = S_INSTANTIATED;
    m->start_time = m->time = m->last_successful_time = 0.0;
    m->stop_time = INFINITY;
    m->config_stale = m->outputs_stale = 1;
    m->running = 0;
    m->have_evaluation = 0;
    log_info(m, "reset");
    return fmi2OK;
}

/* ---------------------------------------------------------------------------------------
 * Get and Set. */

/* Why a get is refused: state, then each value reference. */
COLD static fmi2Status refuse_get(Instance *m, const char *f, const fmi2ValueReference *vr,
                                  size_t n, unsigned flag, const char *type) {
    size_t k;
    if (!(m->state & GET_STATES)) return illegal(m, f);
    for (k = 0; k < n; k++) {
        if (vr[k] >= NVARS)
            return fail(m, f, "unknown value reference %u (the model has %d variables)", vr[k],
                        NVARS);
        if (!(ACCESS[vr[k]] & flag))
            return fail(m, f, "%s (vr %u) is a%s variable, not %s", NAMES[vr[k]], vr[k],
                        ACCESS[vr[k]] & A_REAL ? " Real" : "n Integer", type);
    }
    return fail(m, f, "inconsistent access checks");
}

/* Outputs brought up to date for a get (StepComplete: refresh; Initialization Mode: the
 * initial values); 0 on success, else the call's status. */
static inline int prepare_get(Instance *m, const char *f, fmi2Status *status) {
    char why[1536];
    if (m->state == S_STEP_COMPLETE) {
        if (UNLIKELY(refresh(m, why, sizeof why) != 0)) {
            *status = fail(m, f, "%s", why);
            return 1;
        }
    } else if (m->state == S_INIT) {
        memcpy(m->previous, m->values, sizeof m->previous);
        calculate_initial(m);
        if (any_non_finite4(m->values)) {
            reject_calculation(m, why, sizeof why);
            log_error(m, f, "%s", why); /* refused; the instance stays in Initialization Mode */
            *status = fmi2Error;
            return 1;
        }
    }
    return 0;
}

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                              fmi2Real value[]) {
    Instance *m = component(c);
    const char *f = "fmi2GetReal";
    fmi2Status status;
    size_t k;
    int fault, readable = 1;
    if (UNLIKELY(m == NULL)) return fmi2Error;
    if (UNLIKELY((fault = array_fault(vr, nvr, sizeof *vr, _Alignof(fmi2ValueReference))) != 0))
        return refuse_array(m, f, "vr", fault, nvr, GET_STATES);
    if (UNLIKELY((fault = array_fault(value, nvr, sizeof *value, _Alignof(fmi2Real))) != 0))
        return refuse_array(m, f, "value", fault, nvr, GET_STATES);
    if (UNLIKELY(!(m->state & GET_STATES))) return illegal(m, f);
    if (prepare_get(m, f, &status) != 0) return status;
    for (k = 0; k < nvr; k++) {
        fmi2ValueReference r = vr[k];
        int ok = r < NVARS && (ACCESS[r] & A_REAL);
        if (ok) value[k] = m->values[r];
        readable &= ok;
    }
    if (UNLIKELY(!readable)) return refuse_get(m, f, vr, nvr, A_REAL, "Real");
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 fmi2Integer value[]) {
    Instance *m = component(c);
    const char *f = "fmi2GetInteger";
    fmi2Status status;
    size_t k;
    int fault;
    if (m == NULL) return fmi2Error;
    if ((fault = array_fault(vr, nvr, sizeof *vr, _Alignof(fmi2ValueReference))) != 0)
        return refuse_array(m, f, "vr", fault, nvr, GET_STATES);
    if ((fault = array_fault(value, nvr, sizeof *value, _Alignof(fmi2Integer))) != 0)
        return refuse_array(m, f, "value", fault, nvr, GET_STATES);
    if (!(m->state & GET_STATES)) return illegal(m, f);
    if (prepare_get(m, f, &status) != 0) return status;
    for (k = 0; k < nvr; k++) {
        if (!(vr[k] < NVARS && (ACCESS[vr[k]] & A_INTEGER)))
            return refuse_get(m, f, vr, nvr, A_INTEGER, "Integer");
        value[k] = (fmi2Integer)m->values[vr[k]];
    }
    return fmi2OK;
}

/* Why a set is refused: the state, then the first value reference that is unknown, of
 * another type, not settable now, not finite, or not an item. */
COLD static fmi2Status refuse_set(Instance *m, const char *f, const fmi2ValueReference *vr,
                                  size_t n, const double *real, const fmi2Integer *integer,
                                  unsigned flag) {
    size_t k;
    int initialized = m->state == S_STEP_COMPLETE;
    unsigned settable = initialized ? A_SET_AFTER_INIT : A_SET_BEFORE_INIT;
    if (!(m->state & SET_STATES)) return illegal(m, f);
    for (k = 0; k < n; k++) {
        double value = real != NULL ? real[k] : (double)integer[k];
        if (vr[k] >= NVARS)
            return fail(m, f, "unknown value reference %u (the model has %d variables)", vr[k],
                        NVARS);
        if (!(ACCESS[vr[k]] & flag))
            return fail(m, f, "%s (vr %u) is a%s variable, not %s", NAMES[vr[k]], vr[k],
                        ACCESS[vr[k]] & A_REAL ? " Real" : "n Integer",
                        flag == A_REAL ? "Real" : "Integer");
        if (!(ACCESS[vr[k]] & settable))
            return fail(m, f, "%s (vr %u) is a%s variable and cannot be set in state %s",
                        NAMES[vr[k]], vr[k],
                        vr[k] <= VR_D_HAT ? " calculated output" : " fixed parameter",
                        state_name(m->state));
        if (!isfinite(value))
            return fail(m, f, "%s (vr %u): value %g is not finite", NAMES[vr[k]], vr[k], value);
        if ((ACCESS[vr[k]] & A_ENUMERATION) && !(value >= 1.0 && value <= 4.0))
            return fail(m, f,
                        "%s (vr %u): %g is not an item of Law (fsmc = 1, smc = 2, "
                        "boundary_layer = 3, super_twisting = 4)",
                        NAMES[vr[k]], vr[k], value);
    }
    return fail(m, f, "inconsistent access checks");
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                              const fmi2Real value[]) {
    Instance *m = component(c);
    const char *f = "fmi2SetReal";
    unsigned required;
    size_t k;
    int fault, valid = 1, parameters = 0, changed = 0;
    if (UNLIKELY(m == NULL)) return fmi2Error;
    if (UNLIKELY((fault = array_fault(vr, nvr, sizeof *vr, _Alignof(fmi2ValueReference))) != 0))
        return refuse_array(m, f, "vr", fault, nvr, SET_STATES);
    if (UNLIKELY((fault = array_fault(value, nvr, sizeof *value, _Alignof(fmi2Real))) != 0))
        return refuse_array(m, f, "value", fault, nvr, SET_STATES);
    /* Checked whole first, so that a refused request changes nothing. */
    required = A_REAL | (m->state == S_STEP_COMPLETE ? A_SET_AFTER_INIT : A_SET_BEFORE_INIT);
    valid = (m->state & SET_STATES) != 0;
    for (k = 0; k < nvr; k++) {
        fmi2ValueReference r = vr[k];
        valid &= r < NVARS && (ACCESS[r < NVARS ? r : 0] & required) == required &&
                 isfinite(value[k]);
    }
    if (UNLIKELY(!valid)) return refuse_set(m, f, vr, nvr, value, NULL, A_REAL);
    for (k = 0; k < nvr; k++) {
        double *slot = &m->values[vr[k]];
        uint64_t before, after;
        memcpy(&before, slot, sizeof before);
        memcpy(&after, &value[k], sizeof after);
        parameters |= (ACCESS[vr[k]] & A_PARAMETER) != 0;
        changed |= before != after;
        *slot = value[k];
    }
    m->config_stale |= parameters;
    /* Inputs set to the values they had keep the outputs calculated for them. */
    m->outputs_stale |= changed;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 const fmi2Integer value[]) {
    Instance *m = component(c);
    const char *f = "fmi2SetInteger";
    unsigned required;
    size_t k;
    int fault, valid;
    if (m == NULL) return fmi2Error;
    if ((fault = array_fault(vr, nvr, sizeof *vr, _Alignof(fmi2ValueReference))) != 0)
        return refuse_array(m, f, "vr", fault, nvr, SET_STATES);
    if ((fault = array_fault(value, nvr, sizeof *value, _Alignof(fmi2Integer))) != 0)
        return refuse_array(m, f, "value", fault, nvr, SET_STATES);
    required = A_INTEGER | (m->state == S_STEP_COMPLETE ? A_SET_AFTER_INIT : A_SET_BEFORE_INIT);
    valid = (m->state & SET_STATES) != 0;
    for (k = 0; k < nvr && valid; k++)
        valid = vr[k] < NVARS && (ACCESS[vr[k]] & required) == required &&
                (!(ACCESS[vr[k]] & A_ENUMERATION) || (value[k] >= 1 && value[k] <= 4));
    if (!valid) return refuse_set(m, f, vr, nvr, NULL, value, A_INTEGER);
    for (k = 0; k < nvr; k++) {
        if (m->values[vr[k]] != (double)value[k]) m->outputs_stale = 1;
        m->values[vr[k]] = (double)value[k];
        m->config_stale = 1; /* the only Integer variable is the parameter law */
    }
    return fmi2OK;
}

/* Get/Set of a type this FMU has no variables of: an empty request succeeds. */
static fmi2Status no_variables(fmi2Component c, const char *f, unsigned allowed,
                               const fmi2ValueReference vr[], size_t nvr, const char *type) {
    Instance *m = component(c);
    if (m == NULL) return fmi2Error;
    if (!(m->state & allowed)) return illegal(m, f);
    if (nvr == 0) return fmi2OK;
    if (vr == NULL) return fail(m, f, "vr is NULL but its length is %zu", nvr);
    return fail(m, f, "unknown value reference %u: the model has no %s variables", vr[0], type);
}

EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 fmi2Boolean value[]) {
    (void)value;
    return no_variables(c, "fmi2GetBoolean", GET_STATES, vr, nvr, "Boolean");
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                fmi2String value[]) {
    (void)value;
    return no_variables(c, "fmi2GetString", GET_STATES, vr, nvr, "String");
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 const fmi2Boolean value[]) {
    (void)value;
    return no_variables(c, "fmi2SetBoolean", SET_STATES, vr, nvr, "Boolean");
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                const fmi2String value[]) {
    (void)value;
    return no_variables(c, "fmi2SetString", SET_STATES, vr, nvr, "String");
}

/* ---------------------------------------------------------------------------------------
 * The step. */

/* Why fmi2DoStep(t, h) cannot run: the state, the step size, its resolution, the
 * communication point, the stop time, in that order. */
COLD static fmi2Status refuse_step(Instance *m, double t, double h) {
    const char *f = "fmi2DoStep";
    double tol;
    if (m->state != S_STEP_COMPLETE) return illegal(m, f);
    if (!(isfinite(h) && h > 0.0))
        return fail(m, f, "communication step size %g must be positive and finite", h);
    if (!isfinite(t)) return fail(m, f, "communication point %g is not finite", t);
    tol = time_tolerance(t, h);
    if (h <= 2.0 * tol)
        return fail(m, f,
                    "communication step size %g s is below the resolution of the time %g s: "
                    "steps there must be longer than %g s",
                    h, t, 2.0 * tol);
    if (fabs(t - m->time) > tol)
        return fail(m, f,
                    "communication point %.17g does not match the FMU's time %.17g (difference "
                    "%g s, tolerance %g s)",
                    t, m->time, t - m->time, tol);
    return fail(m, f,
                "at communication point %g a step of %g s was requested, but the stop time of "
                "fmi2SetupExperiment is %g",
                t, h, m->stop_time);
}

/* With sample_period = 0: a new step size against the estimator's limit. */
COLD static int step_size_check(Instance *m, double h, char *why, size_t len) {
    double product = h * m->bandwidth;
    if (product >= 2.0) {
        snprintf(why, len,
                 "with sample_period = 0 the communication step is the sample period: sample "
                 "period %.6g s: Ts*a = %.6g >= 2, the discrete disturbance estimator is "
                 "unstable (a = %.6g rad/s); use Ts < %.6g s",
                 h, product, m->bandwidth, 2.0 / m->bandwidth);
        return 1;
    }
    if (product >= 1.0 && !m->told_estimator) {
        log_warning(m, "sample period %.6g s: Ts*a = %.6g >= 1, the disturbance estimate "
                       "alternates in sign while it decays", h, product);
        m->told_estimator = 1;
    }
    return 0;
}

/* The samples after the first of a step that spans several, with the inputs held. */
COLD static int several_samples(Instance *m, double h, double ts, uint64_t samples, char *why,
                                size_t len) {
    uint64_t k;
    Evaluation ev;
    for (k = 1; k < samples; k++) {
        evaluate(m, &ev);
        if (sample(m, &ev, ts, why, len) != 0) return 1;
    }
    if (!m->told_several_samples) {
        log_warning(m,
                    "a communication step of %.6g s spans %llu samples of %.6g s: the "
                    "controller samples the inputs as set at the start of the step, and the "
                    "plant receives u only at communication points; logged once",
                    h, (unsigned long long)samples, ts);
        m->told_several_samples = 1;
    }
    return 0;
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h,
                             fmi2Boolean no_set_prior) {
    Instance *m = component(c);
    double tol, ts;
    uint64_t samples;
    char why[1536];
    int calculated;
    (void)no_set_prior;
    if (UNLIKELY(m == NULL)) return fmi2Error;
    /* One test for the usual step (NaN or infinite t or h fail a comparison). */
    tol = time_tolerance(t, h);
    if (UNLIKELY(!(m->state == S_STEP_COMPLETE && h > 2.0 * tol && fabs(t - m->time) <= tol &&
                   t + h <= m->stop_time + tol)))
        return refuse_step(m, t, h);
    if (UNLIKELY(!m->running)) return fail(m, "fmi2DoStep", "the controller is not configured");
    /* Outputs not stale: the last calculation was at this state with these inputs. */
    calculated = !m->outputs_stale;
    if (m->has_clock) {
        Clock before = m->clock;
        int clocked = clock_step(&m->clock, t, h, tol, &samples);
        if (UNLIKELY(clocked == -2))
            return fail(m, "fmi2DoStep",
                        "the sample clock's next sample lies more than %g samples of %g s "
                        "before the step's start (was the FMU state set from another run?)",
                        MAX_SAMPLES_PER_STEP, m->clock.period);
        if (UNLIKELY(clocked != 0))
            return fail(m, "fmi2DoStep",
                        "a communication step of %g s spans %g samples of %g s, more than the "
                        "%g one call may take (use shorter steps or a longer sample_period)",
                        h, h / m->clock.period, m->clock.period, MAX_SAMPLES_PER_STEP);
        ts = m->clock.period;
        if (samples != 0) {
            Evaluation fresh;
            const Evaluation *first = &m->evaluation;
            if (!(calculated && m->have_evaluation)) {
                evaluate(m, &fresh);
                first = &fresh;
            }
            if (LIKELY(samples == 1)) {
                if (UNLIKELY(sample(m, first, ts, why, sizeof why) != 0)) {
                    m->clock = before;
                    return fail(m, "fmi2DoStep", "%s", why);
                }
            } else {
                /* A refused sample refuses the whole step: keep what to put back. */
                double u = m->u, z_hat = m->z_hat;
                int started = m->started;
                Signals held = m->held;
                if (sample(m, first, ts, why, sizeof why) != 0 ||
                    several_samples(m, h, ts, samples, why, sizeof why) != 0) {
                    m->clock = before;
                    m->u = u;
                    m->z_hat = z_hat;
                    m->started = started;
                    m->held = held;
                    return fail(m, "fmi2DoStep", "%s", why);
                }
            }
        }
    } else {
        Evaluation fresh;
        const Evaluation *first = &m->evaluation;
        /* sample_period = 0: the step is the sample period, checked once per step size. */
        if (UNLIKELY(h != m->checked_step)) {
            if (step_size_check(m, h, why, sizeof why) != 0)
                return fail(m, "fmi2DoStep", "%s", why);
        }
        m->checked_step = h;
        ts = h;
        if (!(calculated && m->have_evaluation)) {
            evaluate(m, &fresh);
            first = &fresh;
        }
        if (UNLIKELY(sample(m, first, ts, why, sizeof why) != 0))
            return fail(m, "fmi2DoStep", "%s", why);
    }
    /* The state moved on: the stored evaluation is not current any more. */
    m->have_evaluation = 0;
    m->time = t + h;
    m->last_successful_time = m->time;
    m->outputs_stale = 1;
    return fmi2OK;
}

/* ---------------------------------------------------------------------------------------
 * What this FMU does not support (declared false in the modelDescription). */

static fmi2Status unsupported(fmi2Component c, const char *f, unsigned allowed,
                              const char *why) {
    Instance *m = component(c);
    if (m == NULL) return fmi2Error;
    if (!(m->state & allowed)) return illegal(m, f);
    return fail(m, f, "not supported: %s", why);
}

#define NO_STATES "canGetAndSetFMUstate is false (this C build keeps no FMU states)"

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    return unsupported(c, "fmi2GetFMUstate", FREE_STATES, NO_STATES);
}
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    (void)s;
    return unsupported(c, "fmi2SetFMUstate", FREE_STATES, NO_STATES);
}
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    return unsupported(c, "fmi2FreeFMUstate", FREE_STATES, NO_STATES);
}
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    (void)s;
    (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize", FREE_STATES, NO_STATES);
}
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte bytes[],
                                        size_t size) {
    (void)s;
    (void)bytes;
    (void)size;
    return unsupported(c, "fmi2SerializeFMUstate", FREE_STATES, NO_STATES);
}
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                          fmi2FMUstate *s) {
    (void)s;
    (void)bytes;
    (void)size;
    return unsupported(c, "fmi2DeSerializeFMUstate", FREE_STATES, NO_STATES);
}
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                               size_t nu, const fmi2ValueReference z[],
                                               size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)dv, (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative", GET_STATES,
                       "providesDirectionalDerivative is false");
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                              size_t nvr, const fmi2Integer order[],
                                              const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives", SET_STATES,
                       "canInterpolateInputs is false");
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                               size_t nvr, const fmi2Integer order[],
                                               fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives",
                       S_STEP_COMPLETE | S_STEP_FAILED | S_STEP_CANCELED | S_TERMINATED | S_ERROR,
                       "maxOutputDerivativeOrder is 0");
}
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    return unsupported(c, "fmi2CancelStep", S_STEP_IN_PROGRESS, "canRunAsynchronuously is false");
}

/* A status kind this FMU has no value for: fmi2Discard, as the standard prescribes. */
static fmi2Status status_query(fmi2Component c, const char *f, const void *out, int kind,
                               int available) {
    Instance *m = component(c);
    if (m == NULL) return fmi2Error;
    if (!(m->state & STATUS_STATES)) return illegal(m, f);
    if (out == NULL) return fail(m, f, "value is NULL but its length is 1");
    if (available) return fmi2OK;
    emit(m, fmi2Discard, 1,
         kind == fmi2DoStepStatus || kind == fmi2PendingStatus
             ? "status not available: this FMU completes every fmi2DoStep synchronously"
             : "status kind not available");
    return fmi2Discard;
}

EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    return status_query(c, "fmi2GetStatus", value, (int)s, 0);
}
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    fmi2Status st = status_query(c, "fmi2GetRealStatus", value, (int)s, s == fmi2LastSuccessfulTime);
    if (st == fmi2OK) *value = ((Instance *)c)->last_successful_time;
    return st;
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                       fmi2Integer *value) {
    return status_query(c, "fmi2GetIntegerStatus", value, (int)s, 0);
}
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                       fmi2Boolean *value) {
    fmi2Status st = status_query(c, "fmi2GetBooleanStatus", value, (int)s, s == fmi2Terminated);
    if (st == fmi2OK) *value = fmi2False; /* the FMU never asks the master to stop */
    return st;
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                      fmi2String *value) {
    return status_query(c, "fmi2GetStringStatus", value, (int)s, 0);
}
