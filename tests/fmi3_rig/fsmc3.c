/* FMI 3.0 Co-Simulation test rig: the sampled FSMC law (docs/maths.md of the project, n = 2).
 *
 * An independent implementation of the controller, for the master's FMI 3.0 tests
 * (tests/master_fmi3.rs builds it). One source, three variants (compile with -DVARIANT_ARRAY,
 * -DVARIANT_SCALAR or -DVARIANT_CLOCKED; layout.h holds the value references, slots and start
 * values of each, the same as FSMC3*.xml beside it). Every one of the 75 functions of fmi3Functions.h is exported; those
 * outside our capabilities return fmi3Error with a log message.
 *
 * State machine: FMI 3.0 Co-Simulation's (Instantiated, Initialization, Event, Step,
 * Terminated). An fmi3Error return moves the instance to Terminated (FMI 3.0.1, common state
 * machine); nothing here returns fmi3Warning, fmi3Discard or fmi3Fatal.
 *
 * Call log: with the environment variable FSMC3_CALL_LOG=<file>, every call is appended to
 * that file with its arguments, the returned status and the state afterwards.
 */
#define _POSIX_C_SOURCE 200809L /* strdup */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

typedef enum { K_F64, K_ENUM, K_CLOCK } Kind;
typedef enum { C_INDEPENDENT, C_OUTPUT, C_INPUT, C_PARAMETER } Causality;
typedef struct {
    uint32_t vr;
    const char *name;
    Kind kind;
    Causality causality;
    int offset; /* first slot in the value store (-1 for the clock) */
    int count;  /* number of values (row-major for A) */
    bool clocked;
} VarInfo;

#include "layout.h"

#define N 2

/* States as bits, so that each function says where it may be called. */
enum {
    S_INSTANTIATED = 1 << 0,
    S_CONFIGURATION = 1 << 1,
    S_INITIALIZATION = 1 << 2,
    S_EVENT = 1 << 3,
    S_STEP = 1 << 4,
    S_RECONFIGURATION = 1 << 5,
    S_INTERMEDIATE_UPDATE = 1 << 6,
    S_TERMINATED = 1 << 7,
};
#define S_ANY (S_INSTANTIATED | S_CONFIGURATION | S_INITIALIZATION | S_EVENT | S_STEP | \
               S_RECONFIGURATION | S_INTERMEDIATE_UPDATE | S_TERMINATED)

static const char *state_name(int s) {
    switch (s) {
    case S_INSTANTIATED: return "Instantiated";
    case S_CONFIGURATION: return "ConfigurationMode";
    case S_INITIALIZATION: return "InitializationMode";
    case S_EVENT: return "EventMode";
    case S_STEP: return "StepMode";
    case S_RECONFIGURATION: return "ReconfigurationMode";
    case S_INTERMEDIATE_UPDATE: return "IntermediateUpdateMode";
    case S_TERMINATED: return "Terminated";
    default: return "?";
    }
}

/* Everything an FMU state captures: plain data, no pointers. */
typedef struct {
    int state;
    double v[NSLOTS];
    double t0, time, stop;
    bool stop_defined;
    bool configured;
    /* the law's rows, precomputed at fmi3ExitInitializationMode */
    double c[N], ca[N], surface[N], surface_rate[N];
    double cb, surface_rate_u, gamma, delta, beta, rho, epsilon, u_min, u_max, ts;
    /* controller state */
    double u, z_hat;
    bool started;
    /* sample clock: the next sample is t0 + k*ts; due: it is at the current time */
    int64_t k;
    bool due;
    bool clock_active;
    double held[4]; /* u, omega, sigma_hat, d_hat of the last sample */
} Persist;

typedef struct FmuState {
    uint64_t magic;
    Persist p;
} FmuState;

#define INSTANCE_MAGIC 0x33494d46534d4346ull /* "FCMSFMI3" */
#define STATE_MAGIC 0x5453334d46534d46ull
#define MAX_STATES 64

typedef struct {
    uint64_t magic;
    char *name;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
    bool logging_on;
    bool event_mode_used;
    Persist p;
    FmuState *states[MAX_STATES]; /* FMU states handed out and not freed */
} Instance;

/* ------------------------------------------------------------------ logging */

static FILE *call_log(void) {
    static FILE *f = NULL;
    static int tried = 0;
    if (!tried) {
        tried = 1;
        const char *path = getenv("FSMC3_CALL_LOG");
        if (path && *path) f = fopen(path, "a");
    }
    return f;
}

static const char *status_name(fmi3Status s) {
    static const char *names[] = {"OK", "Warning", "Discard", "Error", "Fatal"};
    return (unsigned)s < 5 ? names[s] : "?";
}

/* Appends "name fmi3X(args) -> status [state]" to the call log. */
static void trace(Instance *S, const char *fn, fmi3Status st, const char *fmt, ...) {
    FILE *f = call_log();
    if (!f) return;
    char args[512] = "";
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(args, sizeof args, fmt, ap);
    va_end(ap);
    fprintf(f, "%s %s(%s) -> %s [%s]\n", S && S->name ? S->name : "-", fn, args,
            status_name(st), S ? state_name(S->p.state) : "-");
    fflush(f);
}

static void logmsg(Instance *S, fmi3Status status, const char *category, const char *fmt, ...) {
    if (!S || !S->logger) return;
    if (status == fmi3OK && !S->logging_on) return;
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    S->logger(S->env, status, category, msg);
}

/* Logs an error of function fn and moves the instance to Terminated (FMI 3.0.1: "If any
 * function called in super state FMU State Setable returns fmi3Error, the FMU enters state
 * Terminated"). */
static fmi3Status fail(Instance *S, const char *fn, const char *fmt, ...) {
    char msg[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (S) {
        logmsg(S, fmi3Error, "logStatusError", "%s: %s", fn, msg);
        S->p.state = S_TERMINATED;
    }
    return fmi3Error;
}

static Instance *instance_of(fmi3Instance instance) {
    Instance *S = (Instance *)instance;
    if (!S || S->magic != INSTANCE_MAGIC) return NULL;
    return S;
}

/* NULL or unknown instance: fmi3Error without a log (there is no logger to call). */
#define GET_INSTANCE(fn, mask)                                                         \
    Instance *S = instance_of(instance);                                               \
    if (!S) return fmi3Error;                                                          \
    if (!(S->p.state & (mask))) {                                                      \
        const char *from = state_name(S->p.state);                                     \
        fmi3Status st_ = (mask) == 0                                                   \
            ? fail(S, fn, "not available in a Co-Simulation instance")                 \
            : fail(S, fn, "illegal call in state %s", from);                           \
        trace(S, fn, st_, "illegal in %s", from);                                      \
        return st_;                                                                    \
    }

/* ------------------------------------------------------------------ the law */

static double sgn(double v) { return v > 0 ? 1.0 : v < 0 ? -1.0 : 0.0; }

/* row . (x - x_ref), summed in index order as the project's Rust code does */
static double dot_error(const double *row, const double *x, const double *xr) {
    double s = 0.0;
    for (int i = 0; i < N; i++) s += row[i] * (x[i] - xr[i]);
    return s;
}

typedef struct {
    double u, omega, sigma_hat, d_hat, z_hat, z_hat_rate;
} Evaluation;

static Evaluation evaluate(const Persist *p) {
    const double *x = &p->v[OFF_X], *xr = &p->v[OFF_X_REF];
    Evaluation e;
    double z = dot_error(p->c, x, xr);
    e.z_hat = p->started ? p->z_hat : z;
    double err = z - e.z_hat;
    double v = sgn(p->cb) * p->rho * err / (fabs(err) + p->epsilon);
    e.d_hat = p->beta * err / p->cb + v;
    e.sigma_hat = dot_error(p->surface, x, xr) + p->cb * (p->u + e.d_hat);
    e.omega = (-dot_error(p->surface_rate, x, xr) - p->surface_rate_u * p->u -
               p->gamma * e.sigma_hat - p->delta * sgn(e.sigma_hat)) /
              p->cb;
    e.z_hat_rate = dot_error(p->ca, x, xr) + p->beta * err + p->cb * (p->u + v);
    e.u = p->u;
    return e;
}

/* One sample of ts seconds; refused (nothing changes) if a signal is not finite. */
static int take_sample(Persist *p, double ts, char *why, size_t n) {
    Evaluation e = evaluate(p);
    double next_z_hat = e.z_hat + ts * e.z_hat_rate;
    double next_u = p->u + ts * e.omega;
    if (!(isfinite(e.omega) && isfinite(e.sigma_hat) && isfinite(e.d_hat) &&
          isfinite(next_z_hat) && isfinite(next_u))) {
        snprintf(why, n, "sample %lld at t = %.17g: omega = %g, sigma_hat = %g, d_hat = %g "
                 "are not all finite: the controller left its valid range",
                 (long long)p->k, p->t0 + (double)p->k * p->ts, e.omega, e.sigma_hat, e.d_hat);
        return 0;
    }
    p->u = next_u < p->u_min ? p->u_min : next_u > p->u_max ? p->u_max : next_u;
    p->z_hat = next_z_hat;
    p->started = true;
    p->held[0] = e.u;
    p->held[1] = e.omega;
    p->held[2] = e.sigma_hat;
    p->held[3] = e.d_hat;
    return 1;
}

/* The outputs as a Get sees them now (docs/sample-clock.md of the project): u0 and zeros in
 * Initialization Mode; at a sample instant (or with the clock active) those of that sample for
 * the inputs as set now; between samples those of the last sample. */
static void refresh_outputs(Persist *p) {
    double *o = &p->v[OFF_U];
    if (p->state == S_INITIALIZATION || !p->configured) {
        o[0] = p->v[OFF_U0] + 0.0;
        o[1] = o[2] = o[3] = 0.0;
        return;
    }
#ifdef VARIANT_CLOCKED
    bool live = p->clock_active;
#else
    bool live = p->due;
#endif
    if (live) {
        Evaluation e = evaluate(p);
        o[0] = e.u + 0.0;
        o[1] = e.omega + 0.0;
        o[2] = e.sigma_hat + 0.0;
        o[3] = e.d_hat + 0.0;
    } else {
        for (int i = 0; i < 4; i++) o[i] = p->held[i] + 0.0;
    }
}

/* The design checks this rig makes at fmi3ExitInitializationMode (the project's FMU makes
 * more: zeros of (A, B, C), controllability, overflow of the law's rows). */
static int configure(Persist *p, char *why, size_t n) {
    const double *A = &p->v[OFF_A], *B = &p->v[OFF_B], *C = &p->v[OFF_C];
    double lambda = p->v[OFF_LAMBDA];
    double law = p->v[OFF_LAW];
    if (law != 1.0) {
        snprintf(why, n, "law = %g: this test rig implements only fsmc = 1", law);
        return 0;
    }
    const char *gain_names[] = {"lambda", "gamma", "delta", "beta", "rho", "epsilon"};
    for (int i = 0; i < 6; i++) {
        double g = p->v[OFF_LAMBDA + i];
        if (!(g > 0.0)) {
            snprintf(why, n, "%s = %g must be positive", gain_names[i], g);
            return 0;
        }
    }
    double cb = 0.0, scale = 0.0;
    for (int i = 0; i < N; i++) {
        cb += C[i] * B[i];
        scale += fabs(C[i] * B[i]);
    }
    if (!(fabs(cb) > 1e-10 * scale)) {
        snprintf(why, n, "C*B = %g: the surface needs relative degree one (C*B != 0)", cb);
        return 0;
    }
    for (int j = 0; j < N; j++) {
        double s = 0.0;
        for (int i = 0; i < N; i++) s += C[i] * A[i * N + j];
        p->ca[j] = s;
        p->c[j] = C[j];
    }
    for (int j = 0; j < N; j++) {
        double s = 0.0;
        for (int i = 0; i < N; i++) s += p->ca[i] * A[i * N + j];
        p->surface[j] = p->ca[j] + C[j] * lambda;
        p->surface_rate[j] = s + p->ca[j] * lambda;
    }
    double cab = 0.0;
    for (int i = 0; i < N; i++) cab += p->ca[i] * B[i];
    p->cb = cb;
    p->surface_rate_u = cab + lambda * cb;
    p->gamma = p->v[OFF_GAMMA];
    p->delta = p->v[OFF_DELTA];
    p->beta = p->v[OFF_BETA];
    p->rho = p->v[OFF_RHO];
    p->epsilon = p->v[OFF_EPSILON];
    p->u_min = p->v[OFF_U_MIN];
    p->u_max = p->v[OFF_U_MAX];
    if (!(p->u_min < p->u_max) || p->v[OFF_U0] < p->u_min || p->v[OFF_U0] > p->u_max) {
        snprintf(why, n, "u_min = %g, u0 = %g, u_max = %g: need u_min <= u0 <= u_max, u_min < u_max",
                 p->u_min, p->v[OFF_U0], p->u_max);
        return 0;
    }
#ifdef VARIANT_CLOCKED
    p->ts = CLOCK_INTERVAL;
#else
    p->ts = p->v[OFF_SAMPLE_PERIOD];
    if (!(p->ts >= 0.0 && isfinite(p->ts))) {
        snprintf(why, n, "sample_period = %g must be 0 or a positive number of seconds", p->ts);
        return 0;
    }
#endif
    double a = p->beta + fabs(cb) * p->rho / p->epsilon;
    if (p->ts > 0 && p->ts * a >= 2.0) {
        snprintf(why, n, "Ts*a = %g >= 2 (Ts = %g s, a = beta + |CB|*rho/epsilon = %g rad/s): "
                 "the sampled estimator diverges", p->ts * a, p->ts, a);
        return 0;
    }
    p->u = p->v[OFF_U0];
    p->z_hat = 0.0;
    p->started = false;
    p->k = 0;
    p->due = true;
    p->clock_active = false;
    p->held[0] = p->u;
    p->held[1] = p->held[2] = p->held[3] = 0.0;
    p->configured = true;
    return 1;
}

/* The resolution of a time x (its unit in the last place) and the tolerance of the project's
 * FMUs for comparing communication points: 1e-6*h + 4 ulp(|t| + |h|). */
static double tolerance(double t, double h) {
    double x = fabs(t) + fabs(h);
    int e;
    frexp(x, &e);
    return 1e-6 * h + 4.0 * ldexp(1.0, e - 53);
}

/* ------------------------------------------------------------------ variables */

static const VarInfo *find_var(uint32_t vr) {
    for (int i = 0; i < NVARS; i++)
        if (VARS[i].vr == vr) return &VARS[i];
    return NULL;
}

static bool settable(const Persist *p, const VarInfo *v) {
    switch (v->causality) {
    case C_PARAMETER: return p->state & (S_INSTANTIATED | S_INITIALIZATION);
    case C_INPUT:
        if (p->state & (S_INSTANTIATED | S_INITIALIZATION | S_EVENT)) return true;
        return (p->state & S_STEP) && !v->clocked;
    default: return false;
    }
}

#define GET_MASK (S_INSTANTIATED | S_INITIALIZATION | S_EVENT | S_STEP | S_TERMINATED)
#define SET_MASK (S_INSTANTIATED | S_INITIALIZATION | S_EVENT | S_STEP)

/* Checks a Get/Set request of kind `kind` and returns the number of values it needs, or -1
 * with the reason in why. */
static long check_request(Instance *S, Kind kind, const fmi3ValueReference vrs[], size_t nvr,
                          const void *values, size_t nValues, bool set, char *why, size_t n) {
    if (nvr > 0 && !vrs) {
        snprintf(why, n, "valueReferences is NULL but nValueReferences = %zu", nvr);
        return -1;
    }
    if (nValues > 0 && !values) {
        snprintf(why, n, "values is NULL but nValues = %zu", nValues);
        return -1;
    }
    size_t total = 0;
    for (size_t i = 0; i < nvr; i++) {
        const VarInfo *v = find_var(vrs[i]);
        if (!v) {
            snprintf(why, n, "unknown value reference %u (this FMU has value references 0..%d)",
                     vrs[i], NVARS - 1);
            return -1;
        }
        if (v->kind != kind) {
            const char *use = v->kind == K_F64 ? "fmi3Get/SetFloat64"
                              : v->kind == K_ENUM ? "fmi3Get/SetInt64 (an Enumeration)"
                                                  : "fmi3Get/SetClock";
            snprintf(why, n, "%s (vr %u) is accessed with %s", v->name, v->vr, use);
            return -1;
        }
        if (set && !settable(&S->p, v)) {
            snprintf(why, n, "%s (vr %u) cannot be set in state %s%s", v->name, v->vr,
                     state_name(S->p.state),
                     v->clocked && (S->p.state & S_STEP) ? " (a clocked input: set it in Event Mode)" : "");
            return -1;
        }
        if (!set && (S->p.state & S_INSTANTIATED) && v->causality == C_OUTPUT) {
            snprintf(why, n, "%s (vr %u) has no value before Initialization Mode (initial = calculated)",
                     v->name, v->vr);
            return -1;
        }
        total += (size_t)v->count;
    }
    if (total != nValues) {
        snprintf(why, n, "nValues = %zu, but the %zu value references have %zu values "
                 "(nValues counts values: an array counts all its elements, row-major)",
                 nValues, nvr, total);
        return -1;
    }
    return (long)total;
}

/* ------------------------------------------------------------------ common functions */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    GET_INSTANCE("fmi3SetDebugLogging", S_ANY);
    static const char *known[] = {"logEvents", "logStatusWarning", "logStatusError"};
    if (nCategories > 0 && !categories) {
        fmi3Status st = fail(S, "fmi3SetDebugLogging", "categories is NULL but nCategories = %zu", nCategories);
        trace(S, "fmi3SetDebugLogging", st, "NULL categories");
        return st;
    }
    for (size_t i = 0; i < nCategories; i++) {
        int ok = 0;
        for (int j = 0; j < 3; j++) ok |= categories[i] && strcmp(categories[i], known[j]) == 0;
        if (!ok) {
            fmi3Status st = fail(S, "fmi3SetDebugLogging",
                                 "unknown log category \"%s\" (declared: logEvents, logStatusWarning, logStatusError)",
                                 categories[i] ? categories[i] : "(NULL)");
            trace(S, "fmi3SetDebugLogging", st, "unknown category");
            return st;
        }
    }
    S->logging_on = loggingOn;
    trace(S, "fmi3SetDebugLogging", fmi3OK, "loggingOn=%d, nCategories=%zu", loggingOn, nCategories);
    return fmi3OK;
}

static void reset_persist(Persist *p) {
    memset(p, 0, sizeof *p);
    p->state = S_INSTANTIATED;
    memcpy(p->v, START, sizeof START);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    Instance tmp = {0};
    tmp.logger = logMessage;
    tmp.env = instanceEnvironment;
    tmp.name = (char *)(instanceName ? instanceName : "?");
    const char *why = NULL;
    if (!instanceName || !*instanceName) why = "instanceName is NULL or empty";
    else if (!instantiationToken) why = "instantiationToken is NULL";
    else if (strcmp(instantiationToken, INSTANTIATION_TOKEN) != 0)
        why = "instantiationToken does not match this binary (" INSTANTIATION_TOKEN "): "
              "modelDescription.xml and binary belong to different FMUs";
    else if (nRequiredIntermediateVariables > 0)
        why = "requiredIntermediateVariables given, but providesIntermediateUpdate = false";
#ifdef VARIANT_CLOCKED
    else if (!eventModeUsed)
        why = "this FMU has a clock: eventModeUsed must be true (FMI 3.0, fmi3InstantiateCoSimulation)";
#else
    else if (eventModeUsed)
        why = "eventModeUsed = true, but hasEventMode = false";
#endif
    if (why) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", why);
        trace(&tmp, "fmi3InstantiateCoSimulation", fmi3Error, "%s", why);
        return NULL;
    }
    Instance *S = calloc(1, sizeof *S);
    if (!S) return NULL;
    S->magic = INSTANCE_MAGIC;
    S->name = strdup(instanceName);
    S->env = instanceEnvironment;
    S->logger = logMessage;
    S->logging_on = loggingOn;
    S->event_mode_used = eventModeUsed;
    reset_persist(&S->p);
    trace(S, "fmi3InstantiateCoSimulation", fmi3OK, "token ok, resourcePath=%s, eventModeUsed=%d",
          resourcePath ? resourcePath : "NULL", eventModeUsed);
    return S;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateModelExchange: this FMU is Co-Simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU is Co-Simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    Instance *S = instance_of(instance);
    if (!S) return; /* NULL is ignored (FMI 3.0, fmi3FreeInstance) */
    trace(S, "fmi3FreeInstance", fmi3OK, "");
    for (int i = 0; i < MAX_STATES; i++)
        if (S->states[i]) {
            S->states[i]->magic = 0;
            free(S->states[i]);
        }
    S->magic = 0;
    free(S->name);
    free(S);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance_, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    GET_INSTANCE("fmi3EnterInitializationMode", S_INSTANTIATED);
    const char *fn = "fmi3EnterInitializationMode";
    fmi3Status st = fmi3OK;
    if (!isfinite(startTime)) st = fail(S, fn, "startTime = %g is not finite", startTime);
    else if (stopTimeDefined && !(stopTime >= startTime))
        st = fail(S, fn, "stopTime = %g is before startTime = %g", stopTime, startTime);
    else if (toleranceDefined && !(tolerance_ > 0 && isfinite(tolerance_)))
        st = fail(S, fn, "tolerance = %g must be positive", tolerance_);
    else {
        S->p.t0 = S->p.time = startTime;
        S->p.stop_defined = stopTimeDefined;
        S->p.stop = stopTime;
        S->p.v[OFF_TIME] = startTime;
        S->p.state = S_INITIALIZATION;
        logmsg(S, fmi3OK, "logEvents", "Initialization Mode at t = %g", startTime);
    }
    trace(S, fn, st, "toleranceDefined=%d, tolerance=%g, startTime=%g, stopTimeDefined=%d, stopTime=%g",
          toleranceDefined, tolerance_, startTime, stopTimeDefined, stopTime);
    return st;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    GET_INSTANCE("fmi3ExitInitializationMode", S_INITIALIZATION);
    char why[600];
    fmi3Status st = fmi3OK;
    if (!configure(&S->p, why, sizeof why)) {
        st = fail(S, "fmi3ExitInitializationMode", "invalid parameters: %s", why);
    } else {
        /* Co-Simulation: Step Mode, or Event Mode when the importer uses it (FMI 3.0,
         * fmi3ExitInitializationMode). */
        S->p.state = S->event_mode_used ? S_EVENT : S_STEP;
        logmsg(S, fmi3OK, "logEvents", "sample period %g s, first sample at t = %g", S->p.ts, S->p.t0);
    }
    trace(S, "fmi3ExitInitializationMode", st, "");
    return st;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    GET_INSTANCE("fmi3EnterEventMode", S_STEP);
    fmi3Status st = fmi3OK;
    if (!S->event_mode_used)
        st = fail(S, "fmi3EnterEventMode", "the instance was created with eventModeUsed = false");
    else
        S->p.state = S_EVENT;
    trace(S, "fmi3EnterEventMode", st, "t=%.17g", S->p.time);
    return st;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    GET_INSTANCE("fmi3Terminate", S_EVENT | S_STEP);
    S->p.state = S_TERMINATED;
    logmsg(S, fmi3OK, "logEvents", "terminated at t = %g", S->p.time);
    trace(S, "fmi3Terminate", fmi3OK, "");
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    GET_INSTANCE("fmi3Reset", S_ANY);
    reset_persist(&S->p);
    trace(S, "fmi3Reset", fmi3OK, "");
    return fmi3OK;
}

/* ------------------------------------------------------------------ get / set */

static fmi3Status get_f64(Instance *S, const char *fn, const fmi3ValueReference vrs[], size_t nvr,
                          fmi3Float64 values[], size_t nValues) {
    char why[600];
    if (check_request(S, K_F64, vrs, nvr, values, nValues, false, why, sizeof why) < 0)
        return fail(S, fn, "%s", why);
    S->p.v[OFF_TIME] = S->p.time;
    refresh_outputs(&S->p);
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        const VarInfo *v = find_var(vrs[i]);
        memcpy(&values[k], &S->p.v[v->offset], (size_t)v->count * sizeof(double));
        k += (size_t)v->count;
    }
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    GET_INSTANCE("fmi3GetFloat64", GET_MASK);
    fmi3Status st = get_f64(S, "fmi3GetFloat64", valueReferences, nValueReferences, values, nValues);
    if (call_log()) {
        char buf[400] = "";
        size_t len = 0;
        for (size_t i = 0; i < nValueReferences && valueReferences && len < 300; i++)
            len += snprintf(buf + len, sizeof buf - len, "%s%u", i ? " " : "", valueReferences[i]);
        trace(S, "fmi3GetFloat64", st, "vr=[%s], nValues=%zu", buf, nValues);
    }
    return st;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    GET_INSTANCE("fmi3SetFloat64", SET_MASK);
    const char *fn = "fmi3SetFloat64";
    char why[600];
    fmi3Status st = fmi3OK;
    if (check_request(S, K_F64, valueReferences, nValueReferences, values, nValues, true, why,
                      sizeof why) < 0) {
        st = fail(S, fn, "%s", why);
    } else {
        for (size_t k = 0; k < nValues; k++)
            if (!isfinite(values[k])) {
                st = fail(S, fn, "value %zu is %g: values must be finite", k, values[k]);
                break;
            }
        if (st == fmi3OK) {
            size_t k = 0;
            for (size_t i = 0; i < nValueReferences; i++) {
                const VarInfo *v = find_var(valueReferences[i]);
                memcpy(&S->p.v[v->offset], &values[k], (size_t)v->count * sizeof(double));
                k += (size_t)v->count;
            }
        }
    }
    if (call_log()) {
        char buf[400] = "";
        size_t len = 0;
        for (size_t i = 0; i < nValueReferences && valueReferences && len < 300; i++)
            len += snprintf(buf + len, sizeof buf - len, "%s%u", i ? " " : "", valueReferences[i]);
        trace(S, fn, st, "vr=[%s], nValues=%zu", buf, nValues);
    }
    return st;
}

fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int64 values[], size_t nValues) {
    GET_INSTANCE("fmi3GetInt64", GET_MASK);
    char why[600];
    fmi3Status st = fmi3OK;
    if (check_request(S, K_ENUM, valueReferences, nValueReferences, values, nValues, false, why,
                      sizeof why) < 0)
        st = fail(S, "fmi3GetInt64", "%s", why);
    else
        for (size_t i = 0; i < nValueReferences; i++)
            values[i] = (fmi3Int64)S->p.v[find_var(valueReferences[i])->offset];
    trace(S, "fmi3GetInt64", st, "nvr=%zu, nValues=%zu", nValueReferences, nValues);
    return st;
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int64 values[], size_t nValues) {
    GET_INSTANCE("fmi3SetInt64", SET_MASK);
    char why[600];
    fmi3Status st = fmi3OK;
    if (check_request(S, K_ENUM, valueReferences, nValueReferences, values, nValues, true, why,
                      sizeof why) < 0) {
        st = fail(S, "fmi3SetInt64", "%s", why);
    } else {
        for (size_t i = 0; i < nValues; i++)
            if (values[i] < 1 || values[i] > 4) {
                st = fail(S, "fmi3SetInt64", "law = %lld is not an item of Law (fsmc = 1, smc = 2, "
                          "boundary_layer = 3, super_twisting = 4)", (long long)values[i]);
                break;
            }
        if (st == fmi3OK)
            for (size_t i = 0; i < nValueReferences; i++)
                S->p.v[find_var(valueReferences[i])->offset] = (double)values[i];
    }
    trace(S, "fmi3SetInt64", st, "nvr=%zu, nValues=%zu", nValueReferences, nValues);
    return st;
}

/* Types this FMU has no variables of: an empty request succeeds, any value reference is wrong. */
#define NO_VARIABLES(fn, mask, T)                                                          \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference valueReferences[],        \
                  size_t nValueReferences, T values[], size_t nValues) {                    \
        GET_INSTANCE(#fn, mask);                                                           \
        (void)values;                                                                      \
        fmi3Status st = fmi3OK;                                                            \
        if (nValueReferences > 0 || nValues > 0) {                                         \
            const VarInfo *v = valueReferences ? find_var(valueReferences[0]) : NULL;      \
            if (v)                                                                         \
                st = fail(S, #fn, "%s (vr %u) is not of this type (this FMU has Float64, " \
                          "Enumeration (Int64) and Clock variables)", v->name, v->vr);     \
            else                                                                           \
                st = fail(S, #fn, "unknown value reference %u: this FMU has no variables " \
                          "of this type", valueReferences ? valueReferences[0] : 0u);      \
        }                                                                                  \
        trace(S, #fn, st, "nvr=%zu", nValueReferences);                                    \
        return st;                                                                         \
    }

NO_VARIABLES(fmi3GetFloat32, GET_MASK, fmi3Float32)
NO_VARIABLES(fmi3GetInt8, GET_MASK, fmi3Int8)
NO_VARIABLES(fmi3GetUInt8, GET_MASK, fmi3UInt8)
NO_VARIABLES(fmi3GetInt16, GET_MASK, fmi3Int16)
NO_VARIABLES(fmi3GetUInt16, GET_MASK, fmi3UInt16)
NO_VARIABLES(fmi3GetInt32, GET_MASK, fmi3Int32)
NO_VARIABLES(fmi3GetUInt32, GET_MASK, fmi3UInt32)
NO_VARIABLES(fmi3GetUInt64, GET_MASK, fmi3UInt64)
NO_VARIABLES(fmi3GetBoolean, GET_MASK, fmi3Boolean)
NO_VARIABLES(fmi3GetString, GET_MASK, fmi3String)
NO_VARIABLES(fmi3SetFloat32, SET_MASK, const fmi3Float32)
NO_VARIABLES(fmi3SetInt8, SET_MASK, const fmi3Int8)
NO_VARIABLES(fmi3SetUInt8, SET_MASK, const fmi3UInt8)
NO_VARIABLES(fmi3SetInt16, SET_MASK, const fmi3Int16)
NO_VARIABLES(fmi3SetUInt16, SET_MASK, const fmi3UInt16)
NO_VARIABLES(fmi3SetInt32, SET_MASK, const fmi3Int32)
NO_VARIABLES(fmi3SetUInt32, SET_MASK, const fmi3UInt32)
NO_VARIABLES(fmi3SetUInt64, SET_MASK, const fmi3UInt64)
NO_VARIABLES(fmi3SetBoolean, SET_MASK, const fmi3Boolean)
NO_VARIABLES(fmi3SetString, SET_MASK, const fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) {
    GET_INSTANCE("fmi3GetBinary", GET_MASK);
    (void)valueReferences; (void)valueSizes; (void)values;
    fmi3Status st = nValueReferences || nValues
                        ? fail(S, "fmi3GetBinary", "this FMU has no Binary variables")
                        : fmi3OK;
    trace(S, "fmi3GetBinary", st, "nvr=%zu", nValueReferences);
    return st;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    GET_INSTANCE("fmi3SetBinary", SET_MASK);
    (void)valueReferences; (void)valueSizes; (void)values;
    fmi3Status st = nValueReferences || nValues
                        ? fail(S, "fmi3SetBinary", "this FMU has no Binary variables")
                        : fmi3OK;
    trace(S, "fmi3SetBinary", st, "nvr=%zu", nValueReferences);
    return st;
}

/* ------------------------------------------------------------------ clocks */

static int check_clock_vrs(Instance *S, const char *fn, const fmi3ValueReference vrs[], size_t n,
                           const void *out) {
    if (n > 0 && (!vrs || !out)) {
        fail(S, fn, "valueReferences or the result array is NULL");
        return 0;
    }
    for (size_t i = 0; i < n; i++) {
        const VarInfo *v = find_var(vrs[i]);
        if (!v || v->kind != K_CLOCK) {
            fail(S, fn, "value reference %u is not a Clock%s", vrs[i],
#ifdef VARIANT_CLOCKED
                 ""
#else
                 " (this FMU has no clocks)"
#endif
            );
            return 0;
        }
    }
    return 1;
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    GET_INSTANCE("fmi3GetClock", S_EVENT);
    fmi3Status st = fmi3Error;
    if (check_clock_vrs(S, "fmi3GetClock", valueReferences, nValueReferences, values)) {
        for (size_t i = 0; i < nValueReferences; i++) values[i] = S->p.clock_active;
        st = fmi3OK;
    }
    trace(S, "fmi3GetClock", st, "nvr=%zu", nValueReferences);
    return st;
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    GET_INSTANCE("fmi3SetClock", S_EVENT);
    const char *fn = "fmi3SetClock";
    fmi3Status st = fmi3Error;
    if (check_clock_vrs(S, fn, valueReferences, nValueReferences, values)) {
        st = fmi3OK;
        for (size_t i = 0; i < nValueReferences && st == fmi3OK; i++) {
            if (!values[i]) {
                S->p.clock_active = false;
                continue;
            }
            /* A time-based clock ticks only at its instants t0 + k*Ts. */
            double tick = S->p.t0 + (double)S->p.k * S->p.ts;
            double tol = tolerance(tick, S->p.ts);
            if (fabs(S->p.time - tick) > tol)
                st = fail(S, fn, "sample activated at t = %.17g, but its next tick is t = %.17g "
                          "(t0 + %lld*%g): a constant clock ticks only at its interval",
                          S->p.time, tick, (long long)S->p.k, S->p.ts);
            else
                S->p.clock_active = true;
        }
    }
    trace(S, fn, st, "nvr=%zu, active=%d, t=%.17g", nValueReferences,
          nValueReferences && values ? values[0] : -1, S->p.time);
    return st;
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    GET_INSTANCE("fmi3GetIntervalDecimal", S_INITIALIZATION | S_EVENT | S_STEP);
    fmi3Status st = fmi3Error;
    if (check_clock_vrs(S, "fmi3GetIntervalDecimal", valueReferences, nValueReferences, intervals) &&
        (nValueReferences == 0 || qualifiers)) {
        for (size_t i = 0; i < nValueReferences; i++) {
#ifdef VARIANT_CLOCKED
            intervals[i] = CLOCK_INTERVAL;
#endif
            qualifiers[i] = fmi3IntervalUnchanged;
        }
        st = fmi3OK;
    } else if (S->p.state != S_TERMINATED) {
        st = fail(S, "fmi3GetIntervalDecimal", "qualifiers is NULL");
    }
    trace(S, "fmi3GetIntervalDecimal", st, "nvr=%zu", nValueReferences);
    return st;
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    GET_INSTANCE("fmi3GetShiftDecimal", S_INITIALIZATION | S_EVENT | S_STEP);
    fmi3Status st = fmi3Error;
    if (check_clock_vrs(S, "fmi3GetShiftDecimal", valueReferences, nValueReferences, shifts)) {
        for (size_t i = 0; i < nValueReferences; i++) shifts[i] = 0.0;
        st = fmi3OK;
    }
    trace(S, "fmi3GetShiftDecimal", st, "nvr=%zu", nValueReferences);
    return st;
}

/* Capabilities this FMU does not have: fmi3Error with the reason (after the state check). */
#define UNSUPPORTED(fn, mask, why, ...)                                                    \
    fmi3Status fn(__VA_ARGS__) {                                                           \
        GET_INSTANCE(#fn, mask);                                                           \
        fmi3Status st = fail(S, #fn, "%s", why);                                           \
        trace(S, #fn, st, "unsupported");                                                  \
        return st;                                                                         \
    }

UNSUPPORTED(fmi3GetIntervalFraction, S_INITIALIZATION | S_EVENT | S_STEP,
            "supportsFraction = false: use fmi3GetIntervalDecimal",
            fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3UInt64 c[],
            fmi3UInt64 r[], fmi3IntervalQualifier q[])
UNSUPPORTED(fmi3GetShiftFraction, S_INITIALIZATION | S_EVENT | S_STEP,
            "supportsFraction = false: use fmi3GetShiftDecimal",
            fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3UInt64 c[],
            fmi3UInt64 r[])
UNSUPPORTED(fmi3SetIntervalDecimal, S_INITIALIZATION | S_EVENT,
            "the clock's interval is constant (intervalVariability = \"constant\")",
            fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Float64 i[])
UNSUPPORTED(fmi3SetIntervalFraction, S_INITIALIZATION | S_EVENT,
            "the clock's interval is constant (intervalVariability = \"constant\")",
            fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 c[],
            const fmi3UInt64 r[])
UNSUPPORTED(fmi3SetShiftDecimal, S_INITIALIZATION,
            "the clock's shift is constant (0)",
            fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Float64 s[])
UNSUPPORTED(fmi3SetShiftFraction, S_INITIALIZATION,
            "the clock's shift is constant (0)",
            fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 c[],
            const fmi3UInt64 r[])
UNSUPPORTED(fmi3EvaluateDiscreteStates, S_EVENT,
            "providesEvaluateDiscreteStates = false", fmi3Instance instance)

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    GET_INSTANCE("fmi3UpdateDiscreteStates", S_EVENT);
    const char *fn = "fmi3UpdateDiscreteStates";
    fmi3Status st = fmi3OK;
    if (!discreteStatesNeedUpdate || !terminateSimulation || !nominalsOfContinuousStatesChanged ||
        !valuesOfContinuousStatesChanged || !nextEventTimeDefined || !nextEventTime) {
        st = fail(S, fn, "a result pointer is NULL");
    } else {
        *discreteStatesNeedUpdate = fmi3False;
        *terminateSimulation = fmi3False;
        *nominalsOfContinuousStatesChanged = fmi3False;
        *valuesOfContinuousStatesChanged = fmi3False;
        *nextEventTimeDefined = fmi3False; /* input clock: the importer knows the ticks */
        *nextEventTime = 0.0;
        if (S->p.clock_active) {
            char why[400];
            if (!take_sample(&S->p, S->p.ts, why, sizeof why)) {
                st = fail(S, fn, "%s", why);
            } else {
                S->p.k++;
                S->p.clock_active = false;
            }
        }
    }
    trace(S, fn, st, "t=%.17g, k=%lld", S->p.time, (long long)S->p.k);
    return st;
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    GET_INSTANCE("fmi3EnterStepMode", S_EVENT);
    fmi3Status st = fmi3OK;
    if (S->p.clock_active)
        st = fail(S, "fmi3EnterStepMode", "sample is active: call fmi3UpdateDiscreteStates first "
                  "(it takes the sample)");
    else
        S->p.state = S_STEP;
    trace(S, "fmi3EnterStepMode", st, "");
    return st;
}

/* ------------------------------------------------------------------ doStep */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    GET_INSTANCE("fmi3DoStep", S_STEP);
    (void)noSetFMUStatePriorToCurrentPoint;
    const char *fn = "fmi3DoStep";
    double t = currentCommunicationPoint, h = communicationStepSize;
    Persist *p = &S->p;
    fmi3Status st = fmi3OK;
    double tol = tolerance(t, h);
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime) {
        st = fail(S, fn, "a result pointer is NULL");
    } else if (!(isfinite(t) && isfinite(h) && h > 0)) {
        st = fail(S, fn, "currentCommunicationPoint = %g, communicationStepSize = %g: need a finite "
                  "point and a positive step", t, h);
    } else if (fabs(t - p->time) > tol) {
        st = fail(S, fn, "currentCommunicationPoint = %.17g, but the FMU is at t = %.17g "
                  "(tolerance %.3g)", t, p->time, tol);
    } else if (h <= 2 * tol) {
        st = fail(S, fn, "communicationStepSize = %g is below the resolution of t = %g", h, t);
    } else if (p->stop_defined && t + h > p->stop + tolerance(p->stop, h)) {
        st = fail(S, fn, "the step ends at %.17g, after stopTime = %.17g", t + h, p->stop);
    } else {
        double end = t + h;
#ifdef VARIANT_CLOCKED
        /* Input clock: the importer must stop at every tick and activate it in Event Mode. */
        double tick = p->t0 + (double)p->k * p->ts;
        double tau = fmax(tol, 0.01 * fmin(h, p->ts));
        if (tick < end - tau)
            st = fail(S, fn, "the step [%.17g, %.17g] passes the tick of sample at t = %.17g, "
                      "which was not activated: stop there, fmi3EnterEventMode, fmi3SetClock, "
                      "fmi3UpdateDiscreteStates", t, end, tick);
#else
        if (p->ts == 0.0) {
            /* sample_period = 0: every communication step is one sample of length h */
            char why[400];
            double a = p->beta + fabs(p->cb) * p->rho / p->epsilon;
            if (h * a >= 2.0)
                st = fail(S, fn, "with sample_period = 0 the step is the sample period: h*a = %g >= 2 "
                          "(the sampled estimator diverges)", h * a);
            else if (!take_sample(p, h, why, sizeof why))
                st = fail(S, fn, "%s", why);
            p->due = true;
        } else {
            double tau = fmax(tol, 0.01 * fmin(h, p->ts));
            double samples = floor((end - tau - (p->t0 + (double)p->k * p->ts)) / p->ts) + 1;
            if (samples > 1e7) {
                st = fail(S, fn, "the step of %g s spans %g samples (at most 1e7 per call)", h, samples);
            } else {
                Persist saved = *p; /* a refused sample refuses the whole step */
                char why[400];
                while (p->t0 + (double)p->k * p->ts < end - tau) {
                    if (!take_sample(p, p->ts, why, sizeof why)) {
                        *p = saved;
                        st = fail(S, fn, "%s", why);
                        break;
                    }
                    p->k++;
                }
                if (st == fmi3OK) p->due = fabs(p->t0 + (double)p->k * p->ts - end) <= tau;
            }
        }
#endif
        if (st == fmi3OK) {
            p->time = end;
            *eventHandlingNeeded = fmi3False;
            *terminateSimulation = fmi3False;
            *earlyReturn = fmi3False;
            *lastSuccessfulTime = end;
        }
    }
    trace(S, fn, st, "t=%.17g, h=%.17g", t, h);
    return st;
}

UNSUPPORTED(fmi3GetOutputDerivatives, S_STEP | S_TERMINATED, "maxOutputDerivativeOrder = 0",
            fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Int32 o[],
            fmi3Float64 v[], size_t nv)

/* ------------------------------------------------------------------ FMU state */

static int own_state(Instance *S, FmuState *s) {
    if (!s) return -1;
    for (int i = 0; i < MAX_STATES; i++)
        if (S->states[i] == s) return s->magic == STATE_MAGIC ? i : -1;
    return -1;
}

static fmi3Status store_state(Instance *S, const char *fn, fmi3FMUState *FMUState, const Persist *p) {
    if (*FMUState) {
        int i = own_state(S, (FmuState *)*FMUState);
        if (i < 0) return fail(S, fn, "FMUState %p was not created by this instance or was freed", *FMUState);
        S->states[i]->p = *p;
        return fmi3OK;
    }
    for (int i = 0; i < MAX_STATES; i++)
        if (!S->states[i]) {
            FmuState *s = calloc(1, sizeof *s);
            if (!s) return fail(S, fn, "out of memory");
            s->magic = STATE_MAGIC;
            s->p = *p;
            S->states[i] = s;
            *FMUState = s;
            return fmi3OK;
        }
    return fail(S, fn, "more than %d FMU states are alive: free some with fmi3FreeFMUState", MAX_STATES);
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    GET_INSTANCE("fmi3GetFMUState", S_ANY);
    fmi3Status st = FMUState ? store_state(S, "fmi3GetFMUState", FMUState, &S->p)
                             : fail(S, "fmi3GetFMUState", "FMUState is NULL");
    trace(S, "fmi3GetFMUState", st, "");
    return st;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    GET_INSTANCE("fmi3SetFMUState", S_ANY);
    int i = own_state(S, (FmuState *)FMUState);
    fmi3Status st = fmi3OK;
    if (i < 0) st = fail(S, "fmi3SetFMUState", "FMUState %p was not created by this instance or was freed", FMUState);
    else S->p = S->states[i]->p;
    trace(S, "fmi3SetFMUState", st, "t=%.17g", S->p.time);
    return st;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    GET_INSTANCE("fmi3FreeFMUState", S_ANY);
    fmi3Status st = fmi3OK;
    if (FMUState && *FMUState) { /* a NULL state is ignored */
        int i = own_state(S, (FmuState *)*FMUState);
        if (i < 0) st = fail(S, "fmi3FreeFMUState", "FMUState %p was not created by this instance or was freed", *FMUState);
        else {
            S->states[i]->magic = 0;
            free(S->states[i]);
            S->states[i] = NULL;
            *FMUState = NULL;
        }
    }
    trace(S, "fmi3FreeFMUState", st, "");
    return st;
}

/* Serialized form: "FSMC3ST1" | u64 FNV-1a of the instantiation token | Persist | u64 FNV-1a
 * of every byte before it. */
static uint64_t fnv1a(const void *data, size_t n, uint64_t h) {
    const unsigned char *b = data;
    for (size_t i = 0; i < n; i++) { h ^= b[i]; h *= 0x100000001b3ull; }
    return h;
}
#define FNV0 0xcbf29ce484222325ull
#define SER_SIZE (8 + 8 + sizeof(Persist) + 8)

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    GET_INSTANCE("fmi3SerializedFMUStateSize", S_ANY);
    fmi3Status st = fmi3OK;
    if (own_state(S, (FmuState *)FMUState) < 0) st = fail(S, "fmi3SerializedFMUStateSize", "unknown FMUState %p", FMUState);
    else if (!size) st = fail(S, "fmi3SerializedFMUStateSize", "size is NULL");
    else *size = SER_SIZE;
    trace(S, "fmi3SerializedFMUStateSize", st, "");
    return st;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    GET_INSTANCE("fmi3SerializeFMUState", S_ANY);
    int i = own_state(S, (FmuState *)FMUState);
    fmi3Status st = fmi3OK;
    if (i < 0) st = fail(S, "fmi3SerializeFMUState", "unknown FMUState %p", FMUState);
    else if (!serializedState || size < SER_SIZE)
        st = fail(S, "fmi3SerializeFMUState", "buffer of %zu bytes, %zu needed (fmi3SerializedFMUStateSize)",
                  size, (size_t)SER_SIZE);
    else {
        uint64_t token = fnv1a(INSTANTIATION_TOKEN, strlen(INSTANTIATION_TOKEN), FNV0);
        memcpy(serializedState, "FSMC3ST1", 8);
        memcpy(serializedState + 8, &token, 8);
        memcpy(serializedState + 16, &S->states[i]->p, sizeof(Persist));
        uint64_t sum = fnv1a(serializedState, 16 + sizeof(Persist), FNV0);
        memcpy(serializedState + 16 + sizeof(Persist), &sum, 8);
    }
    trace(S, "fmi3SerializeFMUState", st, "size=%zu", size);
    return st;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    GET_INSTANCE("fmi3DeserializeFMUState", S_ANY);
    const char *fn = "fmi3DeserializeFMUState";
    fmi3Status st = fmi3OK;
    Persist p;
    uint64_t token = fnv1a(INSTANTIATION_TOKEN, strlen(INSTANTIATION_TOKEN), FNV0), t, sum;
    if (!serializedState || !FMUState) st = fail(S, fn, "serializedState or FMUState is NULL");
    else if (size != SER_SIZE) st = fail(S, fn, "%zu bytes, a serialized state of this FMU has %zu", size, (size_t)SER_SIZE);
    else if (memcmp(serializedState, "FSMC3ST1", 8) != 0) st = fail(S, fn, "not a serialized state of this FMU (magic)");
    else if (memcpy(&t, serializedState + 8, 8), t != token) st = fail(S, fn, "the state belongs to another FMU (instantiation token)");
    else if (memcpy(&sum, serializedState + 16 + sizeof(Persist), 8), sum != fnv1a(serializedState, 16 + sizeof(Persist), FNV0))
        st = fail(S, fn, "checksum mismatch: the buffer is corrupted");
    else {
        memcpy(&p, serializedState + 16, sizeof p);
        int valid_state = 0;
        for (int b = 0; b < 8; b++) valid_state |= p.state == (1 << b);
        int finite = 1;
        for (int k = 0; k < NSLOTS; k++) finite &= isfinite(p.v[k]);
        if (!valid_state || !finite || !isfinite(p.u) || !isfinite(p.z_hat) || p.k < 0)
            st = fail(S, fn, "the state's contents are not a state this FMU can be in");
        else
            st = store_state(S, fn, FMUState, &p);
    }
    trace(S, fn, st, "size=%zu", size);
    return st;
}

/* ------------------------------------------------------------------ everything else */

UNSUPPORTED(fmi3GetNumberOfVariableDependencies, S_ANY,
            "providesPerElementDependencies = false: the dependencies are in <ModelStructure>",
            fmi3Instance instance, fmi3ValueReference vr, size_t *n)
UNSUPPORTED(fmi3GetVariableDependencies, S_ANY,
            "providesPerElementDependencies = false: the dependencies are in <ModelStructure>",
            fmi3Instance instance, fmi3ValueReference dependent, size_t e1[], fmi3ValueReference iv[],
            size_t e2[], fmi3DependencyKind k[], size_t n)
UNSUPPORTED(fmi3GetDirectionalDerivative, S_INITIALIZATION | S_EVENT | S_STEP | S_TERMINATED,
            "providesDirectionalDerivatives = false",
            fmi3Instance instance, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[],
            size_t nk, const fmi3Float64 s[], size_t ns, fmi3Float64 r[], size_t nr)
UNSUPPORTED(fmi3GetAdjointDerivative, S_INITIALIZATION | S_EVENT | S_STEP | S_TERMINATED,
            "providesAdjointDerivatives = false",
            fmi3Instance instance, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[],
            size_t nk, const fmi3Float64 s[], size_t ns, fmi3Float64 r[], size_t nr)
UNSUPPORTED(fmi3EnterConfigurationMode, S_INSTANTIATED | S_EVENT | S_STEP,
            "this FMU has no structural parameters", fmi3Instance instance)
UNSUPPORTED(fmi3ExitConfigurationMode, S_CONFIGURATION | S_RECONFIGURATION,
            "this FMU has no structural parameters", fmi3Instance instance)
/* Model Exchange and Scheduled Execution functions: never allowed in a Co-Simulation instance
 * (the mask is 0, so the state check refuses them with the state's name). */
#define ME_ONLY(fn, ...) UNSUPPORTED(fn, 0, "a Model Exchange function", __VA_ARGS__)
ME_ONLY(fmi3EnterContinuousTimeMode, fmi3Instance instance)
ME_ONLY(fmi3CompletedIntegratorStep, fmi3Instance instance, fmi3Boolean a, fmi3Boolean *b, fmi3Boolean *c)
ME_ONLY(fmi3SetTime, fmi3Instance instance, fmi3Float64 t)
ME_ONLY(fmi3SetContinuousStates, fmi3Instance instance, const fmi3Float64 x[], size_t n)
ME_ONLY(fmi3GetContinuousStateDerivatives, fmi3Instance instance, fmi3Float64 d[], size_t n)
ME_ONLY(fmi3GetEventIndicators, fmi3Instance instance, fmi3Float64 e[], size_t n)
ME_ONLY(fmi3GetContinuousStates, fmi3Instance instance, fmi3Float64 x[], size_t n)
ME_ONLY(fmi3GetNominalsOfContinuousStates, fmi3Instance instance, fmi3Float64 x[], size_t n)
ME_ONLY(fmi3GetNumberOfEventIndicators, fmi3Instance instance, size_t *n)
ME_ONLY(fmi3GetNumberOfContinuousStates, fmi3Instance instance, size_t *n)
UNSUPPORTED(fmi3ActivateModelPartition, 0, "a Scheduled Execution function",
            fmi3Instance instance, fmi3ValueReference clockReference, fmi3Float64 activationTime)
