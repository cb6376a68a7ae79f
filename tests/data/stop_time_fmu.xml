<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="stop_time_fmu" guid="{a0a0a0a0-0000-4000-8000-00000000005a}"
    generationTool="hand-written test FMU" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="stop_time_fmu" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="1"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="1" causality="output" variability="discrete" initial="exact"><Real start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies=""/><Unknown index="2" dependencies=""/></Outputs>
  </ModelStructure>
</fmiModelDescription>
