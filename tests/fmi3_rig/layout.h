/* The variables of the three variants, as in FSMC3.xml, FSMC3_Scalar.xml, FSMC3_Clocked.xml
 * (written from one table with them; keep them in step). */
#ifndef LAYOUT_H
#define LAYOUT_H
#ifdef VARIANT_ARRAY
#define INSTANTIATION_TOKEN "{7d3c1f4e-3a0b-4c55-9f3e-fsmc3-array-v1}"
#define MODEL_IDENTIFIER_STR "FSMC3"
#define NVARS 21
#define NSLOTS 28
static const double START[NSLOTS] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 2.0, 2.0, 16.08, 100.0, 1.2, 0.5, 0.0, 1.0, -1e+300, 1e+300, 0.001};
static const VarInfo VARS[NVARS] = {
    {0, "time", K_F64, C_INDEPENDENT, 0, 1, false},
    {1, "u", K_F64, C_OUTPUT, 1, 1, false},
    {2, "omega", K_F64, C_OUTPUT, 2, 1, false},
    {3, "sigma_hat", K_F64, C_OUTPUT, 3, 1, false},
    {4, "d_hat", K_F64, C_OUTPUT, 4, 1, false},
    {5, "x", K_F64, C_INPUT, 5, 2, false},
    {6, "x_ref", K_F64, C_INPUT, 7, 2, false},
    {7, "A", K_F64, C_PARAMETER, 9, 4, false},
    {8, "B", K_F64, C_PARAMETER, 13, 2, false},
    {9, "C", K_F64, C_PARAMETER, 15, 2, false},
    {10, "lambda", K_F64, C_PARAMETER, 17, 1, false},
    {11, "gamma", K_F64, C_PARAMETER, 18, 1, false},
    {12, "delta", K_F64, C_PARAMETER, 19, 1, false},
    {13, "beta", K_F64, C_PARAMETER, 20, 1, false},
    {14, "rho", K_F64, C_PARAMETER, 21, 1, false},
    {15, "epsilon", K_F64, C_PARAMETER, 22, 1, false},
    {16, "u0", K_F64, C_PARAMETER, 23, 1, false},
    {17, "law", K_ENUM, C_PARAMETER, 24, 1, false},
    {18, "u_min", K_F64, C_PARAMETER, 25, 1, false},
    {19, "u_max", K_F64, C_PARAMETER, 26, 1, false},
    {20, "sample_period", K_F64, C_PARAMETER, 27, 1, false},
};
#define OFF_TIME 0
#define OFF_U 1
#define OFF_OMEGA 2
#define OFF_SIGMA_HAT 3
#define OFF_D_HAT 4
#define OFF_X 5
#define OFF_X_REF 7
#define OFF_A 9
#define OFF_B 13
#define OFF_C 15
#define OFF_LAMBDA 17
#define OFF_GAMMA 18
#define OFF_DELTA 19
#define OFF_BETA 20
#define OFF_RHO 21
#define OFF_EPSILON 22
#define OFF_U0 23
#define OFF_LAW 24
#define OFF_U_MIN 25
#define OFF_U_MAX 26
#define OFF_SAMPLE_PERIOD 27
#endif /* VARIANT_ARRAY */
#ifdef VARIANT_SCALAR
#define INSTANTIATION_TOKEN "{7d3c1f4e-3a0b-4c55-9f3e-fsmc3-scalar-v1}"
#define MODEL_IDENTIFIER_STR "FSMC3_Scalar"
#define NVARS 28
#define NSLOTS 28
static const double START[NSLOTS] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 2.0, 2.0, 16.08, 100.0, 1.2, 0.5, 0.0, 1.0, -1e+300, 1e+300, 0.001};
static const VarInfo VARS[NVARS] = {
    {0, "time", K_F64, C_INDEPENDENT, 0, 1, false},
    {1, "u", K_F64, C_OUTPUT, 1, 1, false},
    {2, "omega", K_F64, C_OUTPUT, 2, 1, false},
    {3, "sigma_hat", K_F64, C_OUTPUT, 3, 1, false},
    {4, "d_hat", K_F64, C_OUTPUT, 4, 1, false},
    {5, "x[1]", K_F64, C_INPUT, 5, 1, false},
    {6, "x[2]", K_F64, C_INPUT, 6, 1, false},
    {7, "x_ref[1]", K_F64, C_INPUT, 7, 1, false},
    {8, "x_ref[2]", K_F64, C_INPUT, 8, 1, false},
    {9, "A[1,1]", K_F64, C_PARAMETER, 9, 1, false},
    {10, "A[1,2]", K_F64, C_PARAMETER, 10, 1, false},
    {11, "A[2,1]", K_F64, C_PARAMETER, 11, 1, false},
    {12, "A[2,2]", K_F64, C_PARAMETER, 12, 1, false},
    {13, "B[1]", K_F64, C_PARAMETER, 13, 1, false},
    {14, "B[2]", K_F64, C_PARAMETER, 14, 1, false},
    {15, "C[1]", K_F64, C_PARAMETER, 15, 1, false},
    {16, "C[2]", K_F64, C_PARAMETER, 16, 1, false},
    {17, "lambda", K_F64, C_PARAMETER, 17, 1, false},
    {18, "gamma", K_F64, C_PARAMETER, 18, 1, false},
    {19, "delta", K_F64, C_PARAMETER, 19, 1, false},
    {20, "beta", K_F64, C_PARAMETER, 20, 1, false},
    {21, "rho", K_F64, C_PARAMETER, 21, 1, false},
    {22, "epsilon", K_F64, C_PARAMETER, 22, 1, false},
    {23, "u0", K_F64, C_PARAMETER, 23, 1, false},
    {24, "law", K_ENUM, C_PARAMETER, 24, 1, false},
    {25, "u_min", K_F64, C_PARAMETER, 25, 1, false},
    {26, "u_max", K_F64, C_PARAMETER, 26, 1, false},
    {27, "sample_period", K_F64, C_PARAMETER, 27, 1, false},
};
#define OFF_TIME 0
#define OFF_U 1
#define OFF_OMEGA 2
#define OFF_SIGMA_HAT 3
#define OFF_D_HAT 4
#define OFF_X 5
#define OFF_X_REF 7
#define OFF_A 9
#define OFF_B 13
#define OFF_C 15
#define OFF_LAMBDA 17
#define OFF_GAMMA 18
#define OFF_DELTA 19
#define OFF_BETA 20
#define OFF_RHO 21
#define OFF_EPSILON 22
#define OFF_U0 23
#define OFF_LAW 24
#define OFF_U_MIN 25
#define OFF_U_MAX 26
#define OFF_SAMPLE_PERIOD 27
#endif /* VARIANT_SCALAR */
#ifdef VARIANT_CLOCKED
#define INSTANTIATION_TOKEN "{7d3c1f4e-3a0b-4c55-9f3e-fsmc3-clocked-v1}"
#define MODEL_IDENTIFIER_STR "FSMC3_Clocked"
#define NVARS 21
#define NSLOTS 27
static const double START[NSLOTS] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 2.0, 2.0, 16.08, 100.0, 1.2, 0.5, 0.0, 1.0, -1e+300, 1e+300};
static const VarInfo VARS[NVARS] = {
    {0, "time", K_F64, C_INDEPENDENT, 0, 1, false},
    {1, "u", K_F64, C_OUTPUT, 1, 1, true},
    {2, "omega", K_F64, C_OUTPUT, 2, 1, true},
    {3, "sigma_hat", K_F64, C_OUTPUT, 3, 1, true},
    {4, "d_hat", K_F64, C_OUTPUT, 4, 1, true},
    {5, "x", K_F64, C_INPUT, 5, 2, true},
    {6, "x_ref", K_F64, C_INPUT, 7, 2, true},
    {7, "A", K_F64, C_PARAMETER, 9, 4, false},
    {8, "B", K_F64, C_PARAMETER, 13, 2, false},
    {9, "C", K_F64, C_PARAMETER, 15, 2, false},
    {10, "lambda", K_F64, C_PARAMETER, 17, 1, false},
    {11, "gamma", K_F64, C_PARAMETER, 18, 1, false},
    {12, "delta", K_F64, C_PARAMETER, 19, 1, false},
    {13, "beta", K_F64, C_PARAMETER, 20, 1, false},
    {14, "rho", K_F64, C_PARAMETER, 21, 1, false},
    {15, "epsilon", K_F64, C_PARAMETER, 22, 1, false},
    {16, "u0", K_F64, C_PARAMETER, 23, 1, false},
    {17, "law", K_ENUM, C_PARAMETER, 24, 1, false},
    {18, "u_min", K_F64, C_PARAMETER, 25, 1, false},
    {19, "u_max", K_F64, C_PARAMETER, 26, 1, false},
    {20, "sample", K_CLOCK, C_INPUT, -1, 0, false},
};
#define OFF_TIME 0
#define OFF_U 1
#define OFF_OMEGA 2
#define OFF_SIGMA_HAT 3
#define OFF_D_HAT 4
#define OFF_X 5
#define OFF_X_REF 7
#define OFF_A 9
#define OFF_B 13
#define OFF_C 15
#define OFF_LAMBDA 17
#define OFF_GAMMA 18
#define OFF_DELTA 19
#define OFF_BETA 20
#define OFF_RHO 21
#define OFF_EPSILON 22
#define OFF_U0 23
#define OFF_LAW 24
#define OFF_U_MIN 25
#define OFF_U_MAX 26
#define CLOCK_VR 20
#define CLOCK_INTERVAL 0.001
#endif /* VARIANT_CLOCKED */
#endif
