/*
 * closed_loop.c: the direct embedded API (fsmc_*) controlling the paper's plant, written in C.
 *
 *   closed_loop [master.csv PLANT_DIR]
 *
 * The plant is the exact step of this plant in closed form (the plant FMU's step is exact too,
 * from a matrix exponential: crates/control/src/exact_plant.rs), and the loop is the master's Jacobi
 * scheme: at t_k the controller sees x(t_k), the plant then runs over [t_k, t_k + h] with
 * u(t_k). So with the CSV written by
 *   fsmc cosim FSMC.fmu Plant.fmu --stop 10 --step 0.001 --out master.csv --no-plot
 * and PLANT_DIR the unzipped Plant.fmu, x must agree to 1e-11 and the law's outputs to 1e-10
 * (the two exact steps differ by rounding; see TOL_LAW). The plant's parameters in
 * PLANT_DIR/modelDescription.xml (start values) must equal the ones written here.
 *
 * Asserts: every fsmc_* status; |x| < 0.05 from t = 6 s on; a bad design is reported with a
 * message; the FMU's plant is this one; the CSV agrees. Exit status 0 on success.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsmc.h"
#include "text_file.h"

#define H 0.001
#define STEPS 10000
/* The two exact steps differ by rounding, about 1e-16 per step, and the closed loop carries
 * these differences through the law, which amplifies them by its gains (beta = 100, delta /
 * epsilon = 32, and more where sigma_hat switches near the surface): measured 5.5e-13 in x and
 * 2.4e-12 in omega. Tolerances 1e-11 for x and 1e-10 for the law's outputs; a defect (the
 * input held wrong, d at the wrong time, RK4 instead of the exact step: 1e-12 to 1e-6) shows. */
#define TOL 1e-11
#define TOL_LAW 1e-10

/* The plant and its integration (one copy, shared with tests/embedded/closed_loop_fw.c). */
#include "paper_plant.h"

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

/* The start value of the ScalarVariable `name` in a modelDescription.xml; 0 if there is none. */
static int start_value(const char *xml, const char *name, double *out) {
    char key[128];
    const char *p, *end, *s;
    char *stop;
    snprintf(key, sizeof key, "<ScalarVariable name=\"%s\"", name);
    p = strstr(xml, key);
    if (p == NULL) return 0;
    end = strstr(p, "</ScalarVariable>");
    s = strstr(p, " start=\"");
    if (end == NULL || s == NULL || s > end) return 0;
    s += strlen(" start=\"");
    *out = strtod(s, &stop);
    return stop != s && *stop == '"';
}

static void expect_parameter(const char *xml, const char *name, double mine) {
    double v;
    if (!start_value(xml, name, &v))
        CHECK(0, "Plant.fmu has no parameter %s", name);
    else
        CHECK(v == mine, "Plant.fmu has %s = %.17g, this program's plant %.17g", name, v, mine);
}

/* Checks that the plant of the unzipped Plant.fmu in `dir` is this program's (A, B, x0,
 * disturbance; N states). Returns 0 if the FMU cannot be used. */
static int read_plant(const char *dir) {
    char path[4096], name[32];
    char *xml;
    double v;
    int i, j, ok;
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    xml = read_file(path);
    CHECK(xml != NULL, "cannot read %s", path);
    if (xml == NULL) return 0;
    ok = 1;
    for (i = 0; i < N; i++) {
        for (j = 0; j < N; j++) {
            snprintf(name, sizeof name, "A[%d,%d]", i + 1, j + 1);
            expect_parameter(xml, name, A[i][j]);
        }
        snprintf(name, sizeof name, "B[%d]", i + 1);
        expect_parameter(xml, name, B[i]);
        snprintf(name, sizeof name, "x0[%d]", i + 1);
        expect_parameter(xml, name, X0[i]);
    }
    snprintf(name, sizeof name, "x0[%d]", N + 1);
    CHECK(!start_value(xml, name, &v), "Plant.fmu has more than %d states", N);
    expect_parameter(xml, "d_amplitude", AMP);
    expect_parameter(xml, "d_frequency", FREQ);
    expect_parameter(xml, "d_phase", PHASE);
    free(xml);
    return ok;
}

/* The master's CSV: the header names the columns; returns the index of `name` or -1. */
enum { COL_TIME, COL_U, COL_OMEGA, COL_SIGMA, COL_DHAT, COL_X1, COL_X2, NCOLS };
static const char *const COLUMN_NAMES[NCOLS] = {
    "\"time\"", "\"FSMC.u\"", "\"FSMC.omega\"", "\"FSMC.sigma_hat\"",
    "\"FSMC.d_hat\"", "\"Plant.x[1]\"", "\"Plant.x[2]\""};

static int parse_header(char *line, int where[NCOLS]) {
    int col = 0, c;
    char *field = strtok(line, ",\r\n");
    for (c = 0; c < NCOLS; c++) where[c] = -1;
    for (; field != NULL; field = strtok(NULL, ",\r\n"), col++)
        for (c = 0; c < NCOLS; c++)
            if (strcmp(field, COLUMN_NAMES[c]) == 0) where[c] = col;
    for (c = 0; c < NCOLS; c++)
        if (where[c] < 0) {
            fprintf(stderr, "master CSV has no column %s\n", COLUMN_NAMES[c]);
            return 0;
        }
    return 1;
}

static int parse_row(const char *line, const int where[NCOLS], double out[NCOLS]) {
    double values[32];
    int n = 0, c;
    const char *p = line;
    char *end;
    while (n < 32) {
        values[n++] = strtod(p, &end);
        if (end == p) return 0;
        if (*end != ',') break;
        p = end + 1;
    }
    for (c = 0; c < NCOLS; c++) {
        if (where[c] >= n) return 0;
        out[c] = values[where[c]];
    }
    return 1;
}

static void bad_design_is_reported(void) {
    const double a[4] = {2.0, 0.0, 1.0, 0.0}, b[2] = {1.0, 0.0}, c_zero_cb[2] = {0.0, 1.0};
    FsmcDesign d = {2, a, b, c_zero_cb, 2.0, 2.0, 16.08, 100.0, 1.2, 0.5, 0.0};
    FsmcController *ctrl = (FsmcController *)&d; /* must be overwritten with NULL */
    FsmcStatus st = fsmc_create(&d, H, &ctrl);
    CHECK(st == FSMC_INVALID_DESIGN, "CB = 0 design: status %d", (int)st);
    CHECK(ctrl == NULL, "CB = 0 design: controller not NULL");
    CHECK(strstr(fsmc_last_error(), "C*B") != NULL, "message: %s", fsmc_last_error());
    printf("bad design reported: %s\n", fsmc_last_error());
    st = fsmc_create(NULL, H, &ctrl);
    CHECK(st == FSMC_INVALID_ARGUMENT, "NULL design: status %d", (int)st);
    d.c = b; /* a valid C = [1, 0] has its zero at 0: not minimum phase */
    st = fsmc_create(&d, H, &ctrl);
    CHECK(st == FSMC_INVALID_DESIGN, "non-minimum-phase: status %d", (int)st);
    fsmc_free(NULL);
}

/* fsmc_create_law: a value that is no law is refused; the implicit FSMC steps. */
static void laws_by_value(void) {
    const double a[4] = {2.0, 0.0, 1.0, 0.0}, b[2] = {1.0, 0.0}, c[2] = {1.0, 1.0};
    FsmcDesign d = {2, a, b, c, 15.0, 20.0, 16.08, 100.0, 1.2, 0.5, 0.0};
    FsmcController *ctrl = NULL;
    FsmcStatus st = fsmc_create_law(&d, 99, H, &ctrl);
    CHECK(st == FSMC_INVALID_ARGUMENT && ctrl == NULL, "law 99: status %d", (int)st);
    CHECK(strstr(fsmc_last_error(), "law = 99") != NULL, "message: %s", fsmc_last_error());
    st = fsmc_create_law(&d, FSMC_LAW_IMPLICIT_FSMC, H, &ctrl);
    CHECK(st == FSMC_OK && ctrl != NULL, "implicit_fsmc: status %d", (int)st);
    double x[2] = {1.0, 1.0};
    FsmcSignals s;
    for (int k = 0; k < 10000; k++) {
        st = fsmc_step(ctrl, x, NULL, 2, &s);
        CHECK(st == FSMC_OK, "implicit_fsmc step %d: status %d", k, (int)st);
        /* Euler on the paper plant, d = 0. */
        const double x1 = x[0];
        x[0] += H * (2.0 * x1 + s.u);
        x[1] += H * x1;
    }
    CHECK(fabs(x[0]) < 1e-3 && fabs(x[1]) < 1e-3, "implicit_fsmc: x = (%g, %g) after 10 s", x[0], x[1]);
    printf("implicit_fsmc through fsmc_create_law: x = (%g, %g) after 10 s\n", x[0], x[1]);
    fsmc_free(ctrl);
}

int main(int argc, char **argv) {
    const double a[N * N] = {2.0, 0.0, 1.0, 0.0}, b[N] = {1.0, 0.0}, c[N] = {1.0, 1.0};
    const FsmcDesign design = {N, a, b, c, 2.0, 2.0, 16.08, 100.0, 1.2, 0.5, 0.0};
    FsmcController *ctrl = NULL;
    FsmcSignals s;
    FsmcStatus st;
    double x[N], worst = 0.0, worst_law = 0.0, max_norm_after_6 = 0.0;
    int where[NCOLS], k, compared = 0;
    char line[4096];
    FILE *csv = NULL;

    printf("fsmc %s\n", fsmc_version());
    bad_design_is_reported();
    laws_by_value();

    if (argc == 2 || argc > 3) {
        fprintf(stderr, "usage: closed_loop [master.csv PLANT_DIR]\n");
        return 2;
    }
    if (argc > 2 && !read_plant(argv[2])) return 1;
    printf("plant: exact step, closed form (%s)\n", argc > 2 ? argv[2] : "built in");

    if (argc > 1) {
        csv = fopen(argv[1], "r");
        CHECK(csv != NULL, "cannot open %s", argv[1]);
        if (csv != NULL && (fgets(line, sizeof line, csv) == NULL || !parse_header(line, where))) {
            CHECK(0, "bad CSV header in %s", argv[1]);
            fclose(csv);
            csv = NULL;
        }
    }

    st = fsmc_create(&design, H, &ctrl);
    CHECK(st == FSMC_OK, "fsmc_create: %d %s", (int)st, fsmc_last_error());
    if (st != FSMC_OK && st != FSMC_WARNING) return 1;
    CHECK(fsmc_order(ctrl) == N, "order %lu", (unsigned long)fsmc_order(ctrl));

    memcpy(x, X0, sizeof x);
    for (k = 0; k <= STEPS; k++) {
        double t = 0.0 + (double)k * H, norm;
        st = fsmc_step(ctrl, x, NULL, N, &s);
        if (st != FSMC_OK) {
            CHECK(0, "fsmc_step at t = %g: %d %s", t, (int)st, fsmc_message(ctrl));
            break;
        }
        norm = sqrt(x[0] * x[0] + x[1] * x[1]);
        if (t >= 6.0 - 1e-9 && norm > max_norm_after_6) max_norm_after_6 = norm;
        if (csv != NULL) {
            double row[NCOLS], diffs[6];
            int i;
            if (fgets(line, sizeof line, csv) == NULL || !parse_row(line, where, row)) {
                CHECK(0, "master CSV ends or is malformed at row %d", k);
                fclose(csv);
                csv = NULL;
            } else {
                diffs[0] = fabs(row[COL_TIME] - t);
                diffs[1] = fabs(row[COL_U] - s.u);
                diffs[2] = fabs(row[COL_OMEGA] - s.omega);
                diffs[3] = fabs(row[COL_SIGMA] - s.sigma_hat);
                diffs[4] = fabs(row[COL_DHAT] - s.d_hat);
                diffs[5] = fabs(row[COL_X1] - x[0]) + fabs(row[COL_X2] - x[1]);
                for (i = 0; i < 6; i++) {
                    double tol = i == 0 ? 1e-12 : i == 5 ? TOL : TOL_LAW;
                    if (i == 5 && diffs[i] > worst) worst = diffs[i];
                    if (i != 5 && i != 0 && diffs[i] > worst_law) worst_law = diffs[i];
                    if (!(diffs[i] <= tol)) {
                        CHECK(0, "t = %.3f: column %d differs from the master by %.3e", t, i,
                              diffs[i]);
                        break;
                    }
                }
                compared++;
            }
        }
        if (k == STEPS) break;
        advance(x, t, H, s.u);
    }
    if (csv != NULL) fclose(csv);

    CHECK(max_norm_after_6 < 0.05, "|x| reaches %g after t = 6 s", max_norm_after_6);
    printf("closed loop 10 s at 1 ms: |x(10)| = %.3e, max |x| after 6 s = %.4f\n",
           sqrt(x[0] * x[0] + x[1] * x[1]), max_norm_after_6);
    if (argc > 1)
        printf("compared %d rows with the master: largest difference in x %.3e (tolerance "
               "%.0e), in u, omega, sigma_hat, d_hat %.3e (tolerance %.0e)\n",
               compared, worst, TOL, worst_law, TOL_LAW);
    CHECK(argc <= 1 || compared == STEPS + 1, "compared %d rows, expected %d", compared,
          STEPS + 1);

    st = fsmc_reset(ctrl);
    CHECK(st == FSMC_OK, "fsmc_reset: %d", (int)st);
    st = fsmc_signals(ctrl, &s);
    CHECK(st == FSMC_OK && s.u == 0.0, "after reset u = %g", s.u);
    st = fsmc_step(ctrl, x, NULL, N + 1, &s);
    CHECK(st == FSMC_INVALID_ARGUMENT, "wrong n: status %d", (int)st);
    fsmc_free(ctrl);

    if (failures != 0) {
        fprintf(stderr, "closed_loop: %d failure(s)\n", failures);
        return 1;
    }
    printf("closed_loop: OK\n");
    return 0;
}
