/* A small FMI 3.0 Co-Simulation FMU with Int64 and Boolean variables, for the master's tests
 * (tests/master_fmi3.rs): two of it, each one's outputs feeding the other's inputs, show that
 * the master carries Int64 values exactly (beyond 2^53, where a double cannot) and passes
 * Booleans through fmi3Get/SetBoolean.
 *
 * Variables (counter3.xml beside it), k being the number of steps taken: n (vr 1, Int64
 * output) = n0 + k * stride; odd (vr 2, Boolean output) = k is odd; n0, stride (vr 3, 4, Int64
 * parameters, start 2^53 + 1 and 2); m (vr 5, Int64 input), flag (vr 6, Boolean input); m_seen,
 * flag_seen (vr 7, 8): m and flag as they were at the last fmi3DoStep; gap (vr 9, Int64) =
 * m_seen - (n0 + (k - 1) * stride) after the first step, 0 before: 0 whenever m was the other
 * instance's n of the point before, to the last unit. Calls of the wrong type, an unknown value
 * reference or an nValues that is not the number of value references are refused. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
    double time;
    int64_t k, n0, stride, m, m_seen;
    bool flag, flag_seen;
} Counter;

static fmi3Status fail(Counter *c, const char *message) {
    if (c->log) c->log(c->environment, fmi3Error, "logStatusError", message);
    return fmi3Error;
}

static int64_t *int64_slot(Counter *c, fmi3ValueReference vr) {
    switch (vr) {
    case 3: return &c->n0;
    case 4: return &c->stride;
    case 5: return &c->m;
    case 7: return &c->m_seen;
    default: return NULL;
    }
}

static int64_t int64_value(Counter *c, fmi3ValueReference vr) {
    if (vr == 1) return c->n0 + c->k * c->stride;
    if (vr == 9) return c->k == 0 ? 0 : c->m_seen - (c->n0 + (c->k - 1) * c->stride);
    return *int64_slot(c, vr);
}

static bool *boolean_slot(Counter *c, fmi3ValueReference vr) {
    switch (vr) {
    case 6: return &c->flag;
    case 8: return &c->flag_seen;
    default: return NULL;
    }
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
    (void)instanceName; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)requiredIntermediateVariables; (void)intermediateUpdate;
    if (!instantiationToken || strcmp(instantiationToken, "{counter3}") != 0 || eventModeUsed ||
        earlyReturnAllowed || nRequiredIntermediateVariables != 0)
        return NULL;
    Counter *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->environment = instanceEnvironment;
    c->log = logMessage;
    c->n0 = INT64_C(9007199254740993);
    c->stride = 2;
    return c;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    ((Counter *)instance)->time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) { (void)instance; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance instance) { (void)instance; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vrs[], size_t n,
                          fmi3Float64 values[], size_t nValues) {
    Counter *c = instance;
    if (n != nValues) return fail(c, "nValues is not the number of value references");
    for (size_t i = 0; i < n; i++) {
        if (vrs[i] != 0) return fail(c, "fmi3GetFloat64 of a variable that is not Float64");
        values[i] = c->time;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vrs[], size_t n,
                          const fmi3Float64 values[], size_t nValues) {
    (void)vrs; (void)n; (void)values; (void)nValues;
    return fail(instance, "no Float64 variable can be set");
}

fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference vrs[], size_t n,
                        fmi3Int64 values[], size_t nValues) {
    Counter *c = instance;
    if (n != nValues) return fail(c, "nValues is not the number of value references");
    for (size_t i = 0; i < n; i++) {
        if (vrs[i] != 1 && vrs[i] != 9 && !int64_slot(c, vrs[i]))
            return fail(c, "fmi3GetInt64 of a variable that is not Int64");
        values[i] = int64_value(c, vrs[i]);
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference vrs[], size_t n,
                        const fmi3Int64 values[], size_t nValues) {
    Counter *c = instance;
    if (n != nValues) return fail(c, "nValues is not the number of value references");
    for (size_t i = 0; i < n; i++) {
        if (vrs[i] != 3 && vrs[i] != 4 && vrs[i] != 5)
            return fail(c, "fmi3SetInt64 of a variable that is not an Int64 input or parameter");
        *int64_slot(c, vrs[i]) = values[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vrs[], size_t n,
                          fmi3Boolean values[], size_t nValues) {
    Counter *c = instance;
    if (n != nValues) return fail(c, "nValues is not the number of value references");
    for (size_t i = 0; i < n; i++) {
        if (vrs[i] == 2) {
            values[i] = c->k % 2 == 1;
            continue;
        }
        bool *slot = boolean_slot(c, vrs[i]);
        if (!slot) return fail(c, "fmi3GetBoolean of a variable that is not Boolean");
        values[i] = *slot;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vrs[], size_t n,
                          const fmi3Boolean values[], size_t nValues) {
    Counter *c = instance;
    if (n != nValues) return fail(c, "nValues is not the number of value references");
    for (size_t i = 0; i < n; i++) {
        if (vrs[i] != 6) return fail(c, "fmi3SetBoolean of a variable that is not a Boolean input");
        c->flag = values[i];
    }
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    Counter *c = instance;
    c->m_seen = c->m;
    c->flag_seen = c->flag;
    c->k += 1;
    c->time = t + h;
    *eventHandlingNeeded = false;
    *terminateSimulation = false;
    *earlyReturn = false;
    *lastSuccessfulTime = t + h;
    return fmi3OK;
}
