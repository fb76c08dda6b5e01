/*
 * fmi3_host.c: a minimal FMI 3.0 Co-Simulation host. It loads the binaries of two extracted
 * FMI 3.0 FMUs and runs the paper's closed loop through the fmi3* functions only.
 *
 *   fmi3_host FSMC_DIR PLANT_DIR master.csv
 *
 * FSMC_DIR and PLANT_DIR are unzipped FMI 3.0 FSMC.fmu and Plant.fmu of the scalar form
 * (fmi3/scalar/: x[1], x[2] are variables of their own), with binaries/x86_64-linux/<id>.so,
 * or binaries/<FMU_PLATFORM>/<id>.so when built with -DFMU_PLATFORM (aarch64-linux under
 * qemu). The instantiation token and the value references are read from the model
 * descriptions. The loop is the project master's Jacobi scheme, 10 s at 1 ms; every recorded
 * value must agree with the master's CSV of the FMI 2.0 FMUs to 1e-12, and every status must
 * be fmi3OK. The types and prototypes come from include/fsmc_fmi3.h.
 */
#define _POSIX_C_SOURCE 200809L
#ifndef FMU_PLATFORM
#define FMU_PLATFORM "x86_64-linux"
#endif
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_binary.h"
#include "fsmc_fmi3.h"
#include "text_file.h"
#include "xml_attribute.h"

#define H 0.001
#define STEPS 10000
#define TOL 1e-12
#define OK 0u /* fmi3OK */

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

typedef Fmi3Instance (*InstantiateFn)(Fmi3String, Fmi3String, Fmi3String, Fmi3Boolean,
                                      Fmi3Boolean, Fmi3Boolean, Fmi3Boolean,
                                      const Fmi3ValueReference *, size_t,
                                      Fmi3InstanceEnvironment, Fmi3LogMessageCallback,
                                      Fmi3IntermediateUpdateCallback);
typedef const char *(*GetVersionFn)(void);
typedef Fmi3Status (*InitFn)(Fmi3Instance, Fmi3Boolean, double, double, Fmi3Boolean, double);
typedef Fmi3Status (*InstanceFn)(Fmi3Instance);
typedef void (*FreeFn)(Fmi3Instance);
typedef Fmi3Status (*GetFn)(Fmi3Instance, const Fmi3ValueReference *, size_t, double *,
                            size_t);
typedef Fmi3Status (*SetFn)(Fmi3Instance, const Fmi3ValueReference *, size_t, const double *,
                            size_t);
typedef Fmi3Status (*StepFn)(Fmi3Instance, double, double, Fmi3Boolean, Fmi3Boolean *,
                             Fmi3Boolean *, Fmi3Boolean *, double *);

typedef struct {
    const char *name;
    FmuBinary binary;
    char token[256];
    char resources[4096];
    char *xml;
    GetVersionFn get_version;
    InstantiateFn instantiate;
    InitFn enter_initialization_mode;
    InstanceFn exit_initialization_mode, terminate;
    FreeFn free_instance;
    GetFn get_float64;
    SetFn set_float64;
    StepFn do_step;
    Fmi3Instance instance;
} Fmu3;

static void logger(Fmi3InstanceEnvironment env, Fmi3Status status, Fmi3String category,
                   Fmi3String message) {
    (void)env;
    printf("status %u %s: %s\n", status, category != NULL ? category : "?",
           message != NULL ? message : "");
}

/* The value reference of the Float64 variable called `name`. */
static int value_reference(const Fmu3 *fmu, const char *name, Fmi3ValueReference *vr) {
    char key[128], value[32];
    const char *p;
    snprintf(key, sizeof key, "<Float64 name=\"%s\"", name);
    p = strstr(fmu->xml, key);
    if (p == NULL || !attribute(p, "valueReference", value, sizeof value)) {
        fprintf(stderr, "%s: no Float64 %s in the modelDescription\n", fmu->name, name);
        return 0;
    }
    *vr = (Fmi3ValueReference)strtoul(value, NULL, 10);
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

static int load(Fmu3 *fmu, const char *dir, const char *id) {
    char path[4096];
    const char *root;
    int ok = 1;
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    fmu->xml = read_file(path);
    if (fmu->xml == NULL) {
        fprintf(stderr, "cannot read %s\n", path);
        return 0;
    }
    root = strstr(fmu->xml, "<fmiModelDescription");
    if (root == NULL || strstr(root, "fmiVersion=\"3.0\"") == NULL ||
        !attribute(root, "instantiationToken", fmu->token, sizeof fmu->token)) {
        fprintf(stderr, "%s: not an FMI 3.0 model description with a token\n", path);
        return 0;
    }
    if (!fmu_binary_open(&fmu->binary, dir, id, path, sizeof path)) {
        fprintf(stderr, "%s\n", path);
        return 0;
    }
    snprintf(fmu->resources, sizeof fmu->resources, "%s/resources/", dir);
    RESOLVE(fmu, get_version, "fmi3GetVersion");
    RESOLVE(fmu, instantiate, "fmi3InstantiateCoSimulation");
    RESOLVE(fmu, enter_initialization_mode, "fmi3EnterInitializationMode");
    RESOLVE(fmu, exit_initialization_mode, "fmi3ExitInitializationMode");
    RESOLVE(fmu, terminate, "fmi3Terminate");
    RESOLVE(fmu, free_instance, "fmi3FreeInstance");
    RESOLVE(fmu, get_float64, "fmi3GetFloat64");
    RESOLVE(fmu, set_float64, "fmi3SetFloat64");
    RESOLVE(fmu, do_step, "fmi3DoStep");
    return ok;
}

static int start(Fmu3 *fmu) {
    Fmi3Status st;
    CHECK(strcmp(fmu->get_version(), "3.0") == 0, "%s: version %s", fmu->name,
          fmu->get_version());
    fmu->instance = fmu->instantiate(fmu->name, fmu->token, fmu->resources, false, false,
                                     false, false, NULL, 0, NULL, logger, NULL);
    CHECK(fmu->instance != NULL, "%s: fmi3InstantiateCoSimulation returned NULL", fmu->name);
    if (fmu->instance == NULL) return 0;
    st = fmu->enter_initialization_mode(fmu->instance, false, 0.0, 0.0, false, 0.0);
    CHECK(st == OK, "%s: fmi3EnterInitializationMode %u", fmu->name, st);
    st = fmu->exit_initialization_mode(fmu->instance);
    CHECK(st == OK, "%s: fmi3ExitInitializationMode %u", fmu->name, st);
    return failures == 0;
}

/* The master CSV's columns after "time": FSMC.u, FSMC.omega, FSMC.sigma_hat, FSMC.d_hat,
 * Plant.x[1], Plant.x[2], Plant.d. */
static const char *const EXPECTED_HEADER =
    "\"time\",\"FSMC.u\",\"FSMC.omega\",\"FSMC.sigma_hat\",\"FSMC.d_hat\",\"Plant.x[1]\","
    "\"Plant.x[2]\",\"Plant.d\"";
static int run(Fmu3 *fsmc, Fmu3 *plant, FILE *csv) {
    static const char *const FSMC_OUT[4] = {"u", "omega", "sigma_hat", "d_hat"};
    static const char *const PLANT_OUT[3] = {"x[1]", "x[2]", "d"};
    Fmi3ValueReference fsmc_out[4], plant_out[3], fsmc_x[2], plant_u;
    double fo[4], po[3], worst = 0.0;
    Fmi3Boolean event, terminate, early;
    double last;
    Fmi3Status st;
    char line[4096];
    int i, k, ok = 1;

    for (i = 0; i < 4; i++) ok &= value_reference(fsmc, FSMC_OUT[i], &fsmc_out[i]);
    for (i = 0; i < 3; i++) ok &= value_reference(plant, PLANT_OUT[i], &plant_out[i]);
    ok &= value_reference(fsmc, "x[1]", &fsmc_x[0]) && value_reference(fsmc, "x[2]", &fsmc_x[1]);
    ok &= value_reference(plant, "u", &plant_u);
    if (!ok) return 0;
    CHECK(fgets(line, sizeof line, csv) != NULL &&
              strncmp(line, EXPECTED_HEADER, strlen(EXPECTED_HEADER)) == 0,
          "unexpected master CSV header: %s", line);
    for (k = 0; k <= STEPS && failures == 0; k++) {
        double t = (double)k * H, row[8], got[8];
        const char *p = line;
        char *end;
        int n;
        st = fsmc->get_float64(fsmc->instance, fsmc_out, 4, fo, 4);
        CHECK(st == OK, "FSMC fmi3GetFloat64 %u at t = %g", st, t);
        st = plant->get_float64(plant->instance, plant_out, 3, po, 3);
        CHECK(st == OK, "Plant fmi3GetFloat64 %u at t = %g", st, t);
        st = fsmc->set_float64(fsmc->instance, fsmc_x, 2, po, 2);
        CHECK(st == OK, "FSMC fmi3SetFloat64 %u at t = %g", st, t);
        st = plant->set_float64(plant->instance, &plant_u, 1, &fo[0], 1);
        CHECK(st == OK, "Plant fmi3SetFloat64 %u at t = %g", st, t);
        st = fsmc->get_float64(fsmc->instance, fsmc_out, 4, fo, 4);
        CHECK(st == OK, "FSMC fmi3GetFloat64 %u at t = %g", st, t);
        st = plant->get_float64(plant->instance, plant_out, 3, po, 3);
        CHECK(st == OK, "Plant fmi3GetFloat64 %u at t = %g", st, t);
        if (failures != 0) return 0;
        if (fgets(line, sizeof line, csv) == NULL) {
            CHECK(0, "the master CSV ends at row %d", k);
            return 0;
        }
        for (n = 0; n < 8; n++) {
            row[n] = strtod(p, &end);
            if (end == p) break;
            p = *end == ',' ? end + 1 : end;
        }
        CHECK(n == 8, "malformed CSV row %d", k);
        got[0] = t;
        for (i = 0; i < 4; i++) got[1 + i] = fo[i];
        for (i = 0; i < 3; i++) got[5 + i] = po[i];
        for (i = 0; i < 8 && failures == 0; i++) {
            double diff = fabs(got[i] - row[i]);
            if (diff > worst) worst = diff;
            CHECK(diff <= TOL, "t = %.3f: column %d is %.17g, the master has %.17g", t, i,
                  got[i], row[i]);
        }
        if (k == STEPS || failures != 0) break;
        st = fsmc->do_step(fsmc->instance, t, H, true, &event, &terminate, &early, &last);
        CHECK(st == OK && !terminate && !early, "FSMC fmi3DoStep %u at t = %g", st, t);
        st = plant->do_step(plant->instance, t, H, true, &event, &terminate, &early, &last);
        CHECK(st == OK && !terminate && !early, "Plant fmi3DoStep %u at t = %g", st, t);
    }
    if (failures == 0)
        printf("FMI 3.0 closed loop (%s), 10 s at 1 ms: %d rows equal the master's to %.3e "
               "(tolerance %.0e)\n",
               FMU_PLATFORM, STEPS + 1, worst, TOL);
    return failures == 0;
}

int main(int argc, char **argv) {
    Fmu3 fsmc, plant;
    FILE *csv;
    if (argc != 4) {
        fprintf(stderr, "usage: %s FSMC_DIR PLANT_DIR master.csv\n", argv[0]);
        return 2;
    }
    memset(&fsmc, 0, sizeof fsmc);
    memset(&plant, 0, sizeof plant);
    fsmc.name = "FSMC";
    plant.name = "Plant";
    if (!load(&fsmc, argv[1], "FSMC") || !load(&plant, argv[2], "Plant")) return 1;
    csv = fopen(argv[3], "r");
    if (csv == NULL) {
        fprintf(stderr, "cannot read %s\n", argv[3]);
        return 1;
    }
    if (start(&fsmc) && start(&plant)) run(&fsmc, &plant, csv);
    fclose(csv);
    if (fsmc.instance != NULL) {
        CHECK(fsmc.terminate(fsmc.instance) == OK, "FSMC fmi3Terminate");
        fsmc.free_instance(fsmc.instance);
    }
    if (plant.instance != NULL) {
        CHECK(plant.terminate(plant.instance) == OK, "Plant fmi3Terminate");
        plant.free_instance(plant.instance);
    }
    free(fsmc.xml);
    free(plant.xml);
    fmu_binary_close(&fsmc.binary);
    fmu_binary_close(&plant.binary);
    return failures == 0 ? 0 : 1;
}
