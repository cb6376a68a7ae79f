<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="cubic_joint" guid="{a0a0a0a0-0000-4000-8000-000000000007}"
    generationTool="hand-written test FMU" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="cubic_joint" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="theta_rad" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="theta_dot_radps" valueReference="1" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="torque_nm" valueReference="2" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="c_nms_per_rad" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Real start="5000"/></ScalarVariable>
    <ScalarVariable name="k_nm_per_rad" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Real start="20000"/></ScalarVariable>
    <ScalarVariable name="c3_nms3_per_rad3" valueReference="5" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="3" dependencies=""/></Outputs>
    <InitialUnknowns><Unknown index="3" dependencies="1 2 4 5 6"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
