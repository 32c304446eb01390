<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TwrPlant" guid="{7b72a2c7-e62e-9572-8b77-da155cec89dc}" description="Two-wheeled robot (pendulum body on wheels, no slip) on flat, inclined or uneven terrain" version="0.2.0" generationTool="twr-fmi2 0.2.0" author="the twr-fmi developers" copyright="Copyright (c) 2026 the twr-fmi developers" license="MIT OR Apache-2.0" variableNamingConvention="flat" numberOfEventIndicators="3">
  <ModelExchange modelIdentifier="TwrPlant" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <CoSimulation modelIdentifier="TwrPlant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="W">
      <BaseUnit kg="1" m="2" s="-3"/>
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
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
      <DisplayUnit name="deg/s2" factor="57.29577951308232"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="TerrainKind">
      <Enumeration>
        <Item name="flat" value="1" description="Horizontal ground z = 0"/>
        <Item name="incline" value="2" description="Plane of slope `slope` through the origin"/>
        <Item name="bump" value="3" description="Corrected (6.1) bump: bump_height, bump_center, bump_half_width"/>
        <Item name="wavy" value="4" description="Footpath z = wave_height/2 (1 - cos(2 pi x / wavelength))"/>
        <Item name="table" value="5" description="Points `table_points` smoothed by a Gaussian of width table_smoothing"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="RobotPreset">
      <Enumeration>
        <Item name="custom" value="1" description="The parameters M, I_p, l, m, I, r, n_w, g, b as set"/>
        <Item name="table-2-1" value="2" description="Table 2-1: M = 43 kg, I_p = 0.56 kg m2, l = 0.024 m (b = 0)"/>
        <Item name="chapter-4" value="3" description="Chapter 4 body: M = 45 kg, I_p = 1.3 kg m2, l = 0.19 m, Table 2-1 wheels (b = 0)"/>
        <Item name="segway-p133" value="4" description="Chapter 7 platform fitted to Table 7-1: M = 45 kg, I_p = 1.3 kg m2, l = 0.2008 m, Table 2-1 wheels (b = 0)"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events: initialization summary, falls, ends of runs"/>
    <Category name="logStatusWarning" description="Calls that return a warning (fmi2Warning, fmi3Warning), with the reason"/>
    <Category name="logStatusDiscard" description="Steps that return fmi2Discard, with the reason (FMI 3.0 reports a run that ends in a step as terminateSimulation, under logEvents)"/>
    <Category name="logStatusError" description="Calls that return an error (fmi2Error, fmi3Error), with the function, variable and reason"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="5.0" tolerance="1e-8" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="T" valueReference="0" description="Total motor torque on the wheels, &gt; 0 drives forward; the body receives -T; saturated at +-T_max" causality="input" variability="continuous">
      <Real quantity="Torque" unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="1" description="Horizontal position of the wheel-terrain contact point (continuous state)" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Length" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="x_dot" valueReference="2" description="Horizontal speed of the contact point (continuous state); in a hollow the contact point moves faster than the robot: see v_w" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Velocity" unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="theta" valueReference="3" description="Body pitch from vertical, &gt; 0 with the centre of mass ahead of the axle (continuous state)" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Angle" unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="theta_dot" valueReference="4" description="Pitch rate (continuous state)" causality="output" variability="continuous" initial="calculated">
      <Real quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="phi" valueReference="5" description="Wheel angle relative to the world, &gt; 0 rolling forward (continuous state)" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Angle" unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="phi_dot" valueReference="6" description="Wheel rate sigma x_dot / r (no slip on a curve)" causality="output" variability="continuous" initial="calculated">
      <Real quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="alpha" valueReference="7" description="Contact angle atan f&apos;(x), &gt; 0 uphill toward +x" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Angle" unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="alpha_dot" valueReference="8" description="Rate of the contact angle" causality="output" variability="continuous" initial="calculated">
      <Real quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="z" valueReference="9" description="Terrain height f(x) at the contact point" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Length" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="x_w" valueReference="10" description="Horizontal position of the wheel centre (axle) W = C + r n: where the robot is" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Length" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="z_w" valueReference="11" description="Height of the wheel centre W = C + r n" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Length" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="v_w" valueReference="12" description="Speed of the wheel centre along its path, sigma x_dot = r phi_dot, &gt; 0 forward: the robot&apos;s speed (x_dot, the contact point&apos;s, runs ahead of it in hollows)" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Velocity" unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="E" valueReference="13" description="Mechanical energy K + V, heights from z = 0" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Energy" unit="J"/>
    </ScalarVariable>
    <ScalarVariable name="P_motor" valueReference="14" description="Motor power T (phi_dot - theta_dot)" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Power" unit="W"/>
    </ScalarVariable>
    <ScalarVariable name="N" valueReference="15" description="Normal contact force (all wheels), &lt;= 0 means lift-off" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Force" unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_t" valueReference="16" description="Tangential contact force along the ground, &gt; 0 pushing forward" causality="output" variability="continuous" initial="calculated">
      <Real quantity="Force" unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="fallen" valueReference="17" description="The body has reached the ground: |theta + alpha| &gt;= pi/2 (sticky; under Model Exchange updated at events)" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="lifted" valueReference="18" description="The wheels lift off: N &lt;= 0 (under Model Exchange updated at events)" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="slipping" valueReference="19" description="Friction cannot hold: |F_t| &gt; mu N (under Model Exchange updated at events)" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="alpha_limit" valueReference="20" description="Steepest slope with an equilibrium, asin(M l / ((M + n_w m) r))" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real quantity="Angle" unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="M" valueReference="21" description="Body mass" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Mass" unit="kg" min="5e-324" start="43.0"/>
    </ScalarVariable>
    <ScalarVariable name="I_p" valueReference="22" description="Body pitch inertia about its centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="MomentOfInertia" unit="kg.m2" min="5e-324" start="0.56"/>
    </ScalarVariable>
    <ScalarVariable name="l" valueReference="23" description="Axle to body centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Length" unit="m" min="5e-324" start="0.024"/>
    </ScalarVariable>
    <ScalarVariable name="m" valueReference="24" description="Mass of one wheel" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Mass" unit="kg" min="5e-324" start="2.77"/>
    </ScalarVariable>
    <ScalarVariable name="I" valueReference="25" description="Spin inertia of one wheel" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="MomentOfInertia" unit="kg.m2" min="5e-324" start="0.0891"/>
    </ScalarVariable>
    <ScalarVariable name="r" valueReference="26" description="Wheel radius" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Length" unit="m" min="5e-324" start="0.196"/>
    </ScalarVariable>
    <ScalarVariable name="n_w" valueReference="27" description="Number of wheels" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="28" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Acceleration" unit="m/s2" min="5e-324" start="9.81"/>
    </ScalarVariable>
    <ScalarVariable name="b" valueReference="29" description="Viscous friction between body and wheels (total); the Table 2-1 motors have 0.0584" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="RotationalDampingConstant" unit="N.m.s/rad" min="0.0" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="mu" valueReference="30" description="Coulomb friction coefficient wheel-ground, for the slipping flag" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" min="0.0" start="0.8"/>
    </ScalarVariable>
    <ScalarVariable name="T_max" valueReference="31" description="Motor torque limit: T is saturated at +-T_max" causality="parameter" variability="tunable" initial="exact">
      <Real quantity="Torque" unit="N.m" min="5e-324" start="1000.0"/>
    </ScalarVariable>
    <ScalarVariable name="terrain" valueReference="32" description="Terrain kind" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="TerrainKind" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="slope" valueReference="33" description="Slope of the incline, &gt; 0 uphill toward +x" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Angle" unit="rad" displayUnit="deg" min="-1.5707963267948963" max="1.5707963267948963" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="bump_height" valueReference="34" description="Crest height of the bump" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Length" unit="m" start="0.184"/>
    </ScalarVariable>
    <ScalarVariable name="bump_center" valueReference="35" description="Centre of the bump" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Length" unit="m" start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="bump_half_width" valueReference="36" description="Half-width of the bump" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Length" unit="m" min="1e-6" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="wave_height" valueReference="37" description="Crest-to-trough height of the wavy footpath" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Length" unit="m" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="wavelength" valueReference="38" description="Wavelength of the wavy footpath" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Length" unit="m" min="1e-6" start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="table_points" valueReference="39" description="Terrain points &apos;x z; x z; ...&apos; [m], x increasing, flat outside" causality="parameter" variability="fixed" initial="exact">
      <String start="0 0; 1 0; 1.5 0.05; 2.5 0.05; 3 0"/>
    </ScalarVariable>
    <ScalarVariable name="table_smoothing" valueReference="40" description="Gaussian smoothing width of the table terrain" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Length" unit="m" min="1e-6" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="x0" valueReference="41" description="Initial x" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Length" unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="x_dot0" valueReference="42" description="Initial x_dot" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Velocity" unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="theta0" valueReference="43" description="Initial pitch, |theta0 + alpha(x0)| &lt; pi/2 (above the local ground)" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="theta_dot0" valueReference="44" description="Initial pitch rate" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="stop_on_fall" valueReference="45" description="End the run at the instant the body reaches the ground (Co-Simulation: fmi2Discard; Model Exchange: terminateSimulation at the event)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="rtol" valueReference="46" description="Relative tolerance of the adaptive integrator of doStep (the experiment&apos;s tolerance, if tighter, wins); unused under Model Exchange" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="2.220446049250313e-14" max="0.9999999999999999" start="1e-8"/>
    </ScalarVariable>
    <ScalarVariable name="preset" valueReference="47" description="Robot parameters: custom (the values below) or a named preset" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="RobotPreset" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="der_x" valueReference="48" description="Time derivative of x: x_dot" causality="local" variability="continuous" initial="calculated">
      <Real quantity="Velocity" unit="m/s" derivative="2"/>
    </ScalarVariable>
    <ScalarVariable name="der_x_dot" valueReference="49" description="Time derivative of x_dot: the contact point&apos;s horizontal acceleration" causality="local" variability="continuous" initial="calculated">
      <Real quantity="Acceleration" unit="m/s2" derivative="3"/>
    </ScalarVariable>
    <ScalarVariable name="der_theta" valueReference="50" description="Time derivative of theta: theta_dot" causality="local" variability="continuous" initial="calculated">
      <Real quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s" derivative="4"/>
    </ScalarVariable>
    <ScalarVariable name="der_theta_dot" valueReference="51" description="Time derivative of theta_dot: the pitch acceleration" causality="local" variability="continuous" initial="calculated">
      <Real quantity="AngularAcceleration" unit="rad/s2" displayUnit="deg/s2" derivative="5"/>
    </ScalarVariable>
    <ScalarVariable name="der_phi" valueReference="52" description="Time derivative of phi: sigma x_dot / r" causality="local" variability="continuous" initial="calculated">
      <Real quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s" derivative="6"/>
    </ScalarVariable>
    <ScalarVariable name="terrain_item" valueReference="53" description="Terrain kind as an Integer (Integer twin of `terrain`, for importers without Enumerations; 0: as `terrain`; 1: flat; 2: incline; 3: bump; 4: wavy; 5: table)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="5" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="preset_item" valueReference="54" description="Robot parameters as an Integer (Integer twin of `preset`, for importers without Enumerations; 0: as `preset`; 1: custom; 2: table-2-1; 3: chapter-4; 4: segway-p133)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="4" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_rel" valueReference="55" description="Wheel rate relative to the body phi_dot - theta_dot: what the motors turn (a drive&apos;s wheel speed)" causality="output" variability="continuous" initial="calculated">
      <Real quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="2" dependenciesKind="dependent"/>
      <Unknown index="3" dependencies="3" dependenciesKind="dependent"/>
      <Unknown index="4" dependencies="4" dependenciesKind="dependent"/>
      <Unknown index="5" dependencies="5" dependenciesKind="dependent"/>
      <Unknown index="6" dependencies="6" dependenciesKind="dependent"/>
      <Unknown index="7" dependencies="2 3" dependenciesKind="dependent dependent"/>
      <Unknown index="8" dependencies="2" dependenciesKind="dependent"/>
      <Unknown index="9" dependencies="2 3" dependenciesKind="dependent dependent"/>
      <Unknown index="10" dependencies="2" dependenciesKind="dependent"/>
      <Unknown index="11" dependencies="2" dependenciesKind="dependent"/>
      <Unknown index="12" dependencies="2" dependenciesKind="dependent"/>
      <Unknown index="13" dependencies="2 3" dependenciesKind="dependent dependent"/>
      <Unknown index="14" dependencies="2 3 4 5" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="15" dependencies="1 2 3 5" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="16" dependencies="1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="2 4" dependenciesKind="dependent dependent"/>
      <Unknown index="19" dependencies="1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="20" dependencies="1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="56" dependencies="2 3 5" dependenciesKind="dependent dependent dependent"/>
    </Outputs>
    <Derivatives>
      <Unknown index="49" dependencies="3" dependenciesKind="dependent"/>
      <Unknown index="50" dependencies="1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="51" dependencies="5" dependenciesKind="dependent"/>
      <Unknown index="52" dependencies="1 2 3 4 5" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="53" dependencies="2 3" dependenciesKind="dependent dependent"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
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
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
      <Unknown index="56"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
