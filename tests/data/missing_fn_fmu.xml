<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="missing_fn_fmu" guid="{a0a0a0a0-0000-4000-8000-000000000015}"
    generationTool="hand-written test FMU" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="missing_fn_fmu"/>
  <ModelVariables>
    <ScalarVariable name="u_rad" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>
