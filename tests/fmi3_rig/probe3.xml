<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Probe3" instantiationToken="{probe3}" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="probe3" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent"/>
    <Float64 name="y" valueReference="1" causality="output"/>
    <Float64 name="mode" valueReference="2" causality="parameter" variability="fixed" start="0"/>
    <Float64 name="x" valueReference="3" causality="input" start="1 2 3">
      <Dimension start="3"/>
    </Float64>
    <Float64 name="echo" valueReference="4" causality="output">
      <Dimension start="3"/>
    </Float64>
    <Float64 name="z" valueReference="5" causality="input">
      <Dimension start="2"/>
    </Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="4" dependencies="3"/>
  </ModelStructure>
</fmiModelDescription>
