<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="matrix_names_fmu" guid="{a0a0a0a0-0000-4000-8000-000000000004}"
    generationTool="hand-written test FMU" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="matrix_names_fmu" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="deg"><BaseUnit rad="1" factor="0.017453292519943295"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="A[1,1]" valueReference="0" causality="input" variability="continuous"><Real start="0" unit="deg"/></ScalarVariable>
    <ScalarVariable name="der(x[2,3])" valueReference="1" causality="output" variability="continuous" initial="calculated"><Real unit="deg"/></ScalarVariable>
    <ScalarVariable name="say &quot;hi&quot;, ok" valueReference="2" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="deg"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies="1"/></Outputs>
    <InitialUnknowns><Unknown index="2" dependencies="1 3"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
