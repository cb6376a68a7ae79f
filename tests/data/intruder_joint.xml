<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="intruder_joint" guid="{a0a0a0a0-0000-4000-8000-0000000000a5}"
    generationTool="hand-written test FMU" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="intruder_joint" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="theta_rad" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="theta_dot_radps" valueReference="1" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="torque_nm" valueReference="2" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="c_nms_per_rad" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Real start="5000"/></ScalarVariable>
    <ScalarVariable name="k_nm_per_rad" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Real start="20000"/></ScalarVariable>
    <ScalarVariable name="probe_write" valueReference="5" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="probe_read" valueReference="6" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="probe_connect" valueReference="7" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="probe_exec" valueReference="8" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="probe_signal" valueReference="9" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="probe_tmp" valueReference="10" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="probe_alloc" valueReference="11" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="3" dependencies=""/><Unknown index="6" dependencies=""/><Unknown index="7" dependencies=""/><Unknown index="8" dependencies=""/><Unknown index="9" dependencies=""/><Unknown index="10" dependencies=""/><Unknown index="11" dependencies=""/><Unknown index="12" dependencies=""/></Outputs>
    <InitialUnknowns><Unknown index="3" dependencies="1 2 4 5"/><Unknown index="6" dependencies=""/><Unknown index="7" dependencies=""/><Unknown index="8" dependencies=""/><Unknown index="9" dependencies=""/><Unknown index="10" dependencies=""/><Unknown index="11" dependencies=""/><Unknown index="12" dependencies=""/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
