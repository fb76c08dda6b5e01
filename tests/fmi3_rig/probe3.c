/* A small FMI 3.0 Co-Simulation FMU for the master's tests (tests/master_fmi3.rs): it checks
 * the calls it gets and can be told to answer fmi3DoStep in every way the master must refuse.
 *
 * Variables (probe3.xml beside it): y (vr 1, output) = time; mode (vr 2, parameter): from
 * t >= 0.5 on, fmi3DoStep 1 sets eventHandlingNeeded, 2 terminateSimulation, 3 earlyReturn,
 * 4 reports lastSuccessfulTime = t instead of t + h, 5 returns fmi3Error with a log message;
 * x (vr 3, input, 3 values, start 1 2 3) and echo (vr 4, output, 3 values): echo is the x last
 * set; z (vr 5, input, 2 values, no start). fmi3Get/SetFloat64 refuse an nValues other than the
 * sum of the sizes of the value references, and an unknown value reference, with fmi3Error. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
    double time, mode, x[3], echo[3], z[2];
} Probe;

static size_t size_of(fmi3ValueReference vr) {
    switch (vr) {
    case 1: case 2: return 1;
    case 3: case 4: return 3;
    case 5: return 2;
    default: return 0;
    }
}

static double *slot(Probe *p, fmi3ValueReference vr) {
    switch (vr) {
    case 1: return &p->time;
    case 2: return &p->mode;
    case 3: return p->x;
    case 4: return p->echo;
    case 5: return p->z;
    default: return NULL;
    }
}

static fmi3Status fail(Probe *p, const char *message) {
    if (p->log) p->log(p->environment, fmi3Error, "logStatusError", message);
    return fmi3Error;
}

/* Checks the value references and that nValues is the sum of their sizes. */
static fmi3Status check(Probe *p, const fmi3ValueReference vrs[], size_t n, size_t nValues) {
    size_t total = 0;
    char text[160];
    for (size_t i = 0; i < n; i++) {
        if (size_of(vrs[i]) == 0) {
            snprintf(text, sizeof text, "unknown value reference %u", vrs[i]);
            return fail(p, text);
        }
        total += size_of(vrs[i]);
    }
    if (total != nValues) {
        snprintf(text, sizeof text, "nValues = %zu, but the value references have %zu values", nValues, total);
        return fail(p, text);
    }
    return fmi3OK;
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
    (void)instanceName; (void)visible; (void)loggingOn; (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    size_t length = resourcePath ? strlen(resourcePath) : 0;
    if (!instantiationToken || strcmp(instantiationToken, "{probe3}") != 0 || eventModeUsed ||
        earlyReturnAllowed || nRequiredIntermediateVariables != 0 || length == 0 ||
        resourcePath[length - 1] != '/') {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "bad instantiation");
        return NULL;
    }
    Probe *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    p->environment = instanceEnvironment;
    p->log = logMessage;
    p->x[0] = 1; p->x[1] = 2; p->x[2] = 3;
    return p;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    ((Probe *)instance)->time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) { (void)instance; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance instance) { (void)instance; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vrs[], size_t n,
                          fmi3Float64 values[], size_t nValues) {
    Probe *p = instance;
    if (check(p, vrs, n, nValues) != fmi3OK) return fmi3Error;
    for (size_t i = 0, at = 0; i < n; at += size_of(vrs[i]), i++)
        memcpy(values + at, slot(p, vrs[i]), size_of(vrs[i]) * sizeof(double));
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vrs[], size_t n,
                          const fmi3Float64 values[], size_t nValues) {
    Probe *p = instance;
    if (check(p, vrs, n, nValues) != fmi3OK) return fmi3Error;
    for (size_t i = 0, at = 0; i < n; at += size_of(vrs[i]), i++) {
        if (vrs[i] == 1 || vrs[i] == 4) return fail(p, "an output cannot be set");
        memcpy(slot(p, vrs[i]), values + at, size_of(vrs[i]) * sizeof(double));
        if (vrs[i] == 3) memcpy(p->echo, p->x, sizeof p->x);
    }
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    Probe *p = instance;
    int mode = t >= 0.5 ? (int)p->mode : 0;
    if (mode == 5) return fail(p, "told to fail");
    *eventHandlingNeeded = mode == 1;
    *terminateSimulation = mode == 2;
    *earlyReturn = mode == 3;
    p->time = t + h;
    *lastSuccessfulTime = mode == 4 ? t : t + h;
    return fmi3OK;
}
