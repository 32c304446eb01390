<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="TwrEncoder" instantiationToken="{c5aa7055-52de-f0d7-8a65-f14091d6355e}" description="Wheel angle and speed of the two-wheeled robot as a wheel encoder measures them (counts, differencing at the sample rate)" version="0.2.0" generationTool="twr-fmi3 0.2.0" author="the twr-fmi developers" copyright="Copyright (c) 2026 the twr-fmi developers" license="MIT OR Apache-2.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="TwrEncoder" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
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
    <Float64 name="phi" valueReference="0" description="True wheel angle relative to the world (plant output phi)" causality="input" variability="continuous" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="theta" valueReference="1" description="True body pitch (plant output theta): the encoder on the body counts phi - theta" causality="input" variability="continuous" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="x_dot" valueReference="2" description="True speed (plant output x_dot): the speed before the first difference, and the exact encoder&apos;s" causality="input" variability="continuous" quantity="Velocity" unit="m/s" start="0.0"/>
    <Float64 name="phi_measured" valueReference="3" description="Wheel angle from the counts, the pitch added back (held between samples)" causality="output" variability="discrete" initial="calculated" quantity="Angle" unit="rad" displayUnit="deg"/>
    <Float64 name="x_dot_measured" valueReference="4" description="Speed by differencing: r (phi_k - phi_k-1) / (t_k - t_k-1), the speed rolled along the path (held between samples)" causality="output" variability="discrete" initial="calculated" quantity="Velocity" unit="m/s"/>
    <Float64 name="s_measured" valueReference="5" description="Distance rolled r phi_measured" causality="output" variability="discrete" initial="calculated" quantity="Length" unit="m"/>
    <Int32 name="counts_per_rev" valueReference="6" description="Counts per revolution of the wheel relative to the body (0: exact, the plant&apos;s phi and x_dot)" causality="parameter" variability="fixed" initial="exact" min="0" start="2048"/>
    <Float64 name="sample_period" valueReference="7" description="Time between samples (0: every communication point)" causality="parameter" variability="fixed" initial="exact" quantity="Time" unit="s" min="0.0" start="0.001"/>
    <Float64 name="r" valueReference="8" description="Wheel radius the speed is computed with" causality="parameter" variability="tunable" initial="exact" quantity="Length" unit="m" min="5e-324" start="0.196"/>
    <Float64 name="time" valueReference="9" description="Simulation time" causality="independent" variability="continuous" quantity="Time" unit="s"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3" dependencies="0 1 2" dependenciesKind="dependent dependent dependent"/>
    <Output valueReference="4" dependencies="0 1 2" dependenciesKind="dependent dependent dependent"/>
    <Output valueReference="5" dependencies="0 1 2" dependenciesKind="dependent dependent dependent"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
  </ModelStructure>
</fmiModelDescription>
