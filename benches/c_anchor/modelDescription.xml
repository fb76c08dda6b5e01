<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FSMC" guid="{8c3f6a52-0d4e-4b71-9f28-c5e1a7b90d36}" description="Filtered sliding mode controller (FSMC), n = 2, law fsmc only: the C build that benchmarks FSMC.fmu against C" generationTool="hand-written C (c_fsmc/fsmc.c)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="FSMC_C" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Law" description="the control law the controller runs">
      <Enumeration>
        <Item name="fsmc" value="1" description="filtered SMC: integrator du/dt = omega, disturbance estimator"/>
        <Item name="smc" value="2" description="classic first-order SMC on s = Cx: u = -(CA x + k s + delta_c sgn s)/CB"/>
        <Item name="boundary_layer" value="3" description="first-order SMC with sat(s/phi) in place of sgn(s)"/>
        <Item name="super_twisting" value="4" description="super-twisting: u = (-CA x - k s - k1 |s|^0.5 sgn s + w)/CB, dw/dt = -k2 sgn s"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Information: initialization, steps, resets"/>
    <Category name="logStatusWarning" description="Warnings: the FMU continues"/>
    <Category name="logStatusError" description="Errors: the call failed"/>
    <Category name="logStatusFatal" description="Fatal errors: the instance is unusable"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" description="control to the plant, held between samples. fsmc: the integrator state (no direct feedthrough); smc, boundary_layer, super_twisting: computed from x at the sample; u0 before the first sample" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="omega" valueReference="1" description="fsmc: switching signal omega = du/dt at the last sample; other laws: (u_k - u_{k-1})/Ts, 0 at the first sample and before it" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="sigma_hat" valueReference="2" description="the law&apos;s sliding variable at the last sample: fsmc: estimated sigma_hat; other laws: s = C (x - x_ref); 0 before the first sample" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="d_hat" valueReference="3" description="fsmc: estimated matched disturbance at the last sample; other laws: 0 (no estimator)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="x[1]" valueReference="4" description="measured plant state 1" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x[2]" valueReference="5" description="measured plant state 2" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x_ref[1]" valueReference="6" description="set point of state 1; the law acts on x - x_ref" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x_ref[2]" valueReference="7" description="set point of state 2; the law acts on x - x_ref" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="A[1,1]" valueReference="8" description="plant model matrix A used by the controller" causality="parameter" variability="fixed" initial="exact">
      <Real start="2"/>
    </ScalarVariable>
    <ScalarVariable name="A[1,2]" valueReference="9" description="plant model matrix A used by the controller" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="A[2,1]" valueReference="10" description="plant model matrix A used by the controller" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="A[2,2]" valueReference="11" description="plant model matrix A used by the controller" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="B[1]" valueReference="12" description="plant input vector B used by the controller" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="B[2]" valueReference="13" description="plant input vector B used by the controller" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="C[1]" valueReference="14" description="surface row vector C: z = C x" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="C[2]" valueReference="15" description="surface row vector C: z = C x" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="lambda" valueReference="16" description="surface slope: sigma = dz/dt + lambda*z" causality="parameter" variability="fixed" initial="exact">
      <Real start="2"/>
    </ScalarVariable>
    <ScalarVariable name="gamma" valueReference="17" description="linear reaching gain on sigma_hat" causality="parameter" variability="fixed" initial="exact">
      <Real start="2"/>
    </ScalarVariable>
    <ScalarVariable name="delta" valueReference="18" description="switching gain (must exceed the perturbation bound |(CAB+lambda*CB)d + CB*dd/dt|)" causality="parameter" variability="fixed" initial="exact">
      <Real start="16.08"/>
    </ScalarVariable>
    <ScalarVariable name="beta" valueReference="19" description="disturbance estimator: linear gain" causality="parameter" variability="fixed" initial="exact">
      <Real start="100"/>
    </ScalarVariable>
    <ScalarVariable name="rho" valueReference="20" description="disturbance estimator: nonlinear gain" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.2"/>
    </ScalarVariable>
    <ScalarVariable name="epsilon" valueReference="21" description="disturbance estimator: smoothing width" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="u0" valueReference="22" description="initial value of the integrator state u" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="law" valueReference="23" description="control law: fsmc = 1 (the only one this C build runs; smc = 2, boundary_layer = 3, super_twisting = 4 are refused at fmi2ExitInitializationMode)" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Law" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="24" description="smc, boundary_layer, super_twisting: linear gain on s = C x" causality="parameter" variability="fixed" initial="exact">
      <Real start="2"/>
    </ScalarVariable>
    <ScalarVariable name="delta_c" valueReference="25" description="smc, boundary_layer: switching gain" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.5"/>
    </ScalarVariable>
    <ScalarVariable name="phi" valueReference="26" description="boundary_layer: width of the boundary layer, sat(s/phi)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="sta_L" valueReference="27" description="super_twisting: perturbation derivative bound L; k1 = 1.5 sqrt(L), k2 = 1.1 L" causality="parameter" variability="fixed" initial="exact">
      <Real start="5"/>
    </ScalarVariable>
    <ScalarVariable name="u_min" valueReference="28" description="actuator limit: u is clamped to [u_min, u_max] and not integrated beyond it (anti-windup)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-1e300"/>
    </ScalarVariable>
    <ScalarVariable name="u_max" valueReference="29" description="actuator limit: u is clamped to [u_min, u_max] and not integrated beyond it (anti-windup)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1e300"/>
    </ScalarVariable>
    <ScalarVariable name="sample_period" valueReference="30" description="the controller&apos;s sample period Ts: it samples at t_start + k*Ts whatever the communication step; 0: every communication step is one sample" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.001"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies="5 6 7 8"/>
      <Unknown index="2" dependencies="5 6 7 8"/>
      <Unknown index="3" dependencies="5 6 7 8"/>
      <Unknown index="4" dependencies="5 6 7 8"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1" dependencies="23" dependenciesKind="constant"/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
