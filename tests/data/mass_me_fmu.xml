<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="mass_me_fmu" guid="{a0a0a0a0-0000-4000-8000-000000000045}"
    generationTool="hand-written test FMU (Model Exchange)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="mass_me_fmu" completedIntegratorStepNotNeeded="true"/>
  <DefaultExperiment startTime="0" stopTime="0.1" tolerance="1e-6"/>
  <ModelVariables>
    <ScalarVariable name="F" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="v" valueReference="2" causality="output" variability="continuous" initial="calculated"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="a" valueReference="3" causality="output" variability="continuous" initial="calculated"><Real derivative="3"/></ScalarVariable>
    <ScalarVariable name="m" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="5" causality="parameter" variability="fixed" initial="exact"><Real start="100"/></ScalarVariable>
    <ScalarVariable name="x0" valueReference="6" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies=""/><Unknown index="3" dependencies=""/><Unknown index="4" dependencies="1 2"/></Outputs>
    <Derivatives><Unknown index="3" dependencies="3"/><Unknown index="4" dependencies="1 2"/></Derivatives>
    <InitialUnknowns><Unknown index="2"/><Unknown index="3"/><Unknown index="4"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
