<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="limiter_fmu" guid="{a0a0a0a0-0000-4000-8000-000000000043}"
    generationTool="hand-written test FMU" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="limiter_fmu" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="r" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="gain" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="lo" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Real start="-1e300"/></ScalarVariable>
    <ScalarVariable name="hi" valueReference="5" causality="parameter" variability="fixed" initial="exact"><Real start="1e300"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="3" dependencies="1 2"/></Outputs>
    <InitialUnknowns><Unknown index="3" dependencies="1 2 4 5 6"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
