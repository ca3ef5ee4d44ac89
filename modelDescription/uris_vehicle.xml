<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="uris_vehicle" guid="{3371cbe4-8131-d7ac-0625-33bc667eb66c}" description="URIS AUV: 4-DOF dynamics, thrusters, onboard velocity controller, pool with obstacles and a moving target, 7 sonars and a tracking camera with seeded noise" version="0.1.0" generationTool="uris fmi2" variableNamingConvention="flat" numberOfEventIndicators="19">
  <ModelExchange modelIdentifier="uris_vehicle" needsExecutionTool="false" completedIntegratorStepNotNeeded="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <CoSimulation modelIdentifier="uris_vehicle" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="kg/s">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="kg/s2">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="kg/m">
      <BaseUnit kg="1" m="-1"/>
    </Unit>
    <Unit name="N.m.s">
      <BaseUnit kg="1" m="2" s="-1"/>
    </Unit>
    <Unit name="N.m.s2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
    </Unit>
    <Unit name="N/s">
      <BaseUnit kg="1" m="1" s="-3"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Scenario loading, collisions"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusError" description="Errors"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="100000" stepSize="1"/>
  <ModelVariables>
    <ScalarVariable name="u_setpoint" valueReference="1" description="Surge set-point, normalized: 1 = u_max forward" causality="input" variability="continuous">
      <Real unit="1" min="-1" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="w_setpoint" valueReference="2" description="Heave set-point, normalized: 1 = w_max downwards" causality="input" variability="continuous">
      <Real unit="1" min="-1" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="r_setpoint" valueReference="3" description="Yaw-rate set-point, normalized: 1 = r_max to starboard" causality="input" variability="continuous">
      <Real unit="1" min="-1" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_0" valueReference="10" description="Sonar range, body bearing 0 deg (ahead)" causality="output" variability="discrete">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_40" valueReference="11" description="Sonar range, body bearing +40 deg (starboard bow)" causality="output" variability="discrete">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_m40" valueReference="12" description="Sonar range, body bearing -40 deg (port bow)" causality="output" variability="discrete">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_90" valueReference="13" description="Sonar range, body bearing +90 deg (starboard)" causality="output" variability="discrete">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_m90" valueReference="14" description="Sonar range, body bearing -90 deg (port)" causality="output" variability="discrete">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_180" valueReference="15" description="Sonar range, body bearing 180 deg (astern)" causality="output" variability="discrete">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_down" valueReference="16" description="Sonar range, pointing down" causality="output" variability="discrete">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="target_x" valueReference="17" description="Target X in the body frame (camera), 0 when not visible" causality="output" variability="discrete">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="target_y" valueReference="18" description="Target Y in the body frame (camera), 0 when not visible" causality="output" variability="discrete">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="target_z" valueReference="19" description="Target Z in the body frame (camera), 0 when not visible" causality="output" variability="discrete">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="20" description="Ground truth: north position" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="21" description="Ground truth: east position" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="z" valueReference="22" description="Ground truth: depth (positive down)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="psi" valueReference="23" description="Ground truth: heading (not wrapped)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="24" description="Ground truth: surge velocity" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="25" description="Ground truth: sway velocity" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="w" valueReference="26" description="Ground truth: heave velocity (positive down)" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="r" valueReference="27" description="Ground truth: yaw rate" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="target_world_x" valueReference="28" description="Ground truth: target north position" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="target_world_y" valueReference="29" description="Ground truth: target east position" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="target_world_z" valueReference="30" description="Ground truth: target depth" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="thrust_port" valueReference="31" description="Thrust of the port horizontal thruster" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thrust_stbd" valueReference="32" description="Thrust of the starboard horizontal thruster" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thrust_vert_port" valueReference="33" description="Thrust of the port vertical thruster (+ pushes down)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="thrust_vert_stbd" valueReference="34" description="Thrust of the starboard vertical thruster (+ pushes down)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="target_visible" valueReference="40" description="The camera sees the target" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="collisions" valueReference="41" description="Number of collisions so far: new contacts with a wall, the bottom or an obstacle (the water surface is not a collision)" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="seed" valueReference="100" description="Seed of the sensor noise generator" causality="parameter" variability="fixed">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="scenario" valueReference="101" description="Scenario JSON file, absolute or relative to the resources directory, or world:SEED for a generated world; empty = resources/scenario.json, else the built-in default" causality="parameter" variability="fixed">
      <String start=""/>
    </ScalarVariable>
    <ScalarVariable name="internal_step" valueReference="110" description="Internal RK4 step (at least 1e-6 s; a step may take at most 1e7 sub-steps and samples)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.000001" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="sensor_period" valueReference="111" description="Sensors are sampled at t0 + k*sensor_period and held (at least 1e-6 s)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.000001" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="mass" valueReference="120" description="Rigid-body mass m" causality="parameter" variability="fixed">
      <Real unit="kg" start="30"/>
    </ScalarVariable>
    <ScalarVariable name="buoyancy_margin" valueReference="121" description="Buoyancy margin B - W (positive floats)" causality="parameter" variability="fixed">
      <Real unit="N" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="X_udot" valueReference="122" description="Added mass in surge" causality="parameter" variability="fixed">
      <Real unit="kg" start="-15"/>
    </ScalarVariable>
    <ScalarVariable name="Y_vdot" valueReference="123" description="Added mass in sway" causality="parameter" variability="fixed">
      <Real unit="kg" start="-15"/>
    </ScalarVariable>
    <ScalarVariable name="Z_wdot" valueReference="124" description="Added mass in heave" causality="parameter" variability="fixed">
      <Real unit="kg" start="-15"/>
    </ScalarVariable>
    <ScalarVariable name="I_z" valueReference="125" description="Moment of inertia about the body z axis" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="N_rdot" valueReference="126" description="Added inertia in yaw" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="-0.1"/>
    </ScalarVariable>
    <ScalarVariable name="X_u" valueReference="127" description="Linear damping in surge" causality="parameter" variability="fixed">
      <Real unit="kg/s" start="-8"/>
    </ScalarVariable>
    <ScalarVariable name="Y_v" valueReference="128" description="Linear damping in sway" causality="parameter" variability="fixed">
      <Real unit="kg/s" start="-8"/>
    </ScalarVariable>
    <ScalarVariable name="Z_w" valueReference="129" description="Linear damping in heave" causality="parameter" variability="fixed">
      <Real unit="kg/s" start="-10"/>
    </ScalarVariable>
    <ScalarVariable name="X_uabsu" valueReference="130" description="Quadratic damping in surge X_u|u|" causality="parameter" variability="fixed">
      <Real unit="kg/m" start="-30"/>
    </ScalarVariable>
    <ScalarVariable name="Y_vabsv" valueReference="131" description="Quadratic damping in sway Y_v|v|" causality="parameter" variability="fixed">
      <Real unit="kg/m" start="-30"/>
    </ScalarVariable>
    <ScalarVariable name="Z_wabsw" valueReference="132" description="Quadratic damping in heave Z_w|w|" causality="parameter" variability="fixed">
      <Real unit="kg/m" start="-35"/>
    </ScalarVariable>
    <ScalarVariable name="N_r" valueReference="133" description="Linear damping in yaw" causality="parameter" variability="fixed">
      <Real unit="N.m.s" start="-1.5"/>
    </ScalarVariable>
    <ScalarVariable name="N_rabsr" valueReference="134" description="Quadratic damping in yaw N_r|r|" causality="parameter" variability="fixed">
      <Real unit="N.m.s2" start="-3"/>
    </ScalarVariable>
    <ScalarVariable name="thruster_arm" valueReference="135" description="Lateral offset of each horizontal thruster" causality="parameter" variability="fixed">
      <Real unit="m" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="thrust_fwd" valueReference="136" description="Thrust at command +1" causality="parameter" variability="fixed">
      <Real unit="N" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="thrust_rev" valueReference="137" description="Thrust magnitude at command -1" causality="parameter" variability="fixed">
      <Real unit="N" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="dead_zone" valueReference="138" description="Commands with |c| below this give no thrust" causality="parameter" variability="fixed">
      <Real start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="thruster_tau" valueReference="139" description="Time constant of the thrust lag" causality="parameter" variability="fixed">
      <Real unit="s" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="u_max" valueReference="140" description="Surge speed of set-point 1" causality="parameter" variability="fixed">
      <Real unit="m/s" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="w_max" valueReference="141" description="Heave speed of set-point 1" causality="parameter" variability="fixed">
      <Real unit="m/s" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="r_max" valueReference="142" description="Yaw rate of set-point 1" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="Kp_u" valueReference="143" description="Surge loop proportional gain (N per m/s)" causality="parameter" variability="fixed">
      <Real unit="kg/s" start="60"/>
    </ScalarVariable>
    <ScalarVariable name="Ki_u" valueReference="144" description="Surge loop integral gain (N per m)" causality="parameter" variability="fixed">
      <Real unit="kg/s2" start="30"/>
    </ScalarVariable>
    <ScalarVariable name="Kp_w" valueReference="145" description="Heave loop proportional gain (N per m/s)" causality="parameter" variability="fixed">
      <Real unit="kg/s" start="60"/>
    </ScalarVariable>
    <ScalarVariable name="Ki_w" valueReference="146" description="Heave loop integral gain (N per m)" causality="parameter" variability="fixed">
      <Real unit="kg/s2" start="30"/>
    </ScalarVariable>
    <ScalarVariable name="Kp_r" valueReference="147" description="Yaw loop proportional gain (N.m per rad/s)" causality="parameter" variability="fixed">
      <Real unit="N.m.s" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="Ki_r" valueReference="148" description="Yaw loop integral gain (N.m per rad)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="aw_tau" valueReference="149" description="Anti-windup tracking time constant" causality="parameter" variability="fixed">
      <Real unit="s" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="radius" valueReference="150" description="Collision sphere radius" causality="parameter" variability="fixed">
      <Real unit="m" start="0.25"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_max_range" valueReference="151" description="Sonar maximum range (no echo reads this)" causality="parameter" variability="fixed">
      <Real unit="m" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_half_angle" valueReference="152" description="Half-angle of the sonar beams (down: cone; horizontal: fan in yaw)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.04363323129985824"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_noise_sd" valueReference="153" description="Standard deviation of the sonar noise" causality="parameter" variability="fixed">
      <Real unit="m" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="camera_range" valueReference="154" description="Camera range" causality="parameter" variability="fixed">
      <Real unit="m" start="20"/>
    </ScalarVariable>
    <ScalarVariable name="camera_fov_h" valueReference="155" description="Camera half field of view, horizontal" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.5235987755982988"/>
    </ScalarVariable>
    <ScalarVariable name="camera_fov_v" valueReference="156" description="Camera half field of view, vertical" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.39269908169872414"/>
    </ScalarVariable>
    <ScalarVariable name="camera_noise_rel" valueReference="157" description="Camera noise standard deviation relative to the distance" causality="parameter" variability="fixed">
      <Real start="0.02"/>
    </ScalarVariable>
    <ScalarVariable name="integ_u" valueReference="50" description="Onboard controller: surge integrator" causality="local" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="integ_w" valueReference="51" description="Onboard controller: heave integrator" causality="local" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="integ_r" valueReference="52" description="Onboard controller: yaw integrator" causality="local" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="x_disp" valueReference="53" description="Displacement north from the start position (the state behind x)" causality="local" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y_disp" valueReference="54" description="Displacement east from the start position (the state behind y)" causality="local" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="z_disp" valueReference="55" description="Displacement down from the start position (the state behind z)" causality="local" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="der(x_disp)" valueReference="60" description="State derivative" causality="local" variability="continuous">
      <Real unit="m/s" derivative="76"/>
    </ScalarVariable>
    <ScalarVariable name="der(y_disp)" valueReference="61" description="State derivative" causality="local" variability="continuous">
      <Real unit="m/s" derivative="77"/>
    </ScalarVariable>
    <ScalarVariable name="der(z_disp)" valueReference="62" description="State derivative" causality="local" variability="continuous">
      <Real unit="m/s" derivative="78"/>
    </ScalarVariable>
    <ScalarVariable name="der(psi)" valueReference="63" description="State derivative" causality="local" variability="continuous">
      <Real unit="rad/s" derivative="17"/>
    </ScalarVariable>
    <ScalarVariable name="der(u)" valueReference="64" description="State derivative" causality="local" variability="continuous">
      <Real unit="m/s2" derivative="18"/>
    </ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="65" description="State derivative" causality="local" variability="continuous">
      <Real unit="m/s2" derivative="19"/>
    </ScalarVariable>
    <ScalarVariable name="der(w)" valueReference="66" description="State derivative" causality="local" variability="continuous">
      <Real unit="m/s2" derivative="20"/>
    </ScalarVariable>
    <ScalarVariable name="der(r)" valueReference="67" description="State derivative" causality="local" variability="continuous">
      <Real unit="rad/s2" derivative="21"/>
    </ScalarVariable>
    <ScalarVariable name="der(thrust_port)" valueReference="68" description="State derivative" causality="local" variability="continuous">
      <Real unit="N/s" derivative="25"/>
    </ScalarVariable>
    <ScalarVariable name="der(thrust_stbd)" valueReference="69" description="State derivative" causality="local" variability="continuous">
      <Real unit="N/s" derivative="26"/>
    </ScalarVariable>
    <ScalarVariable name="der(thrust_vert_port)" valueReference="70" description="State derivative" causality="local" variability="continuous">
      <Real unit="N/s" derivative="27"/>
    </ScalarVariable>
    <ScalarVariable name="der(thrust_vert_stbd)" valueReference="71" description="State derivative" causality="local" variability="continuous">
      <Real unit="N/s" derivative="28"/>
    </ScalarVariable>
    <ScalarVariable name="der(integ_u)" valueReference="72" description="State derivative" causality="local" variability="continuous">
      <Real unit="m/s" derivative="73"/>
    </ScalarVariable>
    <ScalarVariable name="der(integ_w)" valueReference="73" description="State derivative" causality="local" variability="continuous">
      <Real unit="m/s" derivative="74"/>
    </ScalarVariable>
    <ScalarVariable name="der(integ_r)" valueReference="74" description="State derivative" causality="local" variability="continuous">
      <Real unit="rad/s" derivative="75"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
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
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
    </Outputs>
    <Derivatives>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
      <Unknown index="90"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
    </Derivatives>
    <InitialUnknowns>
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
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
      <Unknown index="90"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
