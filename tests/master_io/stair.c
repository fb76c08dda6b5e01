/* A counter FMU like the Reference FMUs' Stair, for the master's tests of Integer and Boolean
 * variables (FMI 2.0 Co-Simulation): after n communication steps the Integer output
 * counter = start_count + n / every (integer division), the Boolean output odd = counter is
 * odd, XOR the Boolean parameter invert; the Real output time; the local Real steps = n.
 * With the inputs: counter + offset (Integer, direct feedthrough), odd XOR flip (Boolean).
 * Its modelDescription.xml is written by tests/master_io.rs. */
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
typedef void* fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
typedef struct {
    void (*logger)(void*, const char*, int, const char*, const char*, ...);
    void* (*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void*);
    void (*stepFinished)(void*, int);
    void* componentEnvironment;
} fmi2CallbackFunctions;

/* Value references: Real 0 time, 1 steps; Integer 0 counter, 1 start_count, 2 every,
 * 3 offset (input); Boolean 0 odd, 1 invert, 2 flip (input). */
typedef struct {
    fmi2CallbackFunctions cb;
    double time;
    int steps, start_count, every, invert, offset, flip;
} Stair;

static int counter(const Stair* s) { return s->start_count + s->steps / s->every + s->offset; }

fmi2Component fmi2Instantiate(const char* name, int type, const char* guid, const char* resources,
                              const fmi2CallbackFunctions* f, int visible, int logging) {
    (void)name; (void)resources; (void)visible; (void)logging;
    if (type != 1 || strcmp(guid, "{stair-guid}") != 0) return NULL;
    Stair* s = f->allocateMemory(1, sizeof(Stair));
    if (!s) return NULL;
    s->cb = *f;
    s->time = 0; s->steps = 0; s->start_count = 1; s->every = 1; s->invert = 0;
    s->offset = 0; s->flip = 0;
    return s;
}
void fmi2FreeInstance(fmi2Component c) { Stair* s = c; s->cb.freeMemory(s); }
fmi2Status fmi2SetupExperiment(fmi2Component c, int tolDef, double tol, double start, int stopDef, double stop) {
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    ((Stair*)c)->time = start;
    return 0;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return ((Stair*)c)->every > 0 ? 0 : 3; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2Reset(fmi2Component c) { Stair* s = c; s->steps = 0; s->time = 0; return 0; }
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference* vr, size_t n, double* v) {
    Stair* s = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == 0) v[k] = s->time;
        else if (vr[k] == 1) v[k] = s->steps;
        else return 3;
    }
    return 0;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference* vr, size_t n, const double* v) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? 0 : 3;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference* vr, size_t n, int* v) {
    Stair* s = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == 0) v[k] = counter(s);
        else if (vr[k] == 1) v[k] = s->start_count;
        else if (vr[k] == 2) v[k] = s->every;
        else if (vr[k] == 3) v[k] = s->offset;
        else return 3;
    }
    return 0;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference* vr, size_t n, const int* v) {
    Stair* s = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == 1) s->start_count = v[k];
        else if (vr[k] == 2) s->every = v[k];
        else if (vr[k] == 3) s->offset = v[k];
        else return 3;
    }
    return 0;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference* vr, size_t n, int* v) {
    Stair* s = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == 0) v[k] = ((abs(counter(s)) % 2 == 1) != (s->invert != 0)) != (s->flip != 0);
        else if (vr[k] == 1) v[k] = s->invert;
        else if (vr[k] == 2) v[k] = s->flip;
        else return 3;
    }
    return 0;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference* vr, size_t n, const int* v) {
    Stair* s = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == 1) s->invert = v[k] != 0;
        else if (vr[k] == 2) s->flip = v[k] != 0;
        else return 3;
    }
    return 0;
}
fmi2Status fmi2DoStep(fmi2Component c, double t, double h, int noSetPrior) {
    Stair* s = c;
    (void)noSetPrior;
    s->time = t + h;
    s->steps++;
    return 0;
}
