<?xml version="1.0" encoding="UTF-8"?>
<!-- A heat-pump-heated zone driven by a weather file (envs/fmu/zone_fmu.cpp, envs/fmu/ZONE.md). -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="zone_heat_pump"
  guid="{3d0b8e52-7a41-4c6f-b1d9-5e27a90c4f83}"
  description="One zone with a floor slab, heated by a modulating air-to-water heat pump; weather, price and occupancy are inputs"
  generationTool="tcrl"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="zone_heat_pump"
    canHandleVariableCommunicationStepSize="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="s"/>
    <Unit name="degC"/>
    <Unit name="W"/>
    <Unit name="W/m2"/>
    <Unit name="kWh"/>
    <Unit name="EUR"/>
    <Unit name="EUR/kWh"/>
    <Unit name="K.h"/>
    <Unit name="h"/>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Refused inputs and calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="86400" stepSize="900"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="T_zone_start" valueReference="1" causality="parameter" variability="fixed" initial="exact" description="The zone's air temperature at initialisation">
      <Real unit="degC" start="20.5"/>
    </ScalarVariable>
    <ScalarVariable name="T_slab_start" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="The floor slab's temperature at initialisation">
      <Real unit="degC" start="21.0"/>
    </ScalarVariable>
    <ScalarVariable name="u_hp" valueReference="10" causality="input" variability="continuous" description="Heat pump modulation, 0 (off) to 1 (6 kW thermal)">
      <Real start="0.0" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="T_out" valueReference="11" causality="input" variability="continuous" description="Outdoor air temperature">
      <Real unit="degC" start="5.0"/>
    </ScalarVariable>
    <ScalarVariable name="solar" valueReference="12" causality="input" variability="continuous" description="Solar irradiance on the glazing">
      <Real unit="W/m2" start="0.0" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="price" valueReference="13" causality="input" variability="discrete" description="Electricity price">
      <Real unit="EUR/kWh" start="0.25" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="occupied" valueReference="14" causality="input" variability="discrete" description="1 while the zone is occupied (comfort band 20-23 degC), else 0 (17-26 degC)">
      <Real start="0.0" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="T_zone" valueReference="20" causality="output" variability="continuous" initial="calculated" description="Zone air temperature">
      <Real unit="degC"/>
    </ScalarVariable>
    <ScalarVariable name="T_slab" valueReference="21" causality="output" variability="continuous" initial="calculated" description="Floor slab temperature">
      <Real unit="degC"/>
    </ScalarVariable>
    <ScalarVariable name="P_el" valueReference="22" causality="output" variability="continuous" initial="calculated" description="Heat pump electric power over the last step">
      <Real unit="W" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Q_hp" valueReference="23" causality="output" variability="continuous" initial="calculated" description="Heat pump thermal power over the last step">
      <Real unit="W" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="cost" valueReference="24" causality="output" variability="continuous" initial="calculated" description="Electricity cost of the last step">
      <Real unit="EUR" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="discomfort" valueReference="25" causality="output" variability="continuous" initial="calculated" description="Kelvin-hours outside the comfort band over the last step">
      <Real unit="K.h" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="energy" valueReference="26" causality="output" variability="continuous" initial="calculated" description="Electric energy of the last step">
      <Real unit="kWh" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="hour" valueReference="27" causality="output" variability="continuous" initial="calculated" description="Hour of the day of the simulation time">
      <Real unit="h" min="0" max="24"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
