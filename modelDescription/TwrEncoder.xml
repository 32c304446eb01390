<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TwrEncoder" guid="{3c457b86-6f47-ebd5-b1c7-ad7fb8504c10}" description="Wheel angle and speed of the two-wheeled robot as a wheel encoder measures them (counts, differencing at the sample rate)" version="0.2.0" generationTool="twr-fmi2 0.2.0" author="the twr-fmi developers" copyright="Copyright (c) 2026 the twr-fmi developers" license="MIT OR Apache-2.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="TwrEncoder" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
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
    <ScalarVariable name="phi" valueReference="0" description="True wheel angle relative to the world (plant output phi)" causality="input" variability="continuous">
      <Real quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="theta" valueReference="1" description="True body pitch (plant output theta): the encoder on the body counts phi - theta" causality="input" variability="continuous">
      <Real quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="x_dot" valueReference="2" description="True speed (plant output x_dot): the speed before the first difference, and the exact encoder&apos;s" causality="input" variability="continuous">
      <Real quantity="Velocity" unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="phi_measured" valueReference="3" description="Wheel angle from the counts, the pitch added back (held between samples)" causality="output" variability="discrete" initial="calculated">
      <Real quantity="Angle" unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="x_dot_measured" valueReference="4" description="Speed by differencing: r (phi_k - phi_k-1) / (t_k - t_k-1), the speed rolled along the path (held between samples)" causality="output" variability="discrete" initial="calculated">
      <Real quantity="Velocity" unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="s_measured" valueReference="5" description="Distance rolled r phi_measured" causality="output" variability="discrete" initial="calculated">
      <Real quantity="Length" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="counts_per_rev" valueReference="6" description="Counts per revolution of the wheel relative to the body (0: exact, the plant&apos;s phi and x_dot)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" start="2048"/>
    </ScalarVariable>
    <ScalarVariable name="sample_period" valueReference="7" description="Time between samples (0: every communication point)" causality="parameter" variability="fixed" initial="exact">
      <Real quantity="Time" unit="s" min="0.0" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="r" valueReference="8" description="Wheel radius the speed is computed with" causality="parameter" variability="tunable" initial="exact">
      <Real quantity="Length" unit="m" min="5e-324" start="0.196"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies="1 2 3" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="5" dependencies="1 2 3" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="6" dependencies="1 2 3" dependenciesKind="dependent dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
