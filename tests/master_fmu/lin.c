/* A tiny FMI 2.0 Co-Simulation model for the master's tests: x+ = a*x + b*u, y = x, with
 * parameters that make it misbehave on purpose (fail, log a lot, hand out NaN, warn, hang,
 * exit the process, fail at fmi2Terminate). Its modelDescription.xml is written by the tests
 * (model_xml in crates/master/src/tests.rs and tests/master_cli.rs). */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
typedef void* fmi2Component;
typedef void* fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef const char* fmi2String;
typedef int fmi2Status;
typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void* (*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void*);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

enum {
    VR_U, VR_Y, VR_A, VR_B, VR_X0, VR_TIME, VR_FAIL_AT, VR_LIVE,
    VR_LOG_BYTES,      /* log a message of this many bytes at every step (fmi2OK) */
    VR_NAN_AT,         /* y is NaN from this time on */
    VR_WARN_EVERY,     /* fmi2DoStep returns fmi2Warning every this many steps (0: never) */
    VR_FAIL_TERMINATE, /* fmi2Terminate returns fmi2Error if nonzero */
    VR_HANG_AT,        /* fmi2DoStep never returns from this time on */
    VR_EXIT_AT,        /* fmi2DoStep calls exit(3) from this time on */
    VR_SLEEP_MS,       /* fmi2DoStep sleeps this long (a slow model) */
    VR_STEP,           /* output: the last communication step size */
    NVR
};
/* Global on purpose: shows whether two loads of an FMU share one copy of the library. */
static int live_instances = 0;
typedef struct {
    fmi2CallbackFunctions cb;
    char name[64];
    double v[NVR];
    double x, time, stop, last_step;
    int steps, stop_defined;
    char* message;
} Inst;

#define LOG(c, status, category, msg) \
    do { if ((c)->cb.logger) (c)->cb.logger((c)->cb.componentEnvironment, (c)->name, status, category, msg); } while (0)

static void defaults(Inst* c) {
    memset(c->v, 0, sizeof c->v);
    c->v[VR_A] = 1; c->v[VR_FAIL_AT] = 1e300; c->v[VR_NAN_AT] = 1e300;
    c->v[VR_HANG_AT] = 1e300; c->v[VR_EXIT_AT] = 1e300;
    c->x = 0; c->time = 0; c->steps = 0; c->stop_defined = 0; c->last_step = 0;
}

static void sleep_ms(double ms) {
    struct timespec t = { (time_t)(ms / 1000), (long)(fmod(ms, 1000) * 1e6) };
    nanosleep(&t, NULL);
}

fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions* f, fmi2Boolean visible, fmi2Boolean logging) {
    if (type != 1 || strcmp(guid, "{lin-guid}") != 0 || strncmp(resources, "file:///", 8) != 0
        || visible != 0) {
        f->logger(f->componentEnvironment, name, 3, "logError", "refusing: bad type, GUID, resource URI or visible");
        return NULL;
    }
    Inst* c = f->allocateMemory(1, sizeof(Inst));
    if (!c) return NULL;
    c->cb = *f;
    strncpy(c->name, name, sizeof c->name - 1);
    defaults(c);
    c->message = NULL;
    (void)logging;
    live_instances++;
    return c;
}
void fmi2FreeInstance(fmi2Component c) {
    Inst* i = c;
    live_instances--;
    if (i->message) i->cb.freeMemory(i->message);
    i->cb.freeMemory(i);
}
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, double tol, double start,
                               fmi2Boolean stopDef, double stop) {
    Inst* i = c; (void)tol;
    if (tolDef) { LOG(i, 3, "logError", "expected no tolerance"); return 3; }
    if (stopDef && !(stop >= start)) { LOG(i, 3, "logError", "stop time before start time"); return 3; }
    i->time = start;
    i->stop_defined = stopDef;
    i->stop = stop;
    return 0;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { Inst* i = c; i->x = i->v[VR_X0]; return 0; }
fmi2Status fmi2Terminate(fmi2Component c) {
    Inst* i = c;
    if (i->v[VR_FAIL_TERMINATE] != 0) { LOG(i, 3, "logError", "terminate fails as asked"); return 3; }
    LOG(i, 0, "logAll", "terminated");
    return 0;
}
fmi2Status fmi2Reset(fmi2Component c) { defaults((Inst*)c); return 0; }
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference* vr, size_t n, const double* v) {
    Inst* i = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= NVR || vr[k] == VR_Y || vr[k] == VR_TIME || vr[k] == VR_LIVE || vr[k] == VR_STEP) { LOG(i, 3, "logError", "cannot set this vr"); return 3; }
        i->v[vr[k]] = v[k];
    }
    return 0;
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference* vr, size_t n, double* v) {
    Inst* i = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= NVR) { LOG(i, 3, "logError", "bad vr"); return 3; }
        v[k] = vr[k] == VR_Y ? (i->time >= i->v[VR_NAN_AT] ? NAN : i->x)
             : vr[k] == VR_TIME ? i->time
             : vr[k] == VR_LIVE ? (double)live_instances
             : vr[k] == VR_STEP ? i->last_step : i->v[vr[k]];
    }
    return 0;
}
/* The Boolean output `flag` (value reference 0): whether x > 0. */
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference* vr, size_t n, fmi2Boolean* v) {
    Inst* i = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != 0) { LOG(i, 3, "logError", "bad Boolean vr"); return 3; }
        v[k] = i->x > 0;
    }
    return 0;
}
#ifndef OMIT_DO_STEP
fmi2Status fmi2DoStep(fmi2Component c, double t, double h, fmi2Boolean noSetPrior) {
    Inst* i = c;
    if (!noSetPrior) { LOG(i, 3, "logError", "expected noSetFMUStatePriorToCurrentPoint"); return 3; }
    if (fabs(t - i->time) > 1e-9) { LOG(i, 3, "logError", "communication point mismatch"); return 3; }
    if (i->stop_defined && t + h > i->stop + 1e-9 * (1 + fabs(i->stop))) {
        LOG(i, 3, "logError", "step past the stop time"); return 3;
    }
    if (t >= i->v[VR_FAIL_AT]) { LOG(i, 3, "logError", "failing as asked"); return 3; }
    if (t >= i->v[VR_EXIT_AT]) exit(3);
    while (t >= i->v[VR_HANG_AT]) sleep_ms(100);
    if (i->v[VR_SLEEP_MS] > 0) sleep_ms(i->v[VR_SLEEP_MS]);
    size_t bytes = (size_t)i->v[VR_LOG_BYTES];
    if (bytes > 0) {
        if (!i->message) {
            i->message = i->cb.allocateMemory(bytes + 1, 1);
            memset(i->message, 'm', bytes);
        }
        LOG(i, 0, "logAll", i->message);
    }
    i->x = i->v[VR_A] * i->x + i->v[VR_B] * i->v[VR_U];
    i->time = t + h;
    i->last_step = h;
    i->steps++;
    if (i->steps == 1) { LOG(i, 1, "logStatusWarning", "first step: 100%% fine"); return 1; }
    int every = (int)i->v[VR_WARN_EVERY];
    if (every > 0 && i->steps % every == 0) { LOG(i, 1, "logStatusWarning", "a warning as asked"); return 1; }
    return 0;
}
#endif
