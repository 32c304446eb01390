<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="TwrBaseline" instantiationToken="{66f5e09e-be8f-0529-ecdf-b8e6e2ca51f2}" description="Baseline LQR with integral of the speed error for the two-wheeled robot" version="0.2.0" generationTool="twr-fmi3 0.2.0" author="the twr-fmi developers" copyright="Copyright (c) 2026 the twr-fmi developers" license="MIT OR Apache-2.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="TwrBaseline" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/m">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="N.s">
      <BaseUnit kg="1" m="1" s="-1"/>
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
  <DefaultExperiment startTime="0.0" stopTime="10.0" tolerance="1e-8" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="x_dot" valueReference="0" description="Measured horizontal speed (plant output x_dot)" causality="input" variability="continuous" quantity="Velocity" unit="m/s" start="0.0"/>
    <Float64 name="theta" valueReference="1" description="Measured pitch (plant output theta)" causality="input" variability="continuous" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="theta_dot" valueReference="2" description="Measured pitch rate (plant output theta_dot)" causality="input" variability="continuous" quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    <Float64 name="v_ref" valueReference="3" description="Speed reference" causality="input" variability="continuous" quantity="Velocity" unit="m/s" start="0.0"/>
    <Float64 name="T" valueReference="4" description="Motor torque T = T_e - K X, saturated at +-T_max" causality="output" variability="continuous" initial="calculated" quantity="Torque" unit="N.m"/>
    <Float64 name="speed_error_integral" valueReference="5" description="Integral of x_dot - v_ref since initialization (the controller&apos;s state)" causality="output" variability="continuous" initial="calculated" quantity="Length" unit="m"/>
    <Float64 name="K1" valueReference="6" description="LQR gain on the speed-error integral" causality="calculatedParameter" variability="fixed" initial="calculated" unit="N.m/m"/>
    <Float64 name="K2" valueReference="7" description="LQR gain on x_dot - v_ref" causality="calculatedParameter" variability="fixed" initial="calculated" unit="N.s"/>
    <Float64 name="K3" valueReference="8" description="LQR gain on theta - theta_e" causality="calculatedParameter" variability="fixed" initial="calculated" quantity="RotationalSpringConstant" unit="N.m/rad"/>
    <Float64 name="K4" valueReference="9" description="LQR gain on theta_dot" causality="calculatedParameter" variability="fixed" initial="calculated" quantity="RotationalDampingConstant" unit="N.m.s/rad"/>
    <Float64 name="theta_e" valueReference="10" description="Equilibrium pitch on the design slope" causality="calculatedParameter" variability="fixed" initial="calculated" quantity="Angle" unit="rad" displayUnit="deg"/>
    <Float64 name="T_e" valueReference="11" description="Holding torque on the design slope" causality="calculatedParameter" variability="fixed" initial="calculated" quantity="Torque" unit="N.m"/>
    <Float64 name="design_slope" valueReference="12" description="Slope the LQR is designed for (&gt; 0 uphill)" causality="parameter" variability="tunable" initial="exact" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="Q1" valueReference="13" description="Q weight of the speed-error integral" causality="parameter" variability="tunable" initial="exact" unit="1" min="0.0" start="1.0"/>
    <Float64 name="Q2" valueReference="14" description="Q weight of the speed error" causality="parameter" variability="tunable" initial="exact" unit="1" min="0.0" start="1.0"/>
    <Float64 name="Q3" valueReference="15" description="Q weight of the pitch error" causality="parameter" variability="tunable" initial="exact" unit="1" min="0.0" start="1.0"/>
    <Float64 name="Q4" valueReference="16" description="Q weight of the pitch rate" causality="parameter" variability="tunable" initial="exact" unit="1" min="0.0" start="1.0"/>
    <Float64 name="R" valueReference="17" description="R weight of the torque" causality="parameter" variability="tunable" initial="exact" unit="1" min="5e-324" start="1.0"/>
    <Float64 name="T_max" valueReference="18" description="Torque limit (default not binding)" causality="parameter" variability="tunable" initial="exact" quantity="Torque" unit="N.m" min="5e-324" start="10000.0"/>
    <Enumeration name="preset" valueReference="19" description="Robot parameters: custom (the values below) or a named preset" causality="parameter" variability="fixed" initial="exact" declaredType="RobotPreset" start="1"/>
    <Float64 name="M" valueReference="20" description="Body mass" causality="parameter" variability="fixed" initial="exact" quantity="Mass" unit="kg" min="5e-324" start="43.0"/>
    <Float64 name="I_p" valueReference="21" description="Body pitch inertia about its centre of mass" causality="parameter" variability="fixed" initial="exact" quantity="MomentOfInertia" unit="kg.m2" min="5e-324" start="0.56"/>
    <Float64 name="l" valueReference="22" description="Axle to body centre of mass" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="5e-324" start="0.024"/>
    <Float64 name="m" valueReference="23" description="Mass of one wheel" causality="parameter" variability="fixed" initial="exact" quantity="Mass" unit="kg" min="5e-324" start="2.77"/>
    <Float64 name="I" valueReference="24" description="Spin inertia of one wheel" causality="parameter" variability="fixed" initial="exact" quantity="MomentOfInertia" unit="kg.m2" min="5e-324" start="0.0891"/>
    <Float64 name="r" valueReference="25" description="Wheel radius" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="5e-324" start="0.196"/>
    <Int32 name="n_w" valueReference="26" description="Number of wheels" causality="parameter" variability="fixed" initial="exact" min="1" start="2"/>
    <Float64 name="g" valueReference="27" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact" quantity="Acceleration" unit="m/s2" min="5e-324" start="9.81"/>
    <Float64 name="b" valueReference="28" description="Viscous friction between body and wheels (total); the Table 2-1 motors have 0.0584" causality="parameter" variability="fixed" initial="exact" quantity="RotationalDampingConstant" unit="N.m.s/rad" min="0.0" start="0.0"/>
    <Int32 name="preset_item" valueReference="29" description="Robot parameters as an Integer (Integer twin of `preset`, for importers without Enumerations; 0: as `preset`; 1: custom; 2: table-2-1; 3: chapter-4; 4: segway-p133)" causality="parameter" variability="fixed" initial="exact" min="0" max="4" start="0"/>
    <Float64 name="sample_period" valueReference="30" description="Real-time loop: period of the controller&apos;s samples (0: every communication point); the output holds between samples" causality="parameter" variability="fixed" initial="exact" quantity="Time" unit="s" min="0.0" start="0.0"/>
    <Float64 name="computation_delay" valueReference="31" description="Real-time loop: time from a sample to its torque on the output, &lt;= sample_period (0: at once)" causality="parameter" variability="fixed" initial="exact" quantity="Time" unit="s" min="0.0" start="0.0"/>
    <Float64 name="time" valueReference="32" description="Simulation time" causality="independent" variability="continuous" quantity="Time" unit="s"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies="0 1 2 3" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="5" dependencies=""/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
  </ModelStructure>
</fmiModelDescription>
