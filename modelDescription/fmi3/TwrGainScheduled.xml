<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="TwrGainScheduled" instantiationToken="{da7f4132-b87e-4a22-1192-747dd9d4636c}" description="Gain-scheduled LQR over the wheel-terrain contact angle for the two-wheeled robot" version="0.2.0" generationTool="twr-fmi3 0.2.0" author="the twr-fmi developers" copyright="Copyright (c) 2026 the twr-fmi developers" license="MIT OR Apache-2.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="TwrGainScheduled" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false"/>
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
    <EnumerationType name="AlphaSource">
      <Item name="input" value="1" description="The alpha input (e.g. the plant output alpha)"/>
      <Item name="wheel_angle" value="2" description="The phi input and the terrain parameters: x from dx/dphi = r/sigma(x), alpha = atan f&apos;(x)"/>
    </EnumerationType>
    <EnumerationType name="TerrainKind">
      <Item name="flat" value="1" description="Horizontal ground z = 0"/>
      <Item name="incline" value="2" description="Plane of slope `slope` through the origin"/>
      <Item name="bump" value="3" description="Corrected (6.1) bump: bump_height, bump_center, bump_half_width"/>
      <Item name="wavy" value="4" description="Footpath z = wave_height/2 (1 - cos(2 pi x / wavelength))"/>
      <Item name="table" value="5" description="Points `table_points` smoothed by a Gaussian of width table_smoothing"/>
    </EnumerationType>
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
    <Float64 name="alpha" valueReference="3" description="Measured contact angle (plant output alpha), used when alpha_source = input" causality="input" variability="continuous" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="phi" valueReference="4" description="Wheel angle (plant output phi), used when alpha_source = wheel_angle" causality="input" variability="continuous" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="v_ref" valueReference="5" description="Speed reference" causality="input" variability="continuous" quantity="Velocity" unit="m/s" start="0.0"/>
    <Float64 name="T" valueReference="6" description="Motor torque T = T_e(alpha) - K(alpha) X, saturated at +-T_max" causality="output" variability="continuous" initial="calculated" quantity="Torque" unit="N.m"/>
    <Float64 name="alpha_used" valueReference="7" description="The scheduling angle used" causality="output" variability="continuous" initial="calculated" quantity="Angle" unit="rad" displayUnit="deg"/>
    <Float64 name="K1" valueReference="8" description="Interpolated gain on the speed-error integral" causality="output" variability="continuous" initial="calculated" unit="N.m/m"/>
    <Float64 name="K2" valueReference="9" description="Interpolated gain on x_dot - v_ref" causality="output" variability="continuous" initial="calculated" unit="N.s"/>
    <Float64 name="K3" valueReference="10" description="Interpolated gain on theta - theta_e" causality="output" variability="continuous" initial="calculated" quantity="RotationalSpringConstant" unit="N.m/rad"/>
    <Float64 name="K4" valueReference="11" description="Interpolated gain on theta_dot" causality="output" variability="continuous" initial="calculated" quantity="RotationalDampingConstant" unit="N.m.s/rad"/>
    <Float64 name="theta_e" valueReference="12" description="Interpolated equilibrium pitch" causality="output" variability="continuous" initial="calculated" quantity="Angle" unit="rad" displayUnit="deg"/>
    <Float64 name="T_e" valueReference="13" description="Interpolated holding torque" causality="output" variability="continuous" initial="calculated" quantity="Torque" unit="N.m"/>
    <Float64 name="speed_error_integral" valueReference="14" description="Integral of x_dot - v_ref (the controller&apos;s state)" causality="output" variability="continuous" initial="calculated" quantity="Length" unit="m"/>
    <Float64 name="grid_points" valueReference="15" description="Number of grid slopes with a design" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1"/>
    <Float64 name="grid_excluded" valueReference="16" description="Number of grid slopes excluded (no equilibrium); see the log" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1"/>
    <Float64 name="alpha_min" valueReference="17" description="Smallest grid slope" causality="parameter" variability="fixed" initial="exact" quantity="Angle" unit="rad" displayUnit="deg" start="-0.5235987755982988"/>
    <Float64 name="alpha_max" valueReference="18" description="Largest grid slope" causality="parameter" variability="fixed" initial="exact" quantity="Angle" unit="rad" displayUnit="deg" start="0.5235987755982988"/>
    <Float64 name="alpha_step" valueReference="19" description="Grid step" causality="parameter" variability="fixed" initial="exact" quantity="Angle" unit="rad" displayUnit="deg" start="0.08726646259971647"/>
    <Float64 name="Q1" valueReference="20" description="Q weight of the speed-error integral" causality="parameter" variability="tunable" initial="exact" unit="1" min="0.0" start="1.0"/>
    <Float64 name="Q2" valueReference="21" description="Q weight of the speed error" causality="parameter" variability="tunable" initial="exact" unit="1" min="0.0" start="1.0"/>
    <Float64 name="Q3" valueReference="22" description="Q weight of the pitch error" causality="parameter" variability="tunable" initial="exact" unit="1" min="0.0" start="1.0"/>
    <Float64 name="Q4" valueReference="23" description="Q weight of the pitch rate" causality="parameter" variability="tunable" initial="exact" unit="1" min="0.0" start="1.0"/>
    <Float64 name="R" valueReference="24" description="R weight of the torque" causality="parameter" variability="tunable" initial="exact" unit="1" min="5e-324" start="1.0"/>
    <Enumeration name="alpha_source" valueReference="25" description="Where the scheduling angle comes from" causality="parameter" variability="fixed" initial="exact" declaredType="AlphaSource" start="1"/>
    <Enumeration name="terrain" valueReference="26" description="Terrain kind" causality="parameter" variability="fixed" initial="exact" declaredType="TerrainKind" start="1"/>
    <Float64 name="slope" valueReference="27" description="Slope of the incline, &gt; 0 uphill toward +x" causality="parameter" variability="fixed" initial="exact" quantity="Angle" unit="rad" displayUnit="deg" min="-1.5707963267948963" max="1.5707963267948963" start="0.0"/>
    <Float64 name="bump_height" valueReference="28" description="Crest height of the bump" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" start="0.184"/>
    <Float64 name="bump_center" valueReference="29" description="Centre of the bump" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" start="2.0"/>
    <Float64 name="bump_half_width" valueReference="30" description="Half-width of the bump" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="1e-6" start="1.0"/>
    <Float64 name="wave_height" valueReference="31" description="Crest-to-trough height of the wavy footpath" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" start="0.05"/>
    <Float64 name="wavelength" valueReference="32" description="Wavelength of the wavy footpath" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="1e-6" start="2.0"/>
    <String name="table_points" valueReference="33" description="Terrain points &apos;x z; x z; ...&apos; [m], x increasing, flat outside" causality="parameter" variability="fixed" initial="exact">
      <Start value="0 0; 1 0; 1.5 0.05; 2.5 0.05; 3 0"/>
    </String>
    <Float64 name="table_smoothing" valueReference="34" description="Gaussian smoothing width of the table terrain" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="1e-6" start="0.1"/>
    <Float64 name="x0" valueReference="35" description="Contact point at initialization (wheel_angle)" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" start="0.0"/>
    <Float64 name="T_max" valueReference="36" description="Torque limit (default not binding)" causality="parameter" variability="tunable" initial="exact" quantity="Torque" unit="N.m" min="5e-324" start="10000.0"/>
    <Enumeration name="preset" valueReference="37" description="Robot parameters: custom (the values below) or a named preset" causality="parameter" variability="fixed" initial="exact" declaredType="RobotPreset" start="1"/>
    <Float64 name="M" valueReference="38" description="Body mass" causality="parameter" variability="fixed" initial="exact" quantity="Mass" unit="kg" min="5e-324" start="43.0"/>
    <Float64 name="I_p" valueReference="39" description="Body pitch inertia about its centre of mass" causality="parameter" variability="fixed" initial="exact" quantity="MomentOfInertia" unit="kg.m2" min="5e-324" start="0.56"/>
    <Float64 name="l" valueReference="40" description="Axle to body centre of mass" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="5e-324" start="0.024"/>
    <Float64 name="m" valueReference="41" description="Mass of one wheel" causality="parameter" variability="fixed" initial="exact" quantity="Mass" unit="kg" min="5e-324" start="2.77"/>
    <Float64 name="I" valueReference="42" description="Spin inertia of one wheel" causality="parameter" variability="fixed" initial="exact" quantity="MomentOfInertia" unit="kg.m2" min="5e-324" start="0.0891"/>
    <Float64 name="r" valueReference="43" description="Wheel radius" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="5e-324" start="0.196"/>
    <Int32 name="n_w" valueReference="44" description="Number of wheels" causality="parameter" variability="fixed" initial="exact" min="1" start="2"/>
    <Float64 name="g" valueReference="45" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact" quantity="Acceleration" unit="m/s2" min="5e-324" start="9.81"/>
    <Float64 name="b" valueReference="46" description="Viscous friction between body and wheels (total); the Table 2-1 motors have 0.0584" causality="parameter" variability="fixed" initial="exact" quantity="RotationalDampingConstant" unit="N.m.s/rad" min="0.0" start="0.0"/>
    <Int32 name="alpha_source_item" valueReference="47" description="Source of the scheduling angle as an Integer (Integer twin of `alpha_source`, for importers without Enumerations; 0: as `alpha_source`; 1: input; 2: wheel_angle)" causality="parameter" variability="fixed" initial="exact" min="0" max="2" start="0"/>
    <Int32 name="terrain_item" valueReference="48" description="Terrain kind as an Integer (Integer twin of `terrain`, for importers without Enumerations; 0: as `terrain`; 1: flat; 2: incline; 3: bump; 4: wavy; 5: table)" causality="parameter" variability="fixed" initial="exact" min="0" max="5" start="0"/>
    <Int32 name="preset_item" valueReference="49" description="Robot parameters as an Integer (Integer twin of `preset`, for importers without Enumerations; 0: as `preset`; 1: custom; 2: table-2-1; 3: chapter-4; 4: segway-p133)" causality="parameter" variability="fixed" initial="exact" min="0" max="4" start="0"/>
    <Float64 name="sample_period" valueReference="50" description="Real-time loop: period of the controller&apos;s samples (0: every communication point); the output holds between samples" causality="parameter" variability="fixed" initial="exact" quantity="Time" unit="s" min="0.0" start="0.0"/>
    <Float64 name="computation_delay" valueReference="51" description="Real-time loop: time from a sample to its torque on the output, &lt;= sample_period (0: at once)" causality="parameter" variability="fixed" initial="exact" quantity="Time" unit="s" min="0.0" start="0.0"/>
    <Float64 name="time" valueReference="52" description="Simulation time" causality="independent" variability="continuous" quantity="Time" unit="s"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="6" dependencies="0 1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="7" dependencies="0 1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="8" dependencies="0 1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="9" dependencies="0 1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="10" dependencies="0 1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="11" dependencies="0 1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="12" dependencies="0 1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="13" dependencies="0 1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="14" dependencies=""/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="15"/>
    <InitialUnknown valueReference="16"/>
  </ModelStructure>
</fmiModelDescription>
