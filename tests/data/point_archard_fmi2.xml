<?xml version="1.0" encoding="UTF-8"?>
<!-- modelDescription.xml of the test FMU point_archard_fmi2.c (same GUID as the C code) -->
<fmiModelDescription fmiVersion="2.0" modelName="point_archard"
  description="One-point Archard wear with thermally softened hardness (archard_thermal's law), scalar FMI 2.0 interface for the tests"
  guid="{b3a7e1c2-5d4f-4e8a-9c61-2f0d7a9e4b13}" generationTool="tribosim tests (hand-written)"
  variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="point_archard" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="false"
    providesDirectionalDerivative="false" canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/></Unit>
    <Unit name="K"><BaseUnit K="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="errors: rejected inputs, Y(T) &lt;= 0, illegal calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="0.5" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="contact_pressure" valueReference="0" causality="input"
      description="contact pressure (compression positive; p &lt;= 0: no wear)">
      <Real unit="Pa" start="0"/></ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="slip_velocity" valueReference="1" causality="input"
      description="slip velocity (sign ignored)">
      <Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="friction" valueReference="2" causality="input"
      description="friction coefficient">
      <Real unit="1" start="0.25" min="0"/></ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="temperature" valueReference="3" causality="input"
      description="contact temperature">
      <Real unit="K" start="293.15" min="0"/></ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="wear_depth" valueReference="4" causality="output"
      variability="continuous" initial="exact"
      description="wear depth (recession), integrated by fmi2DoStep as wear_depth += wear_rate dt">
      <Real unit="m" start="0"/></ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="wear_rate" valueReference="5" causality="output"
      variability="continuous" initial="calculated"
      description="wear rate at the current inputs">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="k_wear" valueReference="6" causality="parameter" variability="fixed"
      initial="exact" description="friction-independent wear coefficient k''">
      <Real unit="1" start="0.05" min="0" max="1"/></ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="m_mu" valueReference="7" causality="parameter" variability="fixed"
      initial="exact" description="friction exponent m of k' = k'' mu^m">
      <Real unit="1" start="4.5" min="0" max="10"/></ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="alpha" valueReference="8" causality="parameter" variability="fixed"
      initial="exact" description="pressure exponent alpha">
      <Real unit="1" start="1" min="0" max="5"/></ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="beta" valueReference="9" causality="parameter" variability="fixed"
      initial="exact" description="speed exponent beta">
      <Real unit="1" start="1" min="0" max="5"/></ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="gamma" valueReference="10" causality="parameter" variability="fixed"
      initial="exact" description="hardness exponent gamma">
      <Real unit="1" start="1" min="0" max="5"/></ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="Y_c" valueReference="11" causality="parameter" variability="fixed"
      initial="exact" description="centre yield strength Y_c of Y(T)">
      <Real unit="Pa" start="146000000" min="0"/></ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="Y_m" valueReference="12" causality="parameter" variability="fixed"
      initial="exact" description="yield strength amplitude Y_m of Y(T)">
      <Real unit="Pa" start="132000000" min="0"/></ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="T_c" valueReference="13" causality="parameter" variability="fixed"
      initial="exact" description="softening temperature T_c of Y(T)">
      <Real unit="K" start="457" min="0"/></ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="dT0" valueReference="14" causality="parameter" variability="fixed"
      initial="exact" description="softening width dT0 of Y(T)">
      <Real unit="K" start="30.5" min="1e-06"/></ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="n_hard" valueReference="15" causality="parameter" variability="fixed"
      initial="exact" description="strain-hardening exponent n of H = 3 Y 0.1^-n">
      <Real unit="1" start="0.05" min="0" max="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies="1 2 3 4"
        dependenciesKind="dependent dependent dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="6" dependencies="1 2 3 4 7 8 9 10 11 12 13 14 15 16"
        dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
