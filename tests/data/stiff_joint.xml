<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="stiff_joint" guid="{a0a0a0a0-0000-4000-8000-000000000016}"
    generationTool="hand-written test FMU" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="stiff_joint" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="theta_rad" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="theta_dot_radps" valueReference="1" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="torque_nm" valueReference="2" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="c_nms_per_rad" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Real start="5000"/></ScalarVariable>
    <ScalarVariable name="k_nm_per_rad" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Real start="20000"/></ScalarVariable>
    <ScalarVariable name="tau_s" valueReference="5" causality="parameter" variability="fixed" initial="exact"><Real start="0.00045"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="3" dependencies=""/></Outputs>
  </ModelStructure>
</fmiModelDescription>
