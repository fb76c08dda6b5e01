<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="FSMC3_Scalar" instantiationToken="{7d3c1f4e-3a0b-4c55-9f3e-fsmc3-scalar-v1}" description="FMI 3.0 test rig: the sampled FSMC law (n = 2) in C" generationTool="tests/fmi3_rig (written with fsmc3.c and layout.h)" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="FSMC3_Scalar" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Time" quantity="Time" unit="s"/>
    <EnumerationType name="Law" description="the control law the controller runs">
      <Item name="fsmc" value="1" description="filtered sliding mode controller"/>
      <Item name="smc" value="2" description="classic first-order SMC (not in this test rig)"/>
      <Item name="boundary_layer" value="3" description="SMC with a boundary layer (not in this test rig)"/>
      <Item name="super_twisting" value="4" description="super-twisting (not in this test rig)"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Information: initialization, samples, resets"/>
    <Category name="logStatusWarning" description="Warnings: the FMU continues"/>
    <Category name="logStatusError" description="Errors: the call failed"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" description="simulation time" causality="independent" declaredType="Time"/>
    <Float64 name="u" valueReference="1" description="control to the plant, held between samples (fsmc: the integrator state)" causality="output" variability="continuous"/>
    <Float64 name="omega" valueReference="2" description="switching signal du/dt at the last sample" causality="output" variability="continuous"/>
    <Float64 name="sigma_hat" valueReference="3" description="estimated sliding variable at the last sample" causality="output" variability="continuous"/>
    <Float64 name="d_hat" valueReference="4" description="estimated matched disturbance at the last sample" causality="output" variability="continuous"/>
    <Float64 name="x[1]" valueReference="5" description="measured plant state 1" causality="input" variability="continuous" start="0"/>
    <Float64 name="x[2]" valueReference="6" description="measured plant state 2" causality="input" variability="continuous" start="0"/>
    <Float64 name="x_ref[1]" valueReference="7" description="set point; the law acts on x - x_ref 1" causality="input" variability="continuous" start="0"/>
    <Float64 name="x_ref[2]" valueReference="8" description="set point; the law acts on x - x_ref 2" causality="input" variability="continuous" start="0"/>
    <Float64 name="A[1,1]" valueReference="9" description="plant model matrix A (1,1)" causality="parameter" variability="fixed" start="2"/>
    <Float64 name="A[1,2]" valueReference="10" description="plant model matrix A (1,2)" causality="parameter" variability="fixed" start="0"/>
    <Float64 name="A[2,1]" valueReference="11" description="plant model matrix A (2,1)" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="A[2,2]" valueReference="12" description="plant model matrix A (2,2)" causality="parameter" variability="fixed" start="0"/>
    <Float64 name="B[1]" valueReference="13" description="plant input vector B 1" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="B[2]" valueReference="14" description="plant input vector B 2" causality="parameter" variability="fixed" start="0"/>
    <Float64 name="C[1]" valueReference="15" description="surface row vector C: z = C x 1" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="C[2]" valueReference="16" description="surface row vector C: z = C x 2" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="lambda" valueReference="17" description="surface slope: sigma = dz/dt + lambda*z" causality="parameter" variability="fixed" start="2"/>
    <Float64 name="gamma" valueReference="18" description="linear reaching gain on sigma_hat" causality="parameter" variability="fixed" start="2"/>
    <Float64 name="delta" valueReference="19" description="switching gain" causality="parameter" variability="fixed" start="16.08"/>
    <Float64 name="beta" valueReference="20" description="disturbance estimator: linear gain" causality="parameter" variability="fixed" start="100"/>
    <Float64 name="rho" valueReference="21" description="disturbance estimator: nonlinear gain" causality="parameter" variability="fixed" start="1.2"/>
    <Float64 name="epsilon" valueReference="22" description="disturbance estimator: smoothing width" causality="parameter" variability="fixed" start="0.5"/>
    <Float64 name="u0" valueReference="23" description="initial value of the integrator state u" causality="parameter" variability="fixed" start="0"/>
    <Enumeration name="law" valueReference="24" description="control law (this rig: fsmc only)" causality="parameter" variability="fixed" declaredType="Law" start="1"/>
    <Float64 name="u_min" valueReference="25" description="actuator limit" causality="parameter" variability="fixed" start="-1e+300"/>
    <Float64 name="u_max" valueReference="26" description="actuator limit" causality="parameter" variability="fixed" start="1e+300"/>
    <Float64 name="sample_period" valueReference="27" description="the controller's sample period Ts (0: every communication step is one sample)" causality="parameter" variability="fixed" declaredType="Time" start="0.001"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="5 6 7 8"/>
    <Output valueReference="2" dependencies="5 6 7 8"/>
    <Output valueReference="3" dependencies="5 6 7 8"/>
    <Output valueReference="4" dependencies="5 6 7 8"/>
    <InitialUnknown valueReference="1" dependencies="23"/>
    <InitialUnknown valueReference="2" dependencies=""/>
    <InitialUnknown valueReference="3" dependencies=""/>
    <InitialUnknown valueReference="4" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
