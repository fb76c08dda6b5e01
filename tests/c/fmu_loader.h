/*
 * fmu_loader.h: what the C hosts of tests/c (fmi_host.c, strict_host.c) need to run an
 * unzipped FMU: load its binaries/<platform>/<id>.<so|dll> (fmu_binary.h: linux64 with dlopen,
 * win64 with LoadLibrary), resolve the fmi2* functions they call, read the GUID and value
 * references from its modelDescription.xml. The types come from
 * include/fsmc.h (the project's own FMI typedefs). Each function prints why it failed.
 */
#ifndef FSMC_TESTS_FMU_LOADER_H
#define FSMC_TESTS_FMU_LOADER_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_binary.h"
#include "fsmc.h"
#include "text_file.h"
#include "xml_attribute.h"

typedef const char *(*GetVersionFn)(void);
typedef Fmi2Component (*InstantiateFn)(Fmi2String, Fmi2Type, Fmi2String, Fmi2String,
                                       const Fmi2CallbackFunctions *, Fmi2Boolean, Fmi2Boolean);
typedef void (*FreeInstanceFn)(Fmi2Component);
typedef Fmi2Status (*SetupExperimentFn)(Fmi2Component, Fmi2Boolean, Fmi2Real, Fmi2Real,
                                        Fmi2Boolean, Fmi2Real);
typedef Fmi2Status (*ComponentFn)(Fmi2Component);
typedef Fmi2Status (*GetRealFn)(Fmi2Component, const Fmi2ValueReference *, size_t, Fmi2Real *);
typedef Fmi2Status (*SetRealFn)(Fmi2Component, const Fmi2ValueReference *, size_t,
                                const Fmi2Real *);
typedef Fmi2Status (*DoStepFn)(Fmi2Component, Fmi2Real, Fmi2Real, Fmi2Boolean);

typedef struct {
    const char *name;
    FmuBinary binary;
    char guid[128];
    char resources[4096];
    GetVersionFn get_version;
    InstantiateFn instantiate;
    FreeInstanceFn free_instance;
    SetupExperimentFn setup_experiment;
    ComponentFn enter_initialization_mode, exit_initialization_mode, terminate;
    GetRealFn get_real;
    SetRealFn set_real;
    DoStepFn do_step;
    Fmi2Component instance;
} Fmu;

/* The value reference of the ScalarVariable called `name`. */
static int value_reference(const char *xml, const char *name, Fmi2ValueReference *vr) {
    char key[128], value[32];
    const char *p;
    snprintf(key, sizeof key, "<ScalarVariable name=\"%s\"", name);
    p = strstr(xml, key);
    if (p == NULL || !attribute(p, "valueReference", value, sizeof value)) {
        fprintf(stderr, "no variable %s in the modelDescription\n", name);
        return 0;
    }
    *vr = (Fmi2ValueReference)strtoul(value, NULL, 10);
    return 1;
}

#define RESOLVE(fmu, field, symbol_name)                                                     \
    do {                                                                                     \
        FmuFunction f_ = fmu_binary_symbol(&(fmu)->binary, symbol_name);                     \
        if (f_ == NULL) {                                                                    \
            fprintf(stderr, "%s: no symbol %s\n", (fmu)->name, symbol_name);                \
            ok = 0;                                                                          \
        }                                                                                    \
        memcpy(&(fmu)->field, &f_, sizeof f_);                                               \
    } while (0)

/* Loads DIR/binaries/<platform>/ID.<so|dll> and reads DIR/modelDescription.xml; returns its text (free
 * it), or NULL after printing why. */
static char *load_fmu(Fmu *fmu, const char *dir, const char *id) {
    char path[4096];
    char *xml;
    int ok = 1;
    const char *root;
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    xml = read_file(path);
    if (xml == NULL) {
        fprintf(stderr, "cannot read %s\n", path);
        return NULL;
    }
    root = strstr(xml, "<fmiModelDescription");
    if (root == NULL || !attribute(root, "guid", fmu->guid, sizeof fmu->guid)) {
        fprintf(stderr, "%s: no guid\n", path);
        free(xml);
        return NULL;
    }
    if (!fmu_binary_open(&fmu->binary, dir, id, path, sizeof path)) {
        fprintf(stderr, "%s\n", path);
        free(xml);
        return NULL;
    }
    fmu_resource_uri(dir, fmu->resources, sizeof fmu->resources);
    RESOLVE(fmu, get_version, "fmi2GetVersion");
    RESOLVE(fmu, instantiate, "fmi2Instantiate");
    RESOLVE(fmu, free_instance, "fmi2FreeInstance");
    RESOLVE(fmu, setup_experiment, "fmi2SetupExperiment");
    RESOLVE(fmu, enter_initialization_mode, "fmi2EnterInitializationMode");
    RESOLVE(fmu, exit_initialization_mode, "fmi2ExitInitializationMode");
    RESOLVE(fmu, terminate, "fmi2Terminate");
    RESOLVE(fmu, get_real, "fmi2GetReal");
    RESOLVE(fmu, set_real, "fmi2SetReal");
    RESOLVE(fmu, do_step, "fmi2DoStep");
    if (!ok) {
        free(xml);
        return NULL;
    }
    return xml;
}

#endif
