<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="coupling_me_fmu" guid="{a0a0a0a0-0000-4000-8000-000000000046}"
    generationTool="hand-written test FMU (Model Exchange)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="coupling_me_fmu" completedIntegratorStepNotNeeded="true"/>
  <DefaultExperiment startTime="0" stopTime="0.1" tolerance="1e-6"/>
  <ModelVariables>
    <ScalarVariable name="x1" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="v1" valueReference="1" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="a1" valueReference="2" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="F" valueReference="3" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="x2" valueReference="4" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="v2" valueReference="5" causality="local" variability="continuous" initial="calculated"><Real derivative="5"/></ScalarVariable>
    <ScalarVariable name="a2" valueReference="6" causality="local" variability="continuous" initial="calculated"><Real derivative="6"/></ScalarVariable>
    <ScalarVariable name="m2" valueReference="7" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="kc" valueReference="8" causality="parameter" variability="fixed" initial="exact"><Real start="1e5"/></ScalarVariable>
    <ScalarVariable name="dc" valueReference="9" causality="parameter" variability="fixed" initial="exact"><Real start="100"/></ScalarVariable>
    <ScalarVariable name="mc" valueReference="10" causality="parameter" variability="fixed" initial="exact"><Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="x20" valueReference="11" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="4" dependencies="1 2 3 5 6"/><Unknown index="5" dependencies=""/></Outputs>
    <Derivatives><Unknown index="6" dependencies="6"/><Unknown index="7" dependencies="1 2 5 6"/></Derivatives>
    <InitialUnknowns><Unknown index="4"/><Unknown index="5"/><Unknown index="6"/><Unknown index="7"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
