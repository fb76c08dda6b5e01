/*
 * fmu.h: loading an unzipped FMI 2.0 Co-Simulation FMU's binary with dlopen (RTLD_LOCAL, so
 * that two FMUs exporting the same fmi2* names live in one process), resolving the fmi2*
 * functions the benchmark calls, and reading the GUID, the model identifier and value
 * references from its modelDescription.xml. Linux only (binaries/linux64).
 */
#ifndef BENCH_HOST_FMU_H
#define BENCH_HOST_FMU_H

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_types.h"
#include "../../tests/c/xml_attribute.h"

typedef fmi2Component (*InstantiateFn)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                       const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef void (*FreeInstanceFn)(fmi2Component);
typedef fmi2Status (*SetupExperimentFn)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,
                                        fmi2Boolean, fmi2Real);
typedef fmi2Status (*ComponentFn)(fmi2Component);
typedef fmi2Status (*GetRealFn)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*SetRealFn)(fmi2Component, const fmi2ValueReference *, size_t,
                                const fmi2Real *);
typedef fmi2Status (*DoStepFn)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);

typedef struct {
    char dir[2048];
    char id[256];
    char guid[128];
    char resources[4096];
    char *xml;
    void *handle;
    InstantiateFn instantiate;
    FreeInstanceFn free_instance;
    SetupExperimentFn setup_experiment;
    ComponentFn enter_initialization_mode, exit_initialization_mode, terminate;
    GetRealFn get_real;
    SetRealFn set_real;
    DoStepFn do_step;
} Fmu;

static char *read_text(const char *path) {
    FILE *f = fopen(path, "rb");
    char *text;
    long size;
    if (f == NULL) return NULL;
    if (fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return NULL;
    }
    text = malloc((size_t)size + 1);
    if (text != NULL && fread(text, 1, (size_t)size, f) != (size_t)size) {
        free(text);
        text = NULL;
    }
    if (text != NULL) text[size] = '\0';
    fclose(f);
    return text;
}

/* The value reference of the ScalarVariable `name`; exits with a message if there is none. */
static fmi2ValueReference fmu_vr(const Fmu *fmu, const char *name) {
    char key[160], value[32];
    const char *p;
    snprintf(key, sizeof key, "<ScalarVariable name=\"%s\"", name);
    p = strstr(fmu->xml, key);
    if (p == NULL || !attribute(p, "valueReference", value, sizeof value)) {
        fprintf(stderr, "%s: no variable %s in modelDescription.xml\n", fmu->dir, name);
        exit(2);
    }
    return (fmi2ValueReference)strtoul(value, NULL, 10);
}

#define FMU_RESOLVE(fmu, field, name)                                                        \
    do {                                                                                     \
        void *p_ = dlsym((fmu)->handle, name);                                               \
        if (p_ == NULL) {                                                                    \
            fprintf(stderr, "%s: no symbol %s\n", (fmu)->dir, name);                         \
            exit(2);                                                                         \
        }                                                                                    \
        memcpy(&(fmu)->field, &p_, sizeof p_);                                               \
    } while (0)

/* Loads DIR (an unzipped FMU); exits with a message naming the file on any failure. */
static void fmu_load(Fmu *fmu, const char *dir) {
    char path[4096];
    const char *root, *cs;
    memset(fmu, 0, sizeof *fmu);
    snprintf(fmu->dir, sizeof fmu->dir, "%s", dir);
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    fmu->xml = read_text(path);
    if (fmu->xml == NULL) {
        fprintf(stderr, "cannot read %s\n", path);
        exit(2);
    }
    root = strstr(fmu->xml, "<fmiModelDescription");
    cs = strstr(fmu->xml, "<CoSimulation");
    if (root == NULL || !attribute(root, "guid", fmu->guid, sizeof fmu->guid) ||
        cs == NULL || !attribute(cs, "modelIdentifier", fmu->id, sizeof fmu->id)) {
        fprintf(stderr, "%s: no guid or no CoSimulation modelIdentifier\n", path);
        exit(2);
    }
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, fmu->id);
    fmu->handle = dlopen(path, RTLD_LOCAL | RTLD_NOW);
    if (fmu->handle == NULL) {
        fprintf(stderr, "dlopen %s: %s\n", path, dlerror());
        exit(2);
    }
    {
        /* An absolute file:// URI (a relative path is no URI). */
        char *absolute = realpath(dir, NULL);
        if (absolute == NULL) {
            fprintf(stderr, "%s: cannot resolve the path\n", dir);
            exit(2);
        }
        snprintf(fmu->resources, sizeof fmu->resources, "file://%s/resources", absolute);
        free(absolute);
    }
    FMU_RESOLVE(fmu, instantiate, "fmi2Instantiate");
    FMU_RESOLVE(fmu, free_instance, "fmi2FreeInstance");
    FMU_RESOLVE(fmu, setup_experiment, "fmi2SetupExperiment");
    FMU_RESOLVE(fmu, enter_initialization_mode, "fmi2EnterInitializationMode");
    FMU_RESOLVE(fmu, exit_initialization_mode, "fmi2ExitInitializationMode");
    FMU_RESOLVE(fmu, terminate, "fmi2Terminate");
    FMU_RESOLVE(fmu, get_real, "fmi2GetReal");
    FMU_RESOLVE(fmu, set_real, "fmi2SetReal");
    FMU_RESOLVE(fmu, do_step, "fmi2DoStep");
}

static void fmu_unload(Fmu *fmu) {
    if (fmu->handle != NULL) dlclose(fmu->handle);
    free(fmu->xml);
    fmu->handle = NULL;
    fmu->xml = NULL;
}

/* The host's logger: prints what the FMU says (errors and warnings always reach it). */
static int logger_quiet = 0;
static void host_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                        fmi2String category, fmi2String message, ...) {
    va_list args;
    (void)env;
    if (logger_quiet) return;
    fprintf(stderr, "[%s] status %d %s: ", instance != NULL ? instance : "?", (int)status,
            category != NULL ? category : "?");
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fprintf(stderr, "\n");
}

static const fmi2CallbackFunctions HOST_CALLBACKS = {host_logger, NULL, NULL, NULL, NULL};

/* A parameter or input set before initialization. */
typedef struct {
    const char *name;
    double value;
} Setting;

/* Instantiates, sets up at t = 0 (with a stop time if stop > 0), applies `settings` in
 * Instantiated state, enters and leaves Initialization Mode. NULL (with what failed on
 * stderr) if any call is not fmi2OK, unless `expect_failure`, in which case the status of
 * the failing call is returned through *status. */
static fmi2Component fmu_start(const Fmu *fmu, const char *name, const Setting *settings,
                               size_t n, double stop, fmi2Status *status) {
    fmi2Component c = fmu->instantiate(name, fmi2CoSimulation, fmu->guid, fmu->resources,
                                       &HOST_CALLBACKS, fmi2False, fmi2False);
    fmi2Status st = fmi2OK;
    size_t k;
    if (c == NULL) {
        fprintf(stderr, "%s: fmi2Instantiate returned NULL\n", fmu->dir);
        exit(2);
    }
    st = fmu->setup_experiment(c, fmi2False, 0.0, 0.0, stop > 0.0, stop);
    for (k = 0; k < n && st == fmi2OK; k++) {
        fmi2ValueReference vr = fmu_vr(fmu, settings[k].name);
        st = fmu->set_real(c, &vr, 1, &settings[k].value);
    }
    if (st == fmi2OK) st = fmu->enter_initialization_mode(c);
    if (st == fmi2OK) st = fmu->exit_initialization_mode(c);
    *status = st;
    return c;
}

#endif
