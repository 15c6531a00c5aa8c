<?xml version="1.0"?>
<!--
  flightsim's small Earth fixed wing for approaches: 2.0 kg, span 1.6 m, wing area 0.40 m^2, 250 W electric
  tractor propeller, tricycle gear, cruise 18 m/s, approach 14 m/s.
  Structural frame: x aft from the nose, y right, z up, metres. Sizing and sources: docs/aircraft.md.
-->
<fdm_config name="earth_uav" version="2.0" release="BETA">
  <fileheader>
    <author>flightsim</author>
    <description>Small Earth fixed wing, 2.0 kg, electric tractor propeller</description>
  </fileheader>

  <metrics>
    <wingarea unit="M2"> 0.40 </wingarea>
    <wingspan unit="M"> 1.6 </wingspan>
    <chord unit="M"> 0.25 </chord>
    <htailarea unit="M2"> 0.07 </htailarea>
    <htailarm unit="M"> 0.65 </htailarm>
    <vtailarea unit="M2"> 0.035 </vtailarea>
    <vtailarm unit="M"> 0.65 </vtailarm>
    <location name="AERORP" unit="M"> <x> 0.28 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <location name="EYEPOINT" unit="M"> <x> 0.10 </x> <y> 0.0 </y> <z> 0.05 </z> </location>
    <location name="VRP" unit="M"> <x> 0.28 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </metrics>

  <mass_balance>
    <ixx unit="KG*M2"> 0.09 </ixx>
    <iyy unit="KG*M2"> 0.07 </iyy>
    <izz unit="KG*M2"> 0.15 </izz>
    <ixz unit="KG*M2"> 0.0 </ixz>
    <emptywt unit="KG"> 2.0 </emptywt>
    <location name="CG" unit="M"> <x> 0.28 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </mass_balance>

  <ground_reactions>
    <!-- tricycle gear, wheels 0.12 m below the CG -->
    <contact type="BOGEY" name="nose_wheel">
      <location unit="M"> <x> 0.08 </x> <y> 0.0 </y> <z> -0.12 </z> </location>
      <static_friction> 0.6 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.05 </rolling_friction>
      <spring_coeff unit="N/M"> 1500 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 50 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="left_main">
      <location unit="M"> <x> 0.33 </x> <y> -0.15 </y> <z> -0.12 </z> </location>
      <static_friction> 0.6 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.05 </rolling_friction>
      <spring_coeff unit="N/M"> 1500 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 50 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="right_main">
      <location unit="M"> <x> 0.33 </x> <y> 0.15 </y> <z> -0.12 </z> </location>
      <static_friction> 0.6 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.05 </rolling_friction>
      <spring_coeff unit="N/M"> 1500 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 50 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
  </ground_reactions>

  <propulsion>
    <engine file="earth_motor_250w">
      <thruster file="earth_prop_11in">
        <location unit="M"> <x> -0.02 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
        <orient unit="DEG"> <roll> 0 </roll> <pitch> 0 </pitch> <yaw> 0 </yaw> </orient>
        <sense> 1 </sense>
        <p_factor> 0.0 </p_factor>
      </thruster>
    </engine>
  </propulsion>

  <system file="surfaces"/>

  <aerodynamics file="aero.xml"/>
</fdm_config>
