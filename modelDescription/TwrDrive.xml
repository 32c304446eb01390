<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TwrDrive" guid="{c35499db-7d0a-0cb8-bef7-4c123db2ee40}" description="The two wheel motors of the two-wheeled robot with their drivers and gearbox (current loop, limits, back-EMF, supply, power)" version="0.2.0" generationTool="twr-fmi2 0.2.0" author="the twr-fmi developers" copyright="Copyright (c) 2026 the twr-fmi developers" license="MIT OR Apache-2.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="TwrDrive" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="A">
      <BaseUnit A="1"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/A">
      <BaseUnit kg="1" m="2" s="-2" A="-1"/>
    </Unit>
    <Unit name="Ohm">
      <BaseUnit kg="1" m="2" s="-3" A="-2"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="V.s/rad">
      <BaseUnit kg="1" m="2" s="-2" A="-1" rad="-1"/>
    </Unit>
    <Unit name="W">
      <BaseUnit kg="1" m="2" s="-3"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events: initialization summary, falls, ends of runs"/>
    <Category name="logStatusWarning" description="Calls that return a warning (fmi2Warning, fmi3Warning), with the reason"/>
    <Category name="logStatusDiscard" description="Steps that return fmi2Discard, with the reason (FMI 3.0 reports a run that ends in a step as terminateSimulation, under logEvents)"/>
    <Category name="logStatusError" description="Calls that return an error (fmi2Error, fmi3Error), with the function, variable and reason"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="10.0" tolerance="1e-8" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="T_command" valueReference="0" description="Total wheel torque asked of the drive (a controller&apos;s T), &gt; 0 forward; each motor is asked for half" causality="input" variability="continuous">
      <Real quantity="Torque" unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="T_turn_command" valueReference="1" description="Right minus left wheel torque asked (0 for planar motion; a yaw controller&apos;s)" causality="input" variability="continuous">
      <Real quantity="Torque" unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_left" valueReference="2" description="Left wheel rate relative to the body, phi_dot - theta_dot (plant output omega_rel)" causality="input" variability="continuous">
      <Real quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_right" valueReference="3" description="Right wheel rate relative to the body, phi_dot - theta_dot (plant output omega_rel)" causality="input" variability="continuous">
      <Real quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="T" valueReference="4" description="Total wheel torque T_left + T_right (to the plant&apos;s T)" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Torque" unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="T_left" valueReference="5" description="Torque of the left motor on its wheel, after the gearbox and friction" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Torque" unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="T_right" valueReference="6" description="Torque of the right motor on its wheel, after the gearbox and friction" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Torque" unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="i_left" valueReference="7" description="Current of the left motor" causality="output" variability="continuous" initial="calculated">
      <Real quantity="ElectricCurrent" unit="A"/>
    </ScalarVariable>
    <ScalarVariable name="i_right" valueReference="8" description="Current of the right motor" causality="output" variability="continuous" initial="calculated">
      <Real quantity="ElectricCurrent" unit="A"/>
    </ScalarVariable>
    <ScalarVariable name="V_left" valueReference="9" description="Terminal voltage of the left motor R i + k_e gear omega" causality="output" variability="continuous" initial="calculated">
      <Real quantity="ElectricPotential" unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="V_right" valueReference="10" description="Terminal voltage of the right motor R i + k_e gear omega" causality="output" variability="continuous" initial="calculated">
      <Real quantity="ElectricPotential" unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="P_electric" valueReference="11" description="Electrical power drawn by both motors, sum of V i (&lt; 0 regenerating)" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Power" unit="W"/>
    </ScalarVariable>
    <ScalarVariable name="E_electric" valueReference="12" description="Electrical energy drawn since the start (the integral of P_electric, rectangle rule per step)" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Energy" unit="J"/>
    </ScalarVariable>
    <ScalarVariable name="k_t" valueReference="13" description="Torque constant at the motor shaft (Table 2-1: 0.1911)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/A" min="5e-324" start="0.1911"/>
    </ScalarVariable>
    <ScalarVariable name="friction" valueReference="14" description="Viscous friction of each motor at its wheel (Table 2-1: 0.0292; 0: none)" causality="parameter" variability="tunable" initial="exact">
      <Real quantity="RotationalDampingConstant" unit="N.m.s/rad" min="0.0" start="0.0292"/>
    </ScalarVariable>
    <ScalarVariable name="i_max" valueReference="15" description="Current limit of each driver (Table 2-1: 5)" causality="parameter" variability="tunable" initial="exact">
      <Real quantity="ElectricCurrent" unit="A" min="5e-324" start="5.0"/>
    </ScalarVariable>
    <ScalarVariable name="gear" valueReference="16" description="Gear ratio motor to wheel" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="5e-324" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="efficiency" valueReference="17" description="Gearbox efficiency, both ways (wheel torque = efficiency gear k_t i)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="5e-324" max="1.0" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="current_time_constant" valueReference="18" description="Time constant of the current loop, first order (bandwidth 1/tau; 0: the current follows at once)" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Time" unit="s" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="k_e" valueReference="19" description="Back-EMF constant at the motor shaft" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V.s/rad" min="0.0" start="0.1911"/>
    </ScalarVariable>
    <ScalarVariable name="resistance" valueReference="20" description="Winding resistance of each motor" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Resistance" unit="Ohm" min="5e-324" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="V_supply" valueReference="21" description="Supply voltage of the drivers: |R i + k_e gear omega| &lt;= V_supply" causality="parameter" variability="tunable" initial="exact">
      <Real quantity="ElectricPotential" unit="V" min="5e-324" start="10000.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="1 2 3 4" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="6" dependencies="1 2 3 4" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="7" dependencies="1 2 3 4" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="8" dependencies="1 2 3 4" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="9" dependencies="1 2 3 4" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="10" dependencies="1 2 3 4" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="11" dependencies="1 2 3 4" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="12" dependencies="1 2 3 4" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="13" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
