<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="uris_controller" guid="{d1a273cc-fe59-4841-b250-3005b0b418ff}" description="URIS AUV control architecture: obstacle avoidance, target following and target recovery behaviors, hybrid coordination, Q(lambda) learning" author="URIS co-simulation project" version="0.1.0" generationTool="uris fmi2" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="uris_controller" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="deg">
      <BaseUnit rad="1" factor="0.017453292519943295"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logTables" description="Loading and saving of Q-table files"/>
    <Category name="logStatusWarning" description="Warnings of the FMI interface"/>
    <Category name="logStatusError" description="Errors of the FMI interface (always sent)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="100000" stepSize="1"/>
  <ModelVariables>
    <ScalarVariable name="sonar_0" valueReference="0" description="Sonar range at bearing 0° (prow); 6 m = no echo" causality="input" variability="continuous">
      <Real unit="m" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_40" valueReference="1" description="Sonar range at bearing +40° (starboard); 6 m = no echo" causality="input" variability="continuous">
      <Real unit="m" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_m40" valueReference="2" description="Sonar range at bearing −40° (port); 6 m = no echo" causality="input" variability="continuous">
      <Real unit="m" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_90" valueReference="3" description="Sonar range at bearing +90° (starboard); 6 m = no echo" causality="input" variability="continuous">
      <Real unit="m" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_m90" valueReference="4" description="Sonar range at bearing −90° (port); 6 m = no echo" causality="input" variability="continuous">
      <Real unit="m" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_180" valueReference="5" description="Sonar range at bearing 180° (stern); 6 m = no echo" causality="input" variability="continuous">
      <Real unit="m" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="sonar_down" valueReference="6" description="Downward sonar range; 6 m = no echo" causality="input" variability="continuous">
      <Real unit="m" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="target_visible" valueReference="7" description="The tracking board sees the target" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="target_x" valueReference="8" description="Target X in the body frame (+ ahead)" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="target_y" valueReference="9" description="Target Y in the body frame (+ starboard)" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="target_z" valueReference="10" description="Target Z in the body frame (+ down)" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u_setpoint" valueReference="100" description="Normalized surge set-point in [−1, 1] for the coming interval" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="w_setpoint" valueReference="101" description="Normalized heave set-point in [−1, 1] (+ down) for the coming interval" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="r_setpoint" valueReference="102" description="Normalized yaw-rate set-point in [−1, 1] (+ to starboard) for the coming interval" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="act_oa_h" valueReference="103" description="Activation of obstacle avoidance, horizontal plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="act_oa_v" valueReference="104" description="Activation of obstacle avoidance, vertical plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="act_tf_h" valueReference="105" description="Activation of target following, horizontal plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="act_tf_v" valueReference="106" description="Activation of target following, vertical plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="act_tr_h" valueReference="107" description="Activation of target recovery, horizontal plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="act_tr_v" valueReference="108" description="Activation of target recovery, vertical plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="cl_oa_h" valueReference="109" description="Control level of obstacle avoidance, horizontal plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="cl_oa_v" valueReference="110" description="Control level of obstacle avoidance, vertical plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="cl_tf_h" valueReference="111" description="Control level of target following, horizontal plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="cl_tf_v" valueReference="112" description="Control level of target following, vertical plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="cl_tr_h" valueReference="113" description="Control level of target recovery, horizontal plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="cl_tr_v" valueReference="114" description="Control level of target recovery, vertical plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_reward" valueReference="115" description="Obstacle avoidance (h): reward at this step" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_avg_reward" valueReference="116" description="Obstacle avoidance (h): average reward of the last 500 active iterations" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_null_q" valueReference="117" description="Obstacle avoidance (h): share 0..1 of Q entries never updated" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_active_share" valueReference="118" description="Obstacle avoidance (h): share 0..1 of iterations active" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_reward" valueReference="119" description="Obstacle avoidance (v): reward at this step" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_avg_reward" valueReference="120" description="Obstacle avoidance (v): average reward of the last 500 active iterations" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_null_q" valueReference="121" description="Obstacle avoidance (v): share 0..1 of Q entries never updated" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_active_share" valueReference="122" description="Obstacle avoidance (v): share 0..1 of iterations active" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_reward" valueReference="123" description="Target following (h): reward at this step" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_avg_reward" valueReference="124" description="Target following (h): average reward of the last 500 active iterations" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_null_q" valueReference="125" description="Target following (h): share 0..1 of Q entries never updated" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_active_share" valueReference="126" description="Target following (h): share 0..1 of iterations active" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_reward" valueReference="127" description="Target following (v): reward at this step" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_avg_reward" valueReference="128" description="Target following (v): average reward of the last 500 active iterations" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_null_q" valueReference="129" description="Target following (v): share 0..1 of Q entries never updated" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_active_share" valueReference="130" description="Target following (v): share 0..1 of iterations active" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="act_guard_h" valueReference="131" description="Activation of the safety reflex, horizontal plane (0 while guard_range and guard_side_range are 0)" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="act_guard_v" valueReference="132" description="Activation of the safety reflex, vertical plane (0 while guard_down_range = 0)" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="cl_guard_h" valueReference="133" description="Control level of the safety reflex, horizontal plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="cl_guard_v" valueReference="134" description="Control level of the safety reflex, vertical plane" causality="output" variability="discrete">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="seed" valueReference="200" description="Seed of the controller&apos;s random generator (tie-breaking, ε-greedy)" causality="parameter" variability="fixed">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="learning" valueReference="201" description="Update the Q tables (false freezes them)" causality="parameter" variability="tunable">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="q_load_file" valueReference="202" description="Q-table file loaded at initialization (&quot;&quot; = start from empty tables)" causality="parameter" variability="fixed">
      <String start=""/>
    </ScalarVariable>
    <ScalarVariable name="q_save_file" valueReference="203" description="Q-table file written at termination (&quot;&quot; = none)" causality="parameter" variability="fixed">
      <String start=""/>
    </ScalarVariable>
    <ScalarVariable name="coordination" valueReference="210" description="Coordinator: 0 hybrid, 1 competitive, 2 cooperative" causality="parameter" variability="fixed">
      <Integer min="0" max="2" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_coding" valueReference="211" description="Obstacle avoidance (h) state coding: 0 X of the nearest fore/aft echo (0°, ±40°, 180°) and Y of the nearest lateral one (±40°, ±90°); 1 both of the single nearest echo" causality="parameter" variability="fixed">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="epsilon_iterations" valueReference="212" description="Iterations over which ε goes linearly from epsilon to epsilon_end (0 = ε is epsilon throughout)" causality="parameter" variability="fixed">
      <Integer min="0" max="2147483647" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="recovery_search" valueReference="213" description="Target recovery&apos;s search: 0 a whole turn counted in iterations, then advance on circles of alternating direction; 1 spin until the applied yaw-rate set-points have covered a whole turn (changing direction when obstacle avoidance turns the other way), then head for the bearing of the last sighting for a whole turn&apos;s iterations, and sweep again" causality="parameter" variability="fixed">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="guard_memory" valueReference="214" description="Safety reflex, astern from memory: iterations an echo is remembered (dead-reckoned in the body frame); when the rest of the hierarchy proposes to go astern, remembered echoes in the lane astern act like stern echoes; 0 = off" causality="parameter" variability="fixed">
      <Integer min="0" max="1000" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="alpha_iterations" valueReference="215" description="Iterations over which every learner&apos;s α goes linearly from its value to α·alpha_end (0 = constant α, the paper&apos;s)" causality="parameter" variability="fixed">
      <Integer min="0" max="2147483647" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_predict" valueReference="216" description="Target following (h): 0 codes the target seen (the paper&apos;s), 1 the target extrapolated one iteration ahead from the last two sightings, p + (p - p_prev) (the bearing&apos;s trend); the critic judges the target seen either way" causality="parameter" variability="fixed">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="recovery_pursue" valueReference="217" description="Target recovery, with recovery_search = 1: after a loss, first go to where the target was last seen (dead-reckoned from the set-points, guard_memory_step m per iteration at surge 1, recovery_r_angle rad at yaw rate 1) for at most this many iterations or until within 1.5 m of it, then sweep; 0 = no pursuit" causality="parameter" variability="fixed">
      <Integer min="0" max="1000" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="dominance_k" valueReference="300" description="Dominance exponent k of the hybrid nodes" causality="parameter" variability="fixed">
      <Real min="0" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="epsilon" valueReference="301" description="Probability of a random action (ε-greedy) at the first iteration" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="epsilon_end" valueReference="302" description="ε after epsilon_iterations iterations (linear schedule from epsilon); unused when epsilon_iterations = 0" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="trace_cutoff" valueReference="303" description="Eligibility traces at or below this are dropped (&lt; 1)" causality="parameter" variability="fixed">
      <Real min="0" start="0.0001"/>
    </ScalarVariable>
    <ScalarVariable name="guard_range" valueReference="304" description="Safety reflex (preprogrammed, above obstacle avoidance): full astern (ahead) when the prow (stern) sonar&apos;s echo is nearer than this; 0 = off" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="guard_span" valueReference="305" description="Safety reflex, horizontal: its activation rises from 0 at guard_range to 1 at guard_range − guard_span" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="guard_side_range" valueReference="306" description="Safety reflex, sides: stop and turn away when the nearest echo to port (−40°, −90°) or starboard (+40°, +90°) is nearer than this; 0 = off" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="guard_side_span" valueReference="307" description="Safety reflex, sides: its activation rises from 0 at guard_side_range to 1 at guard_side_range − guard_side_span" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="guard_down_range" valueReference="308" description="Safety reflex, vertical: full up when the down sonar reads less than this; 0 = off" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="guard_down_span" valueReference="309" description="Safety reflex, vertical: its activation rises from 0 at guard_down_range to 1 at guard_down_range − guard_down_span" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_lambda" valueReference="310" description="Obstacle avoidance (h): trace decay λ" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.8"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_gamma" valueReference="311" description="Obstacle avoidance (h): discount γ" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.7"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_alpha" valueReference="312" description="Obstacle avoidance (h): learning rate α (scaled by the control level)" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_lambda" valueReference="313" description="Obstacle avoidance (v): trace decay λ" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.8"/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_gamma" valueReference="314" description="Obstacle avoidance (v): discount γ" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.7"/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_alpha" valueReference="315" description="Obstacle avoidance (v): learning rate α (scaled by the control level)" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_lambda" valueReference="316" description="Target following (h): trace decay λ" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_gamma" valueReference="317" description="Target following (h): discount γ" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_alpha" valueReference="318" description="Target following (h): learning rate α (scaled by the control level)" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_lambda" valueReference="319" description="Target following (v): trace decay λ" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_gamma" valueReference="320" description="Target following (v): discount γ" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_alpha" valueReference="321" description="Target following (v): learning rate α (scaled by the control level)" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_act_range" valueReference="322" description="Obstacle avoidance (h): activation range: activation = clamp((range − d) / span, 0, 1)" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_act_span" valueReference="323" description="Obstacle avoidance (h): activation span: the activation reaches 1 at range − span" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_critic_far" valueReference="324" description="Obstacle avoidance (h): reward 0 beyond this distance" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_critic_near" valueReference="325" description="Obstacle avoidance (h): reward −1 beyond this distance (up to critic_far), −3 within it" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="2.5"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_echo_range" valueReference="326" description="Obstacle avoidance (h): sonar readings at or beyond this range are no echo" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_act_range" valueReference="327" description="Obstacle avoidance (v): activation range: activation = clamp((range − Z) / span, 0, 1)" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_act_span" valueReference="328" description="Obstacle avoidance (v): activation span: the activation reaches 1 at range − span" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="3"/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_critic_far" valueReference="329" description="Obstacle avoidance (v): reward 0 beyond this distance" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_critic_near" valueReference="330" description="Obstacle avoidance (v): reward −1 beyond this distance (up to critic_far), −3 within it" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="2.5"/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_echo_range" valueReference="331" description="Obstacle avoidance (v): sonar readings at or beyond this range are no echo" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_critic_far" valueReference="332" description="Target following (h): reward −7 beyond this distance" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="9"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_critic_mid" valueReference="333" description="Target following (h): reward −5 beyond this distance (up to critic_far)" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="5"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_critic_near" valueReference="334" description="Target following (h): reward −3 beyond this distance (up to critic_mid), 0 within it" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_critic_far" valueReference="335" description="Target following (v): reward −7 beyond this distance" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="9"/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_critic_mid" valueReference="336" description="Target following (v): reward −5 beyond this distance (up to critic_far)" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="5"/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_critic_near" valueReference="337" description="Target following (v): reward −3 beyond this distance (up to critic_mid), 0 within it" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_x_min" valueReference="338" description="Obstacle avoidance (h), state X: lower end of the binned range (values below fall into the first bin)" causality="parameter" variability="fixed">
      <Real unit="m" start="-6"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_x_max" valueReference="339" description="Obstacle avoidance (h), state X: upper end of the binned range (values above fall into the last bin)" causality="parameter" variability="fixed">
      <Real unit="m" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_y_min" valueReference="340" description="Obstacle avoidance (h), state Y: lower end of the binned range (values below fall into the first bin)" causality="parameter" variability="fixed">
      <Real unit="m" start="-5"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_y_max" valueReference="341" description="Obstacle avoidance (h), state Y: upper end of the binned range (values above fall into the last bin)" causality="parameter" variability="fixed">
      <Real unit="m" start="5"/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_z_min" valueReference="342" description="Obstacle avoidance (v), state Z: lower end of the binned range (values below fall into the first bin)" causality="parameter" variability="fixed">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_z_max" valueReference="343" description="Obstacle avoidance (v), state Z: upper end of the binned range (values above fall into the last bin)" causality="parameter" variability="fixed">
      <Real unit="m" start="6"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_x_min" valueReference="344" description="Target following (h), state X: lower end of the binned range (values below fall into the first bin)" causality="parameter" variability="fixed">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_x_max" valueReference="345" description="Target following (h), state X: upper end of the binned range (values above fall into the last bin)" causality="parameter" variability="fixed">
      <Real unit="m" start="20"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_yaw_min" valueReference="346" description="Target following (h), state yaw: lower end of the binned range (values below fall into the first bin)" causality="parameter" variability="fixed">
      <Real unit="deg" start="-30"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_yaw_max" valueReference="347" description="Target following (h), state yaw: upper end of the binned range (values above fall into the last bin)" causality="parameter" variability="fixed">
      <Real unit="deg" start="30"/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_pitch_min" valueReference="348" description="Target following (v), state pitch: lower end of the binned range (values below fall into the first bin)" causality="parameter" variability="fixed">
      <Real unit="deg" start="-22.5"/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_pitch_max" valueReference="349" description="Target following (v), state pitch: upper end of the binned range (values above fall into the last bin)" causality="parameter" variability="fixed">
      <Real unit="deg" start="22.5"/>
    </ScalarVariable>
    <ScalarVariable name="recovery_r" valueReference="350" description="Target recovery: normalized yaw-rate magnitude of the spin" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="recovery_w" valueReference="351" description="Target recovery: normalized heave magnitude" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="recovery_w_distance" valueReference="352" description="Target recovery: vertical distance per iteration at heave set-point 1; it heaves for ceil(|Z| / (recovery_w * recovery_w_distance)) iterations after a loss, then holds depth" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="recovery_r_angle" valueReference="353" description="Target recovery: yaw angle per iteration at yaw-rate set-point 1; a whole turn of the spin takes ceil(2 pi / (recovery_r * recovery_r_angle)) iterations" causality="parameter" variability="fixed">
      <Real unit="rad" min="0" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="recovery_u" valueReference="354" description="Target recovery: normalized surge set-point after a whole turn without a sighting (search phase)" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="guard_memory_width" valueReference="355" description="Safety reflex, astern from memory: half-width of the lane astern in which a remembered echo counts as a stern echo at its distance astern" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="guard_memory_step" valueReference="356" description="Safety reflex, astern from memory: distance the vehicle goes ahead in one iteration at surge set-point 1 (the dead reckoning that moves the remembered echoes; the yaw is recovery_r_angle per iteration at yaw-rate set-point 1)" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="guard_side_astern" valueReference="357" description="Safety reflex, sides: normalized surge astern of the side rule&apos;s response (stop and turn away) while the lane astern is clear; backing while turning away makes the sway of the turn (the Coriolis term) carry the hull away from the obstacle instead of towards it; 0 = stop" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="guard_side_clear" valueReference="358" description="Safety reflex, sides: the lane astern counts as clear for guard_side_astern when the stern sonar and every remembered echo in the lane (guard_memory_width) are farther than this" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="1.5"/>
    </ScalarVariable>
    <ScalarVariable name="alpha_end" valueReference="359" description="Learning-rate factor at the end of the schedule: every learner&apos;s α goes linearly from its value (oa_h_alpha …) to α·alpha_end over the first alpha_iterations iterations and stays there; unused when alpha_iterations = 0" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_desired_x" valueReference="360" description="Target following (h): the desired body-frame X of the target (Table 2: 4 m); the critic measures the distance of the target from (tf_h_desired_x, 0)" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_authority_astern" valueReference="361" description="Dead reckoning (directed search, reflex memory): share of recovery_r_angle the vehicle turns in an iteration at surge set-point -1 (the surge thrust leaves the thrusters less for the turn); linear between the points at surge -1, -0.5, 0 (1), 0.5, 1" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_authority_astern_half" valueReference="362" description="Dead reckoning: share of recovery_r_angle turned in an iteration at surge set-point -0.5" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_authority_ahead_half" valueReference="363" description="Dead reckoning: share of recovery_r_angle turned in an iteration at surge set-point 0.5" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_authority_ahead" valueReference="364" description="Dead reckoning: share of recovery_r_angle turned in an iteration at surge set-point 1" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="oa_h_untried" valueReference="365" description="Obstacle avoidance (h): the value the greedy choice gives an action never tried in the state (0, the paper&apos;s: untried actions first; below the rewards: known acceptable actions first)" causality="parameter" variability="fixed">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="oa_v_untried" valueReference="366" description="Obstacle avoidance (v): the value the greedy choice gives an action never tried in the state" causality="parameter" variability="fixed">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tf_h_untried" valueReference="367" description="Target following (h): the value the greedy choice gives an action never tried in the state" causality="parameter" variability="fixed">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tf_v_untried" valueReference="368" description="Target following (v): the value the greedy choice gives an action never tried in the state" causality="parameter" variability="fixed">
      <Real start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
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
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
    </Outputs>
    <InitialUnknowns>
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
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
