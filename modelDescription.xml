<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="MRBrakePedal"
  guid="{d6b3b036-c192-6771-c3c3-50d541099aea}"
  description="Magnetorheological-damper brake pedal simulator for brake-by-wire cars (Wang et al.): pedal, gears, overrunning clutch, disk MR damper, PWM-driven coil, sensors and the RTZRC controller with its comparison modes. A step spans at most 10^6 control updates (n x pwm_period). Times (startTime, stopTime, the FMU's time) lie within +-1e9 s; times closer than 1e-9 x max(1 s, |t|) are one instant: a step is at least that long, currentCommunicationPoint matches the FMU's time within it, and a step that ends within it past stopTime ends at stopTime."
  author="mrpedal developers"
  version="0.1.0"
  license="MIT"
  generationTool="mrpedal 0.1.0 (build.rs from src/fmi/variables.rs)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="MRBrakePedal"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
      <DisplayUnit name="mm" factor="1000"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="mm/s" factor="1000"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="A">
      <BaseUnit A="1"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="Ohm">
      <BaseUnit kg="1" m="2" s="-3" A="-2"/>
    </Unit>
    <Unit name="H">
      <BaseUnit kg="1" m="2" s="-2" A="-2"/>
    </Unit>
    <Unit name="T">
      <BaseUnit kg="1" s="-2" A="-1"/>
    </Unit>
    <Unit name="T/A">
      <BaseUnit kg="1" s="-2" A="-2"/>
    </Unit>
    <Unit name="T/A2">
      <BaseUnit kg="1" s="-2" A="-3"/>
    </Unit>
    <Unit name="Pa.s">
      <BaseUnit kg="1" m="-1" s="-1"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="1/A">
      <BaseUnit A="-1"/>
    </Unit>
    <Unit name="1/K">
      <BaseUnit K="-1"/>
    </Unit>
    <Unit name="K/W">
      <BaseUnit kg="-1" m="-2" s="3" K="1"/>
    </Unit>
    <Unit name="K">
      <BaseUnit K="1"/>
    </Unit>
    <Unit name="J/K">
      <BaseUnit kg="1" m="2" s="-2" K="-1"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Length">
      <Real quantity="Length" unit="m"/>
    </SimpleType>
    <SimpleType name="Velocity">
      <Real quantity="Velocity" unit="m/s"/>
    </SimpleType>
    <SimpleType name="Time">
      <Real quantity="Time" unit="s"/>
    </SimpleType>
    <SimpleType name="Force">
      <Real quantity="Force" unit="N"/>
    </SimpleType>
    <SimpleType name="ElectricCurrent">
      <Real quantity="ElectricCurrent" unit="A"/>
    </SimpleType>
    <SimpleType name="DimensionlessRatio">
      <Real quantity="DimensionlessRatio" unit="1"/>
    </SimpleType>
    <SimpleType name="Voltage">
      <Real quantity="Voltage" unit="V"/>
    </SimpleType>
    <SimpleType name="Resistance">
      <Real quantity="Resistance" unit="Ohm"/>
    </SimpleType>
    <SimpleType name="Inductance">
      <Real quantity="Inductance" unit="H"/>
    </SimpleType>
    <SimpleType name="MagneticFluxDensity">
      <Real quantity="MagneticFluxDensity" unit="T"/>
    </SimpleType>
    <SimpleType name="MagneticFluxDensityPerCurrent">
      <Real quantity="MagneticFluxDensityPerCurrent" unit="T/A"/>
    </SimpleType>
    <SimpleType name="MagneticFluxDensityPerCurrentSquared">
      <Real quantity="MagneticFluxDensityPerCurrentSquared" unit="T/A2"/>
    </SimpleType>
    <SimpleType name="DynamicViscosity">
      <Real quantity="DynamicViscosity" unit="Pa.s"/>
    </SimpleType>
    <SimpleType name="TranslationalSpringConstant">
      <Real quantity="TranslationalSpringConstant" unit="N/m"/>
    </SimpleType>
    <SimpleType name="Mass">
      <Real quantity="Mass" unit="kg"/>
    </SimpleType>
    <SimpleType name="ReciprocalCurrent">
      <Real quantity="ReciprocalCurrent" unit="1/A"/>
    </SimpleType>
    <SimpleType name="LinearTemperatureCoefficient">
      <Real quantity="LinearTemperatureCoefficient" unit="1/K"/>
    </SimpleType>
    <SimpleType name="ThermalResistance">
      <Real quantity="ThermalResistance" unit="K/W"/>
    </SimpleType>
    <SimpleType name="TemperatureDifference">
      <Real quantity="TemperatureDifference" unit="K" relativeQuantity="true"/>
    </SimpleType>
    <SimpleType name="HeatCapacity">
      <Real quantity="HeatCapacity" unit="J/K"/>
    </SimpleType>
    <SimpleType name="ReciprocalTime">
      <Real quantity="ReciprocalTime" unit="1/s"/>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="calls answered fmi2Warning"/>
    <Category name="logStatusDiscard" description="calls answered fmi2Discard"/>
    <Category name="logStatusError" description="calls answered fmi2Error: bad arguments, wrong call sequence"/>
    <Category name="logStatusFatal" description="calls answered fmi2Fatal"/>
    <Category name="logCalls" description="every FMI function call with its arguments (verbose)"/>
    <Category name="logEvents" description="what the model did on its own: an input clamped to its range (the call answers fmi2OK), rtzrc-learned-map falling back to RTZRC on an absent or implausible force reading, and back"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable
      name="pedal_displacement"
      valueReference="0"
      description="pedal displacement at the force point (arc length), held from the time it is set; values outside [0, max_displacement] are clamped to it (fmi2OK, logged once per excursion under logEvents); a change faster than pedal_velocity's range (100 m/s) since the previous sample is refused at the next read or step"
      causality="input"
      variability="continuous">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0" min="0" max="0.12"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable
      name="pedal_force"
      valueReference="1"
      description="pedal force as the force sensor reads it"
      causality="output"
      variability="continuous">
      <Real declaredType="Force" unit="N" min="-1000000000" max="1000000000"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable
      name="coil_current"
      valueReference="2"
      description="MR damper coil current as the current sensor reads it"
      causality="output"
      variability="continuous">
      <Real declaredType="ElectricCurrent" unit="A" min="-100" max="100"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable
      name="pwm_duty"
      valueReference="3"
      description="PWM duty of the coil driver in force (changes at the control updates)"
      causality="output"
      variability="discrete">
      <Real declaredType="DimensionlessRatio" unit="1" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable
      name="reference_force"
      valueReference="4"
      description="reference force BPCC(s) of the last control update"
      causality="output"
      variability="discrete">
      <Real declaredType="Force" unit="N" min="-1000000000" max="1000000000"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable
      name="pedal_velocity_estimate"
      valueReference="5"
      description="controller's velocity estimate from encoder samples at the last control update"
      causality="output"
      variability="discrete">
      <Real declaredType="Velocity" unit="m/s" displayUnit="mm/s" min="-1000000000" max="1000000000"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable
      name="rtz_active"
      valueReference="6"
      description="RTZ coefficient xi of Eq. 15 at the last control update (true = 1: pressing or holding)"
      causality="output"
      variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable
      name="brake_demand"
      valueReference="7"
      description="brake-by-wire demand from 0 to 1 (pedal displacement mapped by brake_demand_start/full at the control updates)"
      causality="output"
      variability="discrete">
      <Real declaredType="DimensionlessRatio" unit="1" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable
      name="target_current"
      valueReference="8"
      description="theoretical current I1 = xi*Eq14(F_ref) of the last control update"
      causality="output"
      variability="discrete">
      <Real declaredType="ElectricCurrent" unit="A" min="0" max="100"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable
      name="pedal_velocity"
      valueReference="9"
      description="true pedal velocity (backward difference of the input samples); an input that moves faster is refused"
      causality="output"
      variability="continuous">
      <Real declaredType="Velocity" unit="m/s" displayUnit="mm/s" min="-100" max="100"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable
      name="true_coil_current"
      valueReference="10"
      description="true coil current (without sensor noise)"
      causality="output"
      variability="continuous">
      <Real declaredType="ElectricCurrent" unit="A" min="-100" max="100"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable
      name="coil_temperature_rise"
      valueReference="11"
      description="coil temperature above the reference temperature (thermal effect)"
      causality="output"
      variability="continuous">
      <Real declaredType="TemperatureDifference" unit="K" min="-200" max="1000"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable
      name="controller_mode"
      valueReference="12"
      description="which controller runs: 1 open-loop, 2 rtzrc, 3 pid, 4 rtz-only, 5 tracking-only, 6 rtzrc-learned-map (documentation/model.md §6)"
      causality="parameter"
      variability="fixed">
      <Integer start="2" min="1" max="6"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable
      name="pwm_period"
      valueReference="13"
      description="PWM period = control period (control updates at n*pwm_period exactly)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Time" unit="s" displayUnit="ms" start="0.02" min="0.0001" max="1"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable
      name="tracking_time"
      valueReference="14"
      description="current-tracking time tau1 of Eq. 11-12"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Time" unit="s" displayUnit="ms" start="0.02" min="0.0001" max="10"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable
      name="rtz_deadband"
      valueReference="15"
      description="RTZ dead band on the velocity estimate: xi = 1 while v &gt;= -deadband"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Velocity" unit="m/s" displayUnit="mm/s" start="0" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable
      name="pid_kp"
      valueReference="16"
      description="proportional gain of the pid mode (current command per current error)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="DimensionlessRatio" unit="1" start="1" min="-1000000" max="1000000"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable
      name="pid_ki"
      valueReference="17"
      description="integral gain of the pid mode"
      causality="parameter"
      variability="tunable">
      <Real declaredType="ReciprocalTime" unit="1/s" start="10" min="-1000000" max="1000000"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable
      name="pid_kd"
      valueReference="18"
      description="derivative gain of the pid mode"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Time" unit="s" displayUnit="ms" start="0" min="-1000000" max="1000000"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable
      name="bpcc_displacement_0"
      valueReference="19"
      description="BPCC breakpoint: pedal displacement (strictly increasing over the table)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0" min="-1" max="1"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable
      name="bpcc_displacement_1"
      valueReference="20"
      description="BPCC breakpoint: pedal displacement (strictly increasing over the table)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.01" min="-1" max="1"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable
      name="bpcc_displacement_2"
      valueReference="21"
      description="BPCC breakpoint: pedal displacement (strictly increasing over the table)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.02" min="-1" max="1"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable
      name="bpcc_displacement_3"
      valueReference="22"
      description="BPCC breakpoint: pedal displacement (strictly increasing over the table)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.04" min="-1" max="1"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable
      name="bpcc_displacement_4"
      valueReference="23"
      description="BPCC breakpoint: pedal displacement (strictly increasing over the table)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.06" min="-1" max="1"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable
      name="bpcc_displacement_5"
      valueReference="24"
      description="BPCC breakpoint: pedal displacement (strictly increasing over the table)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.07" min="-1" max="1"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable
      name="bpcc_displacement_6"
      valueReference="25"
      description="BPCC breakpoint: pedal displacement (strictly increasing over the table)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.08" min="-1" max="1"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable
      name="bpcc_displacement_7"
      valueReference="26"
      description="BPCC breakpoint: pedal displacement (strictly increasing over the table)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.09" min="-1" max="1"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable
      name="bpcc_displacement_8"
      valueReference="27"
      description="BPCC breakpoint: pedal displacement (strictly increasing over the table)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.1" min="-1" max="1"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable
      name="bpcc_displacement_9"
      valueReference="28"
      description="BPCC breakpoint: pedal displacement (strictly increasing over the table)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.11" min="-1" max="1"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable
      name="bpcc_displacement_10"
      valueReference="29"
      description="BPCC breakpoint: pedal displacement (strictly increasing over the table)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.12" min="-1" max="1"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable
      name="bpcc_force_0"
      valueReference="30"
      description="BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="10" min="0" max="2000"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable
      name="bpcc_force_1"
      valueReference="31"
      description="BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="20" min="0" max="2000"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable
      name="bpcc_force_2"
      valueReference="32"
      description="BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="30" min="0" max="2000"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable
      name="bpcc_force_3"
      valueReference="33"
      description="BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="55" min="0" max="2000"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable
      name="bpcc_force_4"
      valueReference="34"
      description="BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="90" min="0" max="2000"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable
      name="bpcc_force_5"
      valueReference="35"
      description="BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="120" min="0" max="2000"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable
      name="bpcc_force_6"
      valueReference="36"
      description="BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="170" min="0" max="2000"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable
      name="bpcc_force_7"
      valueReference="37"
      description="BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="235" min="0" max="2000"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable
      name="bpcc_force_8"
      valueReference="38"
      description="BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="310" min="0" max="2000"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable
      name="bpcc_force_9"
      valueReference="39"
      description="BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="400" min="0" max="2000"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable
      name="bpcc_force_10"
      valueReference="40"
      description="BPCC breakpoint: reference pedal force at the breakpoint of the same index (PCHIP-interpolated)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="500" min="0" max="2000"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable
      name="controller_supply_voltage"
      valueReference="41"
      description="supply voltage U of the controller's nominal coil model (Eq. 12-13, d = I*R/U)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Voltage" unit="V" start="24" min="0.001" max="10000"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable
      name="controller_coil_resistance"
      valueReference="42"
      description="coil resistance R of the controller's nominal coil model"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Resistance" unit="Ohm" start="10" min="0.001" max="10000"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable
      name="controller_coil_inductance"
      valueReference="43"
      description="coil inductance L of the controller's nominal coil model (tau = L/R)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Inductance" unit="H" start="0.9" min="0.000001" max="1000"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable
      name="encoder_counts_per_rev"
      valueReference="44"
      description="encoder counts per pedal-shaft revolution after quadrature; 0 = ideal encoder, else at least 1 (values in (0, 1) are refused)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="DimensionlessRatio" unit="1" start="10000" min="0" max="1000000000"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable
      name="brake_demand_start"
      valueReference="45"
      description="pedal displacement where the brake demand starts (end of the pedal clearance)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.02" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable
      name="brake_demand_full"
      valueReference="46"
      description="pedal displacement of full brake demand; greater than brake_demand_start"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.12" min="0.000001" max="1"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable
      name="pedal_arm"
      valueReference="47"
      description="pedal arm r from the shaft to the force point (Eq. 1-2)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.15" min="0.001" max="10"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable
      name="gear_ratio"
      valueReference="48"
      description="gear ratio i between pedal shaft and damper shaft (Eq. 1-2)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="DimensionlessRatio" unit="1" start="4" min="0.001" max="1000"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable
      name="max_displacement"
      valueReference="49"
      description="full stroke of the pedal at the force point"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.12" min="0.001" max="10"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable
      name="damper_inner_radius"
      valueReference="50"
      description="effective inner radius R1 of the MR damper working gap (Eq. 3)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.02" min="0" max="10"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable
      name="damper_outer_radius"
      valueReference="51"
      description="effective outer radius R2 of the MR damper working gap (Eq. 3); greater than damper_inner_radius, and the largest yield force (through the force sensor's gain and offset) within the 1e9 N of pedal_force"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.0553" min="0.000001" max="10"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable
      name="damper_gap"
      valueReference="52"
      description="working gap thickness h (Eq. 3)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.001" min="0.0000001" max="1"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable
      name="flux_saturation"
      valueReference="53"
      description="saturation flux density B_sat of B(I) = B_sat*tanh((a*I + b*I^2)/B_sat)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="MagneticFluxDensity" unit="T" start="1.6" min="0.000001" max="100"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable
      name="flux_linear"
      valueReference="54"
      description="linear coefficient a of B(I)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="MagneticFluxDensityPerCurrent" unit="T/A" start="0.33838" min="0" max="100"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable
      name="flux_quadratic"
      valueReference="55"
      description="quadratic coefficient b of B(I)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="MagneticFluxDensityPerCurrentSquared" unit="T/A2" start="0.041703" min="0" max="100"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable
      name="flux_eq4_limit"
      valueReference="56"
      description="upper end of Eq. 4's validity: the flux density used in Eq. 4 is clamped here"
      causality="parameter"
      variability="fixed">
      <Real declaredType="MagneticFluxDensity" unit="T" start="1" min="0.000001" max="100"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable
      name="preyield_displacement"
      valueReference="57"
      description="pre-yield displacement s_pre of the Dahl-type pre-yield law of the damper"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.0005" min="0.000000001" max="1"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable
      name="supply_voltage"
      valueReference="58"
      description="supply voltage U of the coil driver (Eq. 9); U over the coldest coil_resistance, plus |sensor_current_offset|, must stay within the 100 A of coil_current"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Voltage" unit="V" start="24" min="0.001" max="10000"/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable
      name="coil_resistance"
      valueReference="59"
      description="coil resistance R at the reference temperature (Eq. 9)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Resistance" unit="Ohm" start="10" min="0.001" max="10000"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable
      name="coil_inductance"
      valueReference="60"
      description="coil inductance L (tau = L/R = 90 ms by default), parameter of the coil_lag effect"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Inductance" unit="H" start="0.9" min="0.000001" max="1000"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable
      name="enable_spring"
      valueReference="61"
      description="switch on: preloaded torsion return spring on the pedal shaft, F = P + k·s, in both directions (Eq. 5-8)"
      causality="parameter"
      variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable
      name="enable_friction"
      valueReference="62"
      description="switch on: Coulomb friction of bearings and rotary rings, opposing motion in both directions, rate-independent pre-sliding (Fig. 5(a))"
      causality="parameter"
      variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable
      name="enable_viscous"
      valueReference="63"
      description="switch on: viscous torque of the MR fluid while the clutch is engaged, the second term of Eq. 3"
      causality="parameter"
      variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable
      name="enable_coil_lag"
      valueReference="64"
      description="switch on: L/R lag of the coil current behind the PWM average voltage (Eq. 9-10); off: I = U·d/R at once"
      causality="parameter"
      variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable
      name="enable_hysteresis"
      valueReference="65"
      description="switch on: magnetic hysteresis: force on falling current above rising current, no remanence at 0 A (Fig. 5(c), Fig. 7)"
      causality="parameter"
      variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable
      name="enable_thermal"
      valueReference="66"
      description="switch on: coil resistance rising with Joule heating (copper, first-order thermal mass)"
      causality="parameter"
      variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable
      name="enable_inertia"
      valueReference="67"
      description="switch on: inertia of pedal, gears and rotor as an equivalent mass at the force point; rotor only while the clutch is engaged"
      causality="parameter"
      variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable
      name="spring_stiffness"
      valueReference="68"
      description="return spring stiffness at the force point (spring effect)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="TranslationalSpringConstant" unit="N/m" start="100" min="0" max="1000000"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable
      name="friction_force"
      valueReference="69"
      description="sliding friction force at the pedal (friction effect)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="6.5" min="0" max="10000"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable
      name="friction_presliding_displacement"
      valueReference="70"
      description="displacement over which friction builds up after a reversal (friction effect)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.0002" min="0.000000001" max="1"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable
      name="viscosity"
      valueReference="71"
      description="apparent viscosity eta of the MR fluid (viscous effect)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="DynamicViscosity" unit="Pa.s" start="0.24" min="0" max="1000"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable
      name="hysteresis_weight"
      valueReference="72"
      description="weight w of the effective current I*(1 - w*z) (hysteresis effect)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="DimensionlessRatio" unit="1" start="0.06" min="0" max="0.999"/>
    </ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable
      name="hysteresis_rate"
      valueReference="73"
      description="rate kappa of the branch change with the current (hysteresis effect)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="ReciprocalCurrent" unit="1/A" start="8" min="0" max="10000"/>
    </ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable
      name="temperature_coefficient"
      valueReference="74"
      description="relative change of the coil resistance per kelvin (thermal effect)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="LinearTemperatureCoefficient" unit="1/K" start="0.00393" min="0" max="0.01"/>
    </ScalarVariable>
    <!-- index 76 -->
    <ScalarVariable
      name="thermal_resistance"
      valueReference="75"
      description="thermal resistance coil to ambient (thermal effect); with the effect on, supply_voltage^2 / coil_resistance times this must stay within 1000 K"
      causality="parameter"
      variability="tunable">
      <Real declaredType="ThermalResistance" unit="K/W" start="5" min="0.000001" max="1000000"/>
    </ScalarVariable>
    <!-- index 77 -->
    <ScalarVariable
      name="heat_capacity"
      valueReference="76"
      description="heat capacity of the coil (thermal effect)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="HeatCapacity" unit="J/K" start="60" min="0.000001" max="1000000000"/>
    </ScalarVariable>
    <!-- index 78 -->
    <ScalarVariable
      name="initial_temperature_rise"
      valueReference="77"
      description="coil temperature above the reference at the start (thermal effect)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="TemperatureDifference" unit="K" start="0" min="-199" max="1000"/>
    </ScalarVariable>
    <!-- index 79 -->
    <ScalarVariable
      name="pedal_mass"
      valueReference="78"
      description="pedal arm and shaft as an equivalent mass at the force point (inertia effect); a moving mass below 1e-6 kg counts as none"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Mass" unit="kg" start="0.22" min="0" max="1000"/>
    </ScalarVariable>
    <!-- index 80 -->
    <ScalarVariable
      name="rotor_mass"
      valueReference="79"
      description="rotor and gears as an equivalent mass at the force point while the clutch is engaged (inertia effect); a moving mass below 1e-6 kg counts as none"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Mass" unit="kg" start="0.33" min="0" max="1000"/>
    </ScalarVariable>
    <!-- index 81 -->
    <ScalarVariable
      name="noise_force"
      valueReference="80"
      description="standard deviation of the force sensor noise of the virtual rig (0 = off); the reading saturates at the sensor's full scale, +-1e9 N"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Force" unit="N" start="0" min="0" max="10000"/>
    </ScalarVariable>
    <!-- index 82 -->
    <ScalarVariable
      name="noise_current"
      valueReference="81"
      description="standard deviation of the current sensor noise of the virtual rig (0 = off); the reading saturates at the sensor's full scale, +-100 A"
      causality="parameter"
      variability="fixed">
      <Real declaredType="ElectricCurrent" unit="A" start="0" min="0" max="100"/>
    </ScalarVariable>
    <!-- index 83 -->
    <ScalarVariable
      name="noise_friction_fluctuation"
      valueReference="82"
      description="relative standard deviation of the friction force around its mean (0 = off)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="DimensionlessRatio" unit="1" start="0" min="0" max="10"/>
    </ScalarVariable>
    <!-- index 84 -->
    <ScalarVariable
      name="noise_friction_correlation_time"
      valueReference="83"
      description="correlation time of the friction fluctuation"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Time" unit="s" displayUnit="ms" start="0.05" min="0.000001" max="1000"/>
    </ScalarVariable>
    <!-- index 85 -->
    <ScalarVariable
      name="noise_seed"
      valueReference="84"
      description="seed of the virtual rig's random generator"
      causality="parameter"
      variability="fixed">
      <Integer start="1" min="0" max="2147483647"/>
    </ScalarVariable>
    <!-- index 86 -->
    <ScalarVariable
      name="parameter_file"
      valueReference="85"
      description="path of a parameter file (JSON, format mrpedal-parameters) whose values replace all parameters when set; relative paths are looked up in the FMU's resources folder, then the working directory; empty = none"
      causality="parameter"
      variability="fixed">
      <String start=""/>
    </ScalarVariable>
    <!-- index 87 -->
    <ScalarVariable
      name="spring_preload"
      valueReference="86"
      description="installed preload (pre-twist) of the return spring at the force point, carried by the end stop at rest (spring effect)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="8" min="0" max="10000"/>
    </ScalarVariable>
    <!-- index 88 -->
    <ScalarVariable
      name="stop_travel"
      valueReference="87"
      description="travel over which the elastic end stop at 0 m hands the pedal's load over to the foot (0 N at rest on the stop)"
      causality="parameter"
      variability="fixed">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0.00005" min="0" max="0.01"/>
    </ScalarVariable>
    <!-- index 89 -->
    <ScalarVariable
      name="contact_stiffness"
      valueReference="88"
      description="stiffness of the foot-pedal contact through which the pedal mass follows the imposed displacement (inertia effect)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="TranslationalSpringConstant" unit="N/m" start="30000" min="0.001" max="1000000000"/>
    </ScalarVariable>
    <!-- index 90 -->
    <ScalarVariable
      name="contact_retardation_time"
      valueReference="89"
      description="retardation time c/k of the foot-pedal contact, its damping over its stiffness (inertia effect)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Time" unit="s" displayUnit="ms" start="0.0027" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 91 -->
    <ScalarVariable
      name="sensor_force_offset"
      valueReference="90"
      description="force sensor zero offset: the reading is gain*force + offset (+ noise)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="0" min="-10000" max="10000"/>
    </ScalarVariable>
    <!-- index 92 -->
    <ScalarVariable
      name="sensor_force_gain"
      valueReference="91"
      description="force sensor gain (calibration factor): the reading is gain*force + offset (+ noise)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="DimensionlessRatio" unit="1" start="1" min="0.01" max="100"/>
    </ScalarVariable>
    <!-- index 93 -->
    <ScalarVariable
      name="sensor_displacement_offset"
      valueReference="92"
      description="encoder zero offset: the controller reads the pedal displacement plus this"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Length" unit="m" displayUnit="mm" start="0" min="-0.1" max="0.1"/>
    </ScalarVariable>
    <!-- index 94 -->
    <ScalarVariable
      name="sensor_current_offset"
      valueReference="93"
      description="current sensor zero offset: the reading (and the controller's feedback) is current + offset (+ noise)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="ElectricCurrent" unit="A" start="0" min="-10" max="10"/>
    </ScalarVariable>
    <!-- index 95 -->
    <ScalarVariable
      name="learned_map_rate"
      valueReference="94"
      description="rtzrc-learned-map: fraction of a press's mean force error at a node added to its correction at the release (0 = learning frozen)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="DimensionlessRatio" unit="1" start="0.6" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 96 -->
    <ScalarVariable
      name="learned_map_limit"
      valueReference="95"
      description="rtzrc-learned-map: largest force correction the learned map may hold at any displacement"
      causality="parameter"
      variability="tunable">
      <Real declaredType="Force" unit="N" start="60" min="0" max="500"/>
    </ScalarVariable>
    <!-- index 97 -->
    <ScalarVariable
      name="learned_map_lead"
      valueReference="96"
      description="rtzrc-learned-map: displacement prediction ahead of the encoder reading, in PWM periods (1: where the pedal is when Eq. 12 reaches the current)"
      causality="parameter"
      variability="tunable">
      <Real declaredType="DimensionlessRatio" unit="1" start="1" min="0" max="5"/>
    </ScalarVariable>
    <!-- index 98 -->
    <ScalarVariable
      name="learned_map_plausible_error"
      valueReference="97"
      description="rtzrc-learned-map: largest force error of a plausible force reading in a settled press, as a fraction of the reference force (plus 20 N); beyond it, or with no reading, the mode falls back to RTZRC"
      causality="parameter"
      variability="tunable">
      <Real declaredType="DimensionlessRatio" unit="1" start="0.25" min="0" max="100"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="5" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="6" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="7" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="8" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="9" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="10" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95 96 97 98"/>
      <Unknown index="3" dependencies="13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95 96 97 98"/>
      <Unknown index="4" dependencies="1 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95 96 97 98"/>
      <Unknown index="5" dependencies="1 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95 96 97 98"/>
      <Unknown index="6" dependencies="1 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95 96 97 98"/>
      <Unknown index="7" dependencies="1 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95 96 97 98"/>
      <Unknown index="8" dependencies="1 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95 96 97 98"/>
      <Unknown index="9" dependencies="1 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95 96 97 98"/>
      <Unknown index="10" dependencies="1 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95 96 97 98"/>
      <Unknown index="11" dependencies="13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95 96 97 98"/>
      <Unknown index="12" dependencies="13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95 96 97 98"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
