<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="TwrDrive" instantiationToken="{dd9fe46f-eb52-654d-3089-5b34ca45d556}" description="The two wheel motors of the two-wheeled robot with their drivers and gearbox (current loop, limits, back-EMF, supply, power)" version="0.2.0" generationTool="twr-fmi3 0.2.0" author="the twr-fmi developers" copyright="Copyright (c) 2026 the twr-fmi developers" license="MIT OR Apache-2.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="TwrDrive" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false"/>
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
    <Float64 name="T_command" valueReference="0" description="Total wheel torque asked of the drive (a controller&apos;s T), &gt; 0 forward; each motor is asked for half" causality="input" variability="continuous" quantity="Torque" unit="N.m" start="0.0"/>
    <Float64 name="T_turn_command" valueReference="1" description="Right minus left wheel torque asked (0 for planar motion; a yaw controller&apos;s)" causality="input" variability="continuous" quantity="Torque" unit="N.m" start="0.0"/>
    <Float64 name="omega_left" valueReference="2" description="Left wheel rate relative to the body, phi_dot - theta_dot (plant output omega_rel)" causality="input" variability="continuous" quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    <Float64 name="omega_right" valueReference="3" description="Right wheel rate relative to the body, phi_dot - theta_dot (plant output omega_rel)" causality="input" variability="continuous" quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    <Float64 name="T" valueReference="4" description="Total wheel torque T_left + T_right (to the plant&apos;s T)" causality="output" variability="continuous" initial="calculated" quantity="Torque" unit="N.m"/>
    <Float64 name="T_left" valueReference="5" description="Torque of the left motor on its wheel, after the gearbox and friction" causality="output" variability="continuous" initial="calculated" quantity="Torque" unit="N.m"/>
    <Float64 name="T_right" valueReference="6" description="Torque of the right motor on its wheel, after the gearbox and friction" causality="output" variability="continuous" initial="calculated" quantity="Torque" unit="N.m"/>
    <Float64 name="i_left" valueReference="7" description="Current of the left motor" causality="output" variability="continuous" initial="calculated" quantity="ElectricCurrent" unit="A"/>
    <Float64 name="i_right" valueReference="8" description="Current of the right motor" causality="output" variability="continuous" initial="calculated" quantity="ElectricCurrent" unit="A"/>
    <Float64 name="V_left" valueReference="9" description="Terminal voltage of the left motor R i + k_e gear omega" causality="output" variability="continuous" initial="calculated" quantity="ElectricPotential" unit="V"/>
    <Float64 name="V_right" valueReference="10" description="Terminal voltage of the right motor R i + k_e gear omega" causality="output" variability="continuous" initial="calculated" quantity="ElectricPotential" unit="V"/>
    <Float64 name="P_electric" valueReference="11" description="Electrical power drawn by both motors, sum of V i (&lt; 0 regenerating)" causality="output" variability="continuous" initial="calculated" quantity="Power" unit="W"/>
    <Float64 name="E_electric" valueReference="12" description="Electrical energy drawn since the start (the integral of P_electric, rectangle rule per step)" causality="output" variability="continuous" initial="calculated" quantity="Energy" unit="J"/>
    <Float64 name="k_t" valueReference="13" description="Torque constant at the motor shaft (Table 2-1: 0.1911)" causality="parameter" variability="fixed" initial="exact" unit="N.m/A" min="5e-324" start="0.1911"/>
    <Float64 name="friction" valueReference="14" description="Viscous friction of each motor at its wheel (Table 2-1: 0.0292; 0: none)" causality="parameter" variability="tunable" initial="exact" quantity="RotationalDampingConstant" unit="N.m.s/rad" min="0.0" start="0.0292"/>
    <Float64 name="i_max" valueReference="15" description="Current limit of each driver (Table 2-1: 5)" causality="parameter" variability="tunable" initial="exact" quantity="ElectricCurrent" unit="A" min="5e-324" start="5.0"/>
    <Float64 name="gear" valueReference="16" description="Gear ratio motor to wheel" causality="parameter" variability="fixed" initial="exact" unit="1" min="5e-324" start="1.0"/>
    <Float64 name="efficiency" valueReference="17" description="Gearbox efficiency, both ways (wheel torque = efficiency gear k_t i)" causality="parameter" variability="fixed" initial="exact" unit="1" min="5e-324" max="1.0" start="1.0"/>
    <Float64 name="current_time_constant" valueReference="18" description="Time constant of the current loop, first order (bandwidth 1/tau; 0: the current follows at once)" causality="parameter" variability="fixed" initial="exact" quantity="Time" unit="s" min="0.0" start="0.0"/>
    <Float64 name="k_e" valueReference="19" description="Back-EMF constant at the motor shaft" causality="parameter" variability="fixed" initial="exact" unit="V.s/rad" min="0.0" start="0.1911"/>
    <Float64 name="resistance" valueReference="20" description="Winding resistance of each motor" causality="parameter" variability="fixed" initial="exact" quantity="Resistance" unit="Ohm" min="5e-324" start="0.5"/>
    <Float64 name="V_supply" valueReference="21" description="Supply voltage of the drivers: |R i + k_e gear omega| &lt;= V_supply" causality="parameter" variability="tunable" initial="exact" quantity="ElectricPotential" unit="V" min="5e-324" start="10000.0"/>
    <Float64 name="time" valueReference="22" description="Simulation time" causality="independent" variability="continuous" quantity="Time" unit="s"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies="0 1 2 3" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="5" dependencies="0 1 2 3" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="6" dependencies="0 1 2 3" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="7" dependencies="0 1 2 3" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="8" dependencies="0 1 2 3" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="9" dependencies="0 1 2 3" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="10" dependencies="0 1 2 3" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="11" dependencies="0 1 2 3" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="12" dependencies=""/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
  </ModelStructure>
</fmiModelDescription>
