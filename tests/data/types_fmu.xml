<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="types_fmu" guid="{a0a0a0a0-0000-4000-8000-000000000001}"
    generationTool="hand-written test FMU" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="types_fmu" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <SimpleType name="Phase"><Enumeration><Item name="one" value="1"/><Item name="two" value="2"/><Item name="three" value="3"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="count" valueReference="0" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <ScalarVariable name="phase" valueReference="1" causality="output" variability="discrete" initial="calculated"><Enumeration declaredType="Phase"/></ScalarVariable>
    <ScalarVariable name="n_in" valueReference="2" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="odd" valueReference="0" causality="output" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>
    <ScalarVariable name="b_in" valueReference="1" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="0" causality="parameter" variability="fixed" initial="exact"><String start="a,&quot;b&quot;"/></ScalarVariable>
    <ScalarVariable name="label_out" valueReference="1" causality="output" variability="discrete" initial="calculated"><String/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1"/><Unknown index="3"/><Unknown index="4"/><Unknown index="6"/><Unknown index="9"/></Outputs>
    <InitialUnknowns><Unknown index="1"/><Unknown index="3"/><Unknown index="4"/><Unknown index="6"/><Unknown index="9"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
