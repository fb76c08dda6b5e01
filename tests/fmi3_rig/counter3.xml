<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Counter3" instantiationToken="{counter3}" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="counter3" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent"/>
    <Int64 name="n" valueReference="1" causality="output"/>
    <Boolean name="odd" valueReference="2" causality="output"/>
    <Int64 name="n0" valueReference="3" causality="parameter" variability="fixed" start="9007199254740993"/>
    <Int64 name="stride" valueReference="4" causality="parameter" variability="fixed" start="2"/>
    <Int64 name="m" valueReference="5" causality="input" start="0"/>
    <Boolean name="flag" valueReference="6" causality="input" start="false"/>
    <Int64 name="m_seen" valueReference="7" causality="output"/>
    <Boolean name="flag_seen" valueReference="8" causality="output"/>
    <Int64 name="gap" valueReference="9" causality="output"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="7" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="9" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
