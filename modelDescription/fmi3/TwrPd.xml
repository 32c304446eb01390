<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="TwrPd" instantiationToken="{c42f40d1-7c72-ff54-db70-3b2da8bbe7b0}" description="PD control of the pitch of the two-wheeled robot (model validation)" version="0.2.0" generationTool="twr-fmi3 0.2.0" author="the twr-fmi developers" copyright="Copyright (c) 2026 the twr-fmi developers" license="MIT OR Apache-2.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="TwrPd" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="RobotPreset">
      <Item name="custom" value="1" description="The parameters M, I_p, l, m, I, r, n_w, g, b as set"/>
      <Item name="table-2-1" value="2" description="Table 2-1: M = 43 kg, I_p = 0.56 kg m2, l = 0.024 m (b = 0)"/>
      <Item name="chapter-4" value="3" description="Chapter 4 body: M = 45 kg, I_p = 1.3 kg m2, l = 0.19 m, Table 2-1 wheels (b = 0)"/>
      <Item name="segway-p133" value="4" description="Chapter 7 platform fitted to Table 7-1: M = 45 kg, I_p = 1.3 kg m2, l = 0.2008 m, Table 2-1 wheels (b = 0)"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events: initialization summary, falls, ends of runs"/>
    <Category name="logStatusWarning" description="Calls that return a warning (fmi2Warning, fmi3Warning), with the reason"/>
    <Category name="logStatusDiscard" description="Steps that return fmi2Discard, with the reason (FMI 3.0 reports a run that ends in a step as terminateSimulation, under logEvents)"/>
    <Category name="logStatusError" description="Calls that return an error (fmi2Error, fmi3Error), with the function, variable and reason"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="5.0" tolerance="1e-8" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="x_dot" valueReference="0" description="Measured horizontal speed (not used by the PD; for uniform wiring)" causality="input" variability="continuous" quantity="Velocity" unit="m/s" start="0.0"/>
    <Float64 name="theta" valueReference="1" description="Measured pitch (plant output theta)" causality="input" variability="continuous" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="theta_dot" valueReference="2" description="Measured pitch rate (plant output theta_dot)" causality="input" variability="continuous" quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    <Float64 name="v_ref" valueReference="3" description="Speed reference (not used by the PD; for uniform wiring)" causality="input" variability="continuous" quantity="Velocity" unit="m/s" start="0.0"/>
    <Float64 name="T" valueReference="4" description="Motor torque T = T_e + kp (theta - theta_e) + kd theta_dot, saturated at +-T_max" causality="output" variability="continuous" initial="calculated" quantity="Torque" unit="N.m"/>
    <Float64 name="theta_e" valueReference="5" description="Equilibrium pitch on the design slope" causality="calculatedParameter" variability="fixed" initial="calculated" quantity="Angle" unit="rad" displayUnit="deg"/>
    <Float64 name="T_e" valueReference="6" description="Holding torque on the design slope" causality="calculatedParameter" variability="fixed" initial="calculated" quantity="Torque" unit="N.m"/>
    <Float64 name="kp" valueReference="7" description="Proportional gain on the pitch error (must exceed the gravity stiffness to balance)" causality="parameter" variability="tunable" initial="exact" quantity="RotationalSpringConstant" unit="N.m/rad" start="30.0"/>
    <Float64 name="kd" valueReference="8" description="Derivative gain on the pitch rate" causality="parameter" variability="tunable" initial="exact" quantity="RotationalDampingConstant" unit="N.m.s/rad" start="5.0"/>
    <Float64 name="design_slope" valueReference="9" description="Slope whose equilibrium is held (&gt; 0 uphill)" causality="parameter" variability="tunable" initial="exact" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="T_max" valueReference="10" description="Torque limit (default not binding)" causality="parameter" variability="tunable" initial="exact" quantity="Torque" unit="N.m" min="5e-324" start="10000.0"/>
    <Enumeration name="preset" valueReference="11" description="Robot parameters: custom (the values below) or a named preset" causality="parameter" variability="fixed" initial="exact" declaredType="RobotPreset" start="1"/>
    <Float64 name="M" valueReference="12" description="Body mass" causality="parameter" variability="fixed" initial="exact" quantity="Mass" unit="kg" min="5e-324" start="43.0"/>
    <Float64 name="I_p" valueReference="13" description="Body pitch inertia about its centre of mass" causality="parameter" variability="fixed" initial="exact" quantity="MomentOfInertia" unit="kg.m2" min="5e-324" start="0.56"/>
    <Float64 name="l" valueReference="14" description="Axle to body centre of mass" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="5e-324" start="0.024"/>
    <Float64 name="m" valueReference="15" description="Mass of one wheel" causality="parameter" variability="fixed" initial="exact" quantity="Mass" unit="kg" min="5e-324" start="2.77"/>
    <Float64 name="I" valueReference="16" description="Spin inertia of one wheel" causality="parameter" variability="fixed" initial="exact" quantity="MomentOfInertia" unit="kg.m2" min="5e-324" start="0.0891"/>
    <Float64 name="r" valueReference="17" description="Wheel radius" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="5e-324" start="0.196"/>
    <Int32 name="n_w" valueReference="18" description="Number of wheels" causality="parameter" variability="fixed" initial="exact" min="1" start="2"/>
    <Float64 name="g" valueReference="19" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact" quantity="Acceleration" unit="m/s2" min="5e-324" start="9.81"/>
    <Float64 name="b" valueReference="20" description="Viscous friction between body and wheels (total); the Table 2-1 motors have 0.0584" causality="parameter" variability="fixed" initial="exact" quantity="RotationalDampingConstant" unit="N.m.s/rad" min="0.0" start="0.0"/>
    <Int32 name="preset_item" valueReference="21" description="Robot parameters as an Integer (Integer twin of `preset`, for importers without Enumerations; 0: as `preset`; 1: custom; 2: table-2-1; 3: chapter-4; 4: segway-p133)" causality="parameter" variability="fixed" initial="exact" min="0" max="4" start="0"/>
    <Float64 name="sample_period" valueReference="22" description="Real-time loop: period of the controller&apos;s samples (0: every communication point); the output holds between samples" causality="parameter" variability="fixed" initial="exact" quantity="Time" unit="s" min="0.0" start="0.0"/>
    <Float64 name="computation_delay" valueReference="23" description="Real-time loop: time from a sample to its torque on the output, &lt;= sample_period (0: at once)" causality="parameter" variability="fixed" initial="exact" quantity="Time" unit="s" min="0.0" start="0.0"/>
    <Float64 name="time" valueReference="24" description="Simulation time" causality="independent" variability="continuous" quantity="Time" unit="s"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies="1 2" dependenciesKind="dependent dependent"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
  </ModelStructure>
</fmiModelDescription>
