<?xml version="1.0"?>
<!--
  flightsim's Earth multirotor for vertical landings: a 1.5 kg X-layout quadrotor, 0.45 m motor to motor.
  Rotors are ideal thrusters: <external_reactions> forces along body -z at the four motor positions, each
  0..9 N through a 50 ms first-order lag (rotor spin-up); hover needs 1.5 * 9.81 / 36 = 0.41 of full thrust.
  External-reaction magnitudes are pounds-force in JSBSim 1.3.3, hence the 9 N = 2.0233 lbf gains.
  Rotor reaction torque: 0.016 N m per N of thrust (rotors 1, 2 counter-clockwise from above, 3, 4 clockwise).
  Rotor 1 front right, 2 aft left, 3 front left, 4 aft right. Structural frame: x aft, y right, z up, metres,
  CG at the origin.
-->
<fdm_config name="earth_quad" version="2.0" release="BETA">
  <fileheader>
    <author>flightsim</author>
    <description>1.5 kg quadrotor with ideal rotors</description>
  </fileheader>

  <metrics>
    <wingarea unit="M2"> 0.05 </wingarea>
    <wingspan unit="M"> 0.45 </wingspan>
    <chord unit="M"> 0.45 </chord>
    <location name="AERORP" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <location name="EYEPOINT" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <location name="VRP" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </metrics>

  <mass_balance>
    <ixx unit="KG*M2"> 0.020 </ixx>
    <iyy unit="KG*M2"> 0.020 </iyy>
    <izz unit="KG*M2"> 0.035 </izz>
    <emptywt unit="KG"> 1.5 </emptywt>
    <location name="CG" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </mass_balance>

  <ground_reactions>
    <!-- four landing-gear feet 0.15 m below the CG -->
    <contact type="BOGEY" name="front_right_foot">
      <location unit="M"> <x> -0.120 </x> <y> 0.120 </y> <z> -0.15 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.5 </rolling_friction>
      <spring_coeff unit="N/M"> 3000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 60 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="front_left_foot">
      <location unit="M"> <x> -0.120 </x> <y> -0.120 </y> <z> -0.15 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.5 </rolling_friction>
      <spring_coeff unit="N/M"> 3000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 60 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="aft_left_foot">
      <location unit="M"> <x> 0.120 </x> <y> -0.120 </y> <z> -0.15 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.5 </rolling_friction>
      <spring_coeff unit="N/M"> 3000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 60 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="aft_right_foot">
      <location unit="M"> <x> 0.120 </x> <y> 0.120 </y> <z> -0.15 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.5 </rolling_friction>
      <spring_coeff unit="N/M"> 3000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 60 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
  </ground_reactions>

  <external_reactions>
    <force name="rotor1" frame="BODY">
      <location unit="M"> <x> -0.1591 </x> <y> 0.1591 </y> <z> 0.0 </z> </location>
      <direction> <x> 0.0 </x> <y> 0.0 </y> <z> -1.0 </z> </direction>
    </force>
    <force name="rotor2" frame="BODY">
      <location unit="M"> <x> 0.1591 </x> <y> -0.1591 </y> <z> 0.0 </z> </location>
      <direction> <x> 0.0 </x> <y> 0.0 </y> <z> -1.0 </z> </direction>
    </force>
    <force name="rotor3" frame="BODY">
      <location unit="M"> <x> -0.1591 </x> <y> -0.1591 </y> <z> 0.0 </z> </location>
      <direction> <x> 0.0 </x> <y> 0.0 </y> <z> -1.0 </z> </direction>
    </force>
    <force name="rotor4" frame="BODY">
      <location unit="M"> <x> 0.1591 </x> <y> 0.1591 </y> <z> 0.0 </z> </location>
      <direction> <x> 0.0 </x> <y> 0.0 </y> <z> -1.0 </z> </direction>
    </force>
    <moment name="rotor-torque" frame="BODY">
      <direction> <x> 0.0 </x> <y> 0.0 </y> <z> 1.0 </z> </direction>
    </moment>
  </external_reactions>

  <flight_control name="rotors">
  <property value="0.0">fcs/rotor-1-cmd-norm</property>
  <property value="0.0">fcs/rotor-2-cmd-norm</property>
  <property value="0.0">fcs/rotor-3-cmd-norm</property>
  <property value="0.0">fcs/rotor-4-cmd-norm</property>
    <channel name="rotors">
    <lag_filter name="fcs/rotor-1-norm">
      <input>fcs/rotor-1-cmd-norm</input>
      <c1>20.0</c1>
      <clipto><min>0.0</min><max>1.0</max></clipto>
    </lag_filter>
    <pure_gain name="fcs/rotor-1-thrust-lbs">
      <input>fcs/rotor-1-norm</input>
      <gain>2.023280</gain>
      <output>external_reactions/rotor1/magnitude</output>
    </pure_gain>
    <lag_filter name="fcs/rotor-2-norm">
      <input>fcs/rotor-2-cmd-norm</input>
      <c1>20.0</c1>
      <clipto><min>0.0</min><max>1.0</max></clipto>
    </lag_filter>
    <pure_gain name="fcs/rotor-2-thrust-lbs">
      <input>fcs/rotor-2-norm</input>
      <gain>2.023280</gain>
      <output>external_reactions/rotor2/magnitude</output>
    </pure_gain>
    <lag_filter name="fcs/rotor-3-norm">
      <input>fcs/rotor-3-cmd-norm</input>
      <c1>20.0</c1>
      <clipto><min>0.0</min><max>1.0</max></clipto>
    </lag_filter>
    <pure_gain name="fcs/rotor-3-thrust-lbs">
      <input>fcs/rotor-3-norm</input>
      <gain>2.023280</gain>
      <output>external_reactions/rotor3/magnitude</output>
    </pure_gain>
    <lag_filter name="fcs/rotor-4-norm">
      <input>fcs/rotor-4-cmd-norm</input>
      <c1>20.0</c1>
      <clipto><min>0.0</min><max>1.0</max></clipto>
    </lag_filter>
    <pure_gain name="fcs/rotor-4-thrust-lbs">
      <input>fcs/rotor-4-norm</input>
      <gain>2.023280</gain>
      <output>external_reactions/rotor4/magnitude</output>
    </pure_gain>
    <summer name="fcs/rotor-yaw-torque-sum">
      <input>-fcs/rotor-1-thrust-lbs</input>
      <input>-fcs/rotor-2-thrust-lbs</input>
      <input>fcs/rotor-3-thrust-lbs</input>
      <input>fcs/rotor-4-thrust-lbs</input>
    </summer>
    <pure_gain name="fcs/rotor-yaw-torque-lbsft">
      <input>fcs/rotor-yaw-torque-sum</input>
      <gain>0.052493</gain>
      <output>external_reactions/rotor-torque/magnitude-lbsft</output>
    </pure_gain>
    </channel>
  </flight_control>

  <aerodynamics>
    <!-- body drag CD A = 0.05 m^2 (CD = 1 on the reference area) and rotational damping of the rotors,
         0.02 N m s/rad about x and y, 0.01 about z (our estimates for a 0.45 m quadrotor) -->
    <axis name="DRAG">
      <function name="aero/force/body_drag">
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <value>1.0</value>
        </product>
      </function>
    </axis>
    <axis name="ROLL">
      <function name="aero/moment/roll_damping">
        <product>
          <property>velocities/p-rad_sec</property>
          <value>-0.014751</value>
        </product>
      </function>
    </axis>
    <axis name="PITCH">
      <function name="aero/moment/pitch_damping">
        <product>
          <property>velocities/q-rad_sec</property>
          <value>-0.014751</value>
        </product>
      </function>
    </axis>
    <axis name="YAW">
      <function name="aero/moment/yaw_damping">
        <product>
          <property>velocities/r-rad_sec</property>
          <value>-0.007376</value>
        </product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
