<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="TwrImu" instantiationToken="{8f73a2c3-cd0e-1a75-470f-12ac8fe4f6be}" description="Pitch and pitch rate of the two-wheeled robot as an IMU measures them (rate, latency, noise, bias, quantization, mounting offset)" version="0.2.0" generationTool="twr-fmi3 0.2.0" author="the twr-fmi developers" copyright="Copyright (c) 2026 the twr-fmi developers" license="MIT OR Apache-2.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="TwrImu" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s/sqrt(Hz)">
      <DisplayUnit name="deg/s/sqrt(Hz)" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s/sqrt(s)">
      <DisplayUnit name="deg/s/sqrt(s)" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/sqrt(Hz)">
      <DisplayUnit name="deg/sqrt(Hz)" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/sqrt(s)">
      <DisplayUnit name="deg/sqrt(s)" factor="57.29577951308232"/>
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
    <Float64 name="theta" valueReference="0" description="True body pitch (plant output theta)" causality="input" variability="continuous" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="theta_dot" valueReference="1" description="True pitch rate (plant output theta_dot)" causality="input" variability="continuous" quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    <Float64 name="theta_measured" valueReference="2" description="Pitch as the IMU reports it (held between samples)" causality="output" variability="discrete" initial="calculated" quantity="Angle" unit="rad" displayUnit="deg"/>
    <Float64 name="theta_dot_measured" valueReference="3" description="Pitch rate as the IMU reports it (held between samples)" causality="output" variability="discrete" initial="calculated" quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s"/>
    <Float64 name="pitch_bias_now" valueReference="4" description="The pitch channel&apos;s bias the next sample adds (it walks after each sample)" causality="output" variability="discrete" initial="calculated" quantity="Angle" unit="rad" displayUnit="deg"/>
    <Float64 name="rate_bias_now" valueReference="5" description="The rate channel&apos;s bias the next sample adds (it walks after each sample)" causality="output" variability="discrete" initial="calculated" quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s"/>
    <Float64 name="sample_period" valueReference="6" description="Time between samples, 1/output rate (0: every communication point)" causality="parameter" variability="fixed" initial="exact" quantity="Time" unit="s" min="0.0" start="0.0025"/>
    <Float64 name="latency" valueReference="7" description="Time from a sample to its delivery on the outputs" causality="parameter" variability="fixed" initial="exact" quantity="Time" unit="s" min="0.0" start="0.0"/>
    <Float64 name="mounting_offset" valueReference="8" description="Tilt of the IMU&apos;s axis on the body, added to the pitch" causality="parameter" variability="tunable" initial="exact" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="pitch_noise_density" valueReference="9" description="White-noise density of the pitch (a sample&apos;s noise: density / sqrt(sample_period))" causality="parameter" variability="tunable" initial="exact" unit="rad/sqrt(Hz)" displayUnit="deg/sqrt(Hz)" min="0.0" start="8.726646259971648e-5"/>
    <Float64 name="pitch_bias" valueReference="10" description="Bias of the pitch at the start" causality="parameter" variability="fixed" initial="exact" quantity="Angle" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="pitch_bias_walk" valueReference="11" description="Random-walk density of the pitch bias" causality="parameter" variability="fixed" initial="exact" unit="rad/sqrt(s)" displayUnit="deg/sqrt(s)" min="0.0" start="0.0"/>
    <Float64 name="pitch_resolution" valueReference="12" description="Quantization step of the pitch (0: none)" causality="parameter" variability="tunable" initial="exact" quantity="Angle" unit="rad" displayUnit="deg" min="0.0" start="0.0"/>
    <Float64 name="rate_noise_density" valueReference="13" description="White-noise density of the pitch rate (a sample&apos;s noise: density / sqrt(sample_period))" causality="parameter" variability="tunable" initial="exact" unit="rad/s/sqrt(Hz)" displayUnit="deg/s/sqrt(Hz)" min="0.0" start="6.108652381980153e-5"/>
    <Float64 name="rate_bias" valueReference="14" description="Bias of the pitch rate at the start" causality="parameter" variability="fixed" initial="exact" quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    <Float64 name="rate_bias_walk" valueReference="15" description="Random-walk density of the rate bias" causality="parameter" variability="fixed" initial="exact" unit="rad/s/sqrt(s)" displayUnit="deg/s/sqrt(s)" min="0.0" start="8.080228018492266e-7"/>
    <Float64 name="rate_resolution" valueReference="16" description="Quantization step of the pitch rate (0: none)" causality="parameter" variability="tunable" initial="exact" quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s" min="0.0" start="0.0"/>
    <Int32 name="seed" valueReference="17" description="Seed of the noise: the same seed, the same noise; give each IMU instance its own" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="time" valueReference="18" description="Simulation time" causality="independent" variability="continuous" quantity="Time" unit="s"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="0 1" dependenciesKind="dependent dependent"/>
    <Output valueReference="3" dependencies="0 1" dependenciesKind="dependent dependent"/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
  </ModelStructure>
</fmiModelDescription>
