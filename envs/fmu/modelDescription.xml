<?xml version="1.0" encoding="UTF-8"?>
<!-- The cooling plant of envs/COOLING.md as an FMI 2.0 co-simulation FMU (envs/fmu/cooling_fmu.cpp). -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="cooling_plant"
  guid="{6f1c2a3e-5b7d-4e29-9a61-2c0d8e4b7f10}"
  description="A chiller with a discrete supply-temperature set-point feeding two zones through valves (tcrl's cooling benchmark)"
  generationTool="tcrl"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="cooling_plant"
    canHandleVariableCommunicationStepSize="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="s"/>
    <Unit name="degC"/>
    <Unit name="kW"/>
    <Unit name="kWh"/>
    <Unit name="EUR"/>
    <Unit name="EUR/kWh"/>
    <Unit name="K.h"/>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Refused inputs and calls"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="86400" stepSize="900"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="seed" valueReference="1" causality="parameter" variability="fixed" initial="exact" description="Seeds the start temperatures and the load noise">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="setpoint_factor" valueReference="10" causality="input" variability="discrete" description="Supply set-point as a factor of the nominal 10 degC: 0.95, 0.975, 1.0, 1.025 or 1.05">
      <Real start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="valve_1" valueReference="11" causality="input" variability="continuous" description="Valve of site 1 in [-1, 1]: opening (v + 1) / 2">
      <Real start="0.0" min="-1" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="valve_2" valueReference="12" causality="input" variability="continuous" description="Valve of site 2 in [-1, 1]: opening (v + 1) / 2">
      <Real start="0.0" min="-1" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="T_zone_1" valueReference="20" causality="output" variability="continuous" initial="calculated" description="Zone temperature of site 1">
      <Real unit="degC"/>
    </ScalarVariable>
    <ScalarVariable name="T_zone_2" valueReference="21" causality="output" variability="continuous" initial="calculated" description="Zone temperature of site 2">
      <Real unit="degC"/>
    </ScalarVariable>
    <ScalarVariable name="load_1" valueReference="22" causality="output" variability="continuous" initial="calculated" description="Cooling load of site 1 in the coming step">
      <Real unit="kW"/>
    </ScalarVariable>
    <ScalarVariable name="load_2" valueReference="23" causality="output" variability="continuous" initial="calculated" description="Cooling load of site 2 in the coming step">
      <Real unit="kW"/>
    </ScalarVariable>
    <ScalarVariable name="price" valueReference="24" causality="output" variability="discrete" initial="calculated" description="Electricity price in the coming step">
      <Real unit="EUR/kWh"/>
    </ScalarVariable>
    <ScalarVariable name="hour_sin" valueReference="25" causality="output" variability="continuous" initial="calculated" description="sin(2 pi h / 24) of the hour of day h">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="hour_cos" valueReference="26" causality="output" variability="continuous" initial="calculated" description="cos(2 pi h / 24) of the hour of day h">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="P_el" valueReference="27" causality="output" variability="discrete" initial="calculated" description="Electric power of chiller and pumps over the last step">
      <Real unit="kW"/>
    </ScalarVariable>
    <ScalarVariable name="energy" valueReference="28" causality="output" variability="discrete" initial="calculated" description="Electricity used in the last step">
      <Real unit="kWh"/>
    </ScalarVariable>
    <ScalarVariable name="cost" valueReference="29" causality="output" variability="discrete" initial="calculated" description="Cost of the last step's electricity">
      <Real unit="EUR"/>
    </ScalarVariable>
    <ScalarVariable name="violation" valueReference="30" causality="output" variability="discrete" initial="calculated" description="Comfort violation of the last step, both zones">
      <Real unit="K.h"/>
    </ScalarVariable>
    <ScalarVariable name="reward" valueReference="31" causality="output" variability="discrete" initial="calculated" description="The benchmark's reward for the last step: -(cost + 4 EUR/(K.h) * violation)">
      <Real unit="EUR"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
