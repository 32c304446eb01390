<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="TwrLfbc" instantiationToken="{903cdba4-5881-34d2-c297-2a924b328a00}" description="Corrected control-Lyapunov-function controller (LFBC) for the two-wheeled robot" version="0.2.0" generationTool="twr-fmi3 0.2.0" author="the twr-fmi developers" copyright="Copyright (c) 2026 the twr-fmi developers" license="MIT OR Apache-2.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="TwrLfbc" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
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
    <Float64 name="alpha" valueReference="3" description="Measured contact angle (plant output alpha); the law is built on the tangent plane" causality="input" variability="continuous" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="v_ref" valueReference="4" description="Speed reference" causality="input" variability="continuous" quantity="Velocity" unit="m/s" start="0.0"/>
    <Float64 name="T" valueReference="5" description="Motor torque from the exact inversion of the CLF law, saturated at +-T_max" causality="output" variability="continuous" initial="calculated" quantity="Torque" unit="N.m"/>
    <Float64 name="V1" valueReference="6" description="Lyapunov function V1 = kd V0 + W^2/2 at the inputs (non-increasing in the domain)" causality="output" variability="continuous" initial="calculated" unit="1"/>
    <Float64 name="z" valueReference="7" description="z = (kd + k1) b_n theta&apos; + (xi&apos; - xi&apos;_ref): dV1/ds = -kz z^2" causality="output" variability="continuous" initial="calculated" unit="1"/>
    <Boolean name="guarded" valueReference="8" description="k1 b_n^2 - 1 fell below `guard`: the fallback law is active" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="theta_e" valueReference="9" description="Equilibrium pitch on the design slope" causality="calculatedParameter" variability="fixed" initial="calculated" quantity="Angle" unit="rad" displayUnit="deg"/>
    <Float64 name="T_e" valueReference="10" description="Holding torque on the design slope" causality="calculatedParameter" variability="fixed" initial="calculated" quantity="Torque" unit="N.m"/>
    <Float64 name="omega" valueReference="11" description="Time scale sqrt(A&apos;(theta_e)) on the design slope" causality="calculatedParameter" variability="fixed" initial="calculated" quantity="Frequency" unit="1/s"/>
    <Float64 name="H0" valueReference="12" description="Length scale H(theta_e) on the design slope" causality="calculatedParameter" variability="fixed" initial="calculated" quantity="Length" unit="m"/>
    <Float64 name="region_theta_min" valueReference="13" description="Guaranteed region on the design slope: lower pitch bound" causality="calculatedParameter" variability="fixed" initial="calculated" quantity="Angle" unit="rad" displayUnit="deg"/>
    <Float64 name="region_theta_max" valueReference="14" description="Guaranteed region on the design slope: upper pitch bound" causality="calculatedParameter" variability="fixed" initial="calculated" quantity="Angle" unit="rad" displayUnit="deg"/>
    <Float64 name="region_level" valueReference="15" description="Guaranteed region: states with V1 below this level and pitch within the bounds" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1"/>
    <Float64 name="k1" valueReference="16" description="Gain k1 &gt; 1 (law valid where k1 b_n^2 &gt; 1)" causality="parameter" variability="tunable" initial="exact" unit="1" min="1.0000000000000002" start="1.5"/>
    <Float64 name="kd" valueReference="17" description="Gain kd &gt; 0 (weight of V0)" causality="parameter" variability="tunable" initial="exact" unit="1" min="5e-324" start="4.0"/>
    <Float64 name="kz" valueReference="18" description="Gain kz &gt; 0 (default 1/(3^1.5 sqrt(k1 - 1)) for k1 = 1.5)" causality="parameter" variability="tunable" initial="exact" unit="1" min="5e-324" start="0.2721655269759087"/>
    <Float64 name="guard" valueReference="19" description="Smallest k1 b_n^2 - 1 used in the law (fallback near the singular set)" causality="parameter" variability="tunable" initial="exact" unit="1" min="5e-324" start="0.05"/>
    <Float64 name="design_slope" valueReference="20" description="Slope at which the design values and the region are reported" causality="parameter" variability="fixed" initial="exact" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="T_max" valueReference="21" description="Torque limit (default not binding)" causality="parameter" variability="tunable" initial="exact" quantity="Torque" unit="N.m" min="5e-324" start="10000.0"/>
    <Enumeration name="preset" valueReference="22" description="Robot parameters: custom (the values below) or a named preset" causality="parameter" variability="fixed" initial="exact" declaredType="RobotPreset" start="1"/>
    <Float64 name="M" valueReference="23" description="Body mass" causality="parameter" variability="fixed" initial="exact" quantity="Mass" unit="kg" min="5e-324" start="43.0"/>
    <Float64 name="I_p" valueReference="24" description="Body pitch inertia about its centre of mass" causality="parameter" variability="fixed" initial="exact" quantity="MomentOfInertia" unit="kg.m2" min="5e-324" start="0.56"/>
    <Float64 name="l" valueReference="25" description="Axle to body centre of mass" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="5e-324" start="0.024"/>
    <Float64 name="m" valueReference="26" description="Mass of one wheel" causality="parameter" variability="fixed" initial="exact" quantity="Mass" unit="kg" min="5e-324" start="2.77"/>
    <Float64 name="I" valueReference="27" description="Spin inertia of one wheel" causality="parameter" variability="fixed" initial="exact" quantity="MomentOfInertia" unit="kg.m2" min="5e-324" start="0.0891"/>
    <Float64 name="r" valueReference="28" description="Wheel radius" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="5e-324" start="0.196"/>
    <Int32 name="n_w" valueReference="29" description="Number of wheels" causality="parameter" variability="fixed" initial="exact" min="1" start="2"/>
    <Float64 name="g" valueReference="30" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact" quantity="Acceleration" unit="m/s2" min="5e-324" start="9.81"/>
    <Float64 name="b" valueReference="31" description="Viscous friction between body and wheels (total); the Table 2-1 motors have 0.0584" causality="parameter" variability="fixed" initial="exact" quantity="RotationalDampingConstant" unit="N.m.s/rad" min="0.0" start="0.0"/>
    <Int32 name="preset_item" valueReference="32" description="Robot parameters as an Integer (Integer twin of `preset`, for importers without Enumerations; 0: as `preset`; 1: custom; 2: table-2-1; 3: chapter-4; 4: segway-p133)" causality="parameter" variability="fixed" initial="exact" min="0" max="4" start="0"/>
    <Float64 name="sample_period" valueReference="33" description="Real-time loop: period of the controller&apos;s samples (0: every communication point); the output holds between samples" causality="parameter" variability="fixed" initial="exact" quantity="Time" unit="s" min="0.0" start="0.0"/>
    <Float64 name="computation_delay" valueReference="34" description="Real-time loop: time from a sample to its torque on the output, &lt;= sample_period (0: at once)" causality="parameter" variability="fixed" initial="exact" quantity="Time" unit="s" min="0.0" start="0.0"/>
    <Float64 name="phi" valueReference="35" description="Wheel angle (plant output phi, or an encoder&apos;s), used when alpha_source = wheel_angle" causality="input" variability="continuous" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="alpha_used" valueReference="36" description="The contact angle the law is built on" causality="output" variability="continuous" initial="calculated" quantity="Angle" unit="rad" displayUnit="deg"/>
    <Enumeration name="alpha_source" valueReference="37" description="Where the law&apos;s contact angle comes from" causality="parameter" variability="fixed" initial="exact" declaredType="AlphaSource" start="1"/>
    <Enumeration name="terrain" valueReference="38" description="Terrain kind" causality="parameter" variability="fixed" initial="exact" declaredType="TerrainKind" start="1"/>
    <Float64 name="slope" valueReference="39" description="Slope of the incline, &gt; 0 uphill toward +x" causality="parameter" variability="fixed" initial="exact" quantity="Angle" unit="rad" displayUnit="deg" min="-1.5707963267948963" max="1.5707963267948963" start="0.0"/>
    <Float64 name="bump_height" valueReference="40" description="Crest height of the bump" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" start="0.184"/>
    <Float64 name="bump_center" valueReference="41" description="Centre of the bump" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" start="2.0"/>
    <Float64 name="bump_half_width" valueReference="42" description="Half-width of the bump" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="1e-6" start="1.0"/>
    <Float64 name="wave_height" valueReference="43" description="Crest-to-trough height of the wavy footpath" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" start="0.05"/>
    <Float64 name="wavelength" valueReference="44" description="Wavelength of the wavy footpath" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="1e-6" start="2.0"/>
    <String name="table_points" valueReference="45" description="Terrain points &apos;x z; x z; ...&apos; [m], x increasing, flat outside" causality="parameter" variability="fixed" initial="exact">
      <Start value="0 0; 1 0; 1.5 0.05; 2.5 0.05; 3 0"/>
    </String>
    <Float64 name="table_smoothing" valueReference="46" description="Gaussian smoothing width of the table terrain" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" min="1e-6" start="0.1"/>
    <Float64 name="x0" valueReference="47" description="Contact point at initialization (wheel_angle)" causality="parameter" variability="fixed" initial="exact" quantity="Length" unit="m" start="0.0"/>
    <Int32 name="alpha_source_item" valueReference="48" description="Source of the contact angle as an Integer (Integer twin of `alpha_source`, for importers without Enumerations; 0: as `alpha_source`; 1: input; 2: wheel_angle)" causality="parameter" variability="fixed" initial="exact" min="0" max="2" start="0"/>
    <Int32 name="terrain_item" valueReference="49" description="Terrain kind as an Integer (Integer twin of `terrain`, for importers without Enumerations; 0: as `terrain`; 1: flat; 2: incline; 3: bump; 4: wavy; 5: table)" causality="parameter" variability="fixed" initial="exact" min="0" max="5" start="0"/>
    <Float64 name="time" valueReference="50" description="Simulation time" causality="independent" variability="continuous" quantity="Time" unit="s"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="5" dependencies="0 1 2 3 4 35" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="6" dependencies="0 1 2 3 4 35" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="7" dependencies="0 1 2 3 4 35" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="8" dependencies="0 1 2 3 4 35" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="36" dependencies="0 1 2 3 4 35" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="5"/>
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
    <InitialUnknown valueReference="36"/>
  </ModelStructure>
</fmiModelDescription>
