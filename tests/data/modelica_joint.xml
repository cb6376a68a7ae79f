<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="modelica_joint" guid="{a0a0a0a0-0000-4000-8000-000000000011}"
    generationTool="hand-written test FMU (Modelica unit spellings)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="modelica_joint" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
    <Unit name="N.m/rad"><BaseUnit kg="1" m="2" s="-2" rad="-1"/></Unit>
    <Unit name="degC"><BaseUnit K="1" offset="273.15"/></Unit>
    <Unit name="K"><BaseUnit K="1"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="theta_rad" valueReference="0" causality="input" variability="continuous"><Real start="0" unit="rad" displayUnit="deg"/></ScalarVariable>
    <ScalarVariable name="theta_dot_radps" valueReference="1" causality="input" variability="continuous"><Real start="0" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="torque_nm" valueReference="2" causality="output" variability="continuous" initial="calculated"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="c" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N.m.s/rad"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N.m/rad"/></ScalarVariable>
    <ScalarVariable name="oil_temperature" valueReference="5" causality="parameter" variability="fixed" initial="exact"><Real start="20" unit="degC"/></ScalarVariable>
    <ScalarVariable name="oil_temperature_out" valueReference="6" causality="output" variability="continuous" initial="calculated"><Real unit="degC"/></ScalarVariable>
    <ScalarVariable name="ambient" valueReference="7" causality="input" variability="continuous"><Real start="293.15" unit="K"/></ScalarVariable>
    <ScalarVariable name="ambient_out" valueReference="8" causality="output" variability="continuous" initial="calculated"><Real unit="K"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="3" dependencies="1 2"/><Unknown index="7" dependencies=""/><Unknown index="9" dependencies="8"/></Outputs>
    <InitialUnknowns><Unknown index="3" dependencies="1 2 4 5"/><Unknown index="7" dependencies="6"/><Unknown index="9" dependencies="8"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
