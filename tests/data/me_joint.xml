<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="me_joint" guid="{a0a0a0a0-0000-4000-8000-000000000012}"
    generationTool="hand-written test FMU (Model Exchange only)" variableNamingConvention="flat" numberOfEventIndicators="2">
  <ModelExchange modelIdentifier="me_joint" completedIntegratorStepNotNeeded="true" canGetAndSetFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
    <Unit name="N.m/rad"><BaseUnit kg="1" m="2" s="-2" rad="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" tolerance="1e-6"/>
  <ModelVariables>
    <ScalarVariable name="theta_rad" valueReference="0" causality="input" variability="continuous"><Real start="0" unit="rad"/></ScalarVariable>
    <ScalarVariable name="theta_dot_radps" valueReference="1" causality="input" variability="continuous"><Real start="0" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="torque_nm" valueReference="2" causality="output" variability="continuous" initial="calculated"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="q_rad" valueReference="3" causality="output" variability="continuous" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="der(q_rad)" valueReference="9" causality="local" variability="continuous" initial="calculated"><Real unit="rad/s" derivative="4"/></ScalarVariable>
    <ScalarVariable name="c" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N.m.s/rad"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="5" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N.m/rad"/></ScalarVariable>
    <ScalarVariable name="tau" valueReference="6" causality="parameter" variability="fixed" initial="exact"><Real start="0.01" unit="s"/></ScalarVariable>
    <ScalarVariable name="q_lock" valueReference="7" causality="parameter" variability="fixed" initial="exact"><Real start="1e9" unit="rad"/></ScalarVariable>
    <ScalarVariable name="k_lock" valueReference="8" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N.m/rad"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="0" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <ScalarVariable name="n_events" valueReference="1" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="3" dependencies="2 4"/><Unknown index="4" dependencies=""/><Unknown index="11" dependencies=""/><Unknown index="12" dependencies=""/></Outputs>
    <Derivatives><Unknown index="5" dependencies="1 4"/></Derivatives>
    <InitialUnknowns><Unknown index="3"/><Unknown index="4"/><Unknown index="5"/><Unknown index="11"/><Unknown index="12"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
