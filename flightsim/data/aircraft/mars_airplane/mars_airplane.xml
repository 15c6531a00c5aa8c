<?xml version="1.0"?>
<!--
  flightsim's Mars airplane: a 4.2 kg electric propeller airplane of the class of the UAV the Mars radar
  altimeter paper was designed for (span 2.4 m, wing area 1.0 m^2, cruise 0.2 to 10 km).
  Structural frame: x aft from the nose, y right, z up, metres. Sizing and sources: docs/aircraft.md.
-->
<fdm_config name="mars_airplane" version="2.0" release="BETA">
  <fileheader>
    <author>flightsim</author>
    <description>Mars airplane, 4.2 kg, electric tractor propeller</description>
  </fileheader>

  <metrics>
    <wingarea unit="M2"> 1.0 </wingarea>
    <wingspan unit="M"> 2.4 </wingspan>
    <chord unit="M"> 0.417 </chord>
    <htailarea unit="M2"> 0.18 </htailarea>
    <htailarm unit="M"> 1.0 </htailarm>
    <vtailarea unit="M2"> 0.08 </vtailarea>
    <vtailarm unit="M"> 1.0 </vtailarm>
    <location name="AERORP" unit="M"> <x> 0.32 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <location name="EYEPOINT" unit="M"> <x> 0.10 </x> <y> 0.0 </y> <z> 0.05 </z> </location>
    <location name="VRP" unit="M"> <x> 0.32 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </metrics>

  <mass_balance>
    <ixx unit="KG*M2"> 0.80 </ixx>
    <iyy unit="KG*M2"> 0.35 </iyy>
    <izz unit="KG*M2"> 1.10 </izz>
    <ixz unit="KG*M2"> 0.0 </ixz>
    <emptywt unit="KG"> 4.2 </emptywt>
    <location name="CG" unit="M"> <x> 0.32 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </mass_balance>

  <ground_reactions>
    <!-- belly skids: a nose skid and two wing-root skids, 0.10 m below the CG -->
    <contact type="BOGEY" name="nose_skid">
      <location unit="M"> <x> 0.05 </x> <y> 0.0 </y> <z> -0.10 </z> </location>
      <static_friction> 0.6 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.5 </rolling_friction>
      <spring_coeff unit="N/M"> 2000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 100 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="left_skid">
      <location unit="M"> <x> 0.42 </x> <y> -0.15 </y> <z> -0.10 </z> </location>
      <static_friction> 0.6 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.5 </rolling_friction>
      <spring_coeff unit="N/M"> 2000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 100 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="right_skid">
      <location unit="M"> <x> 0.42 </x> <y> 0.15 </y> <z> -0.10 </z> </location>
      <static_friction> 0.6 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.5 </rolling_friction>
      <spring_coeff unit="N/M"> 2000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 100 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
  </ground_reactions>

  <propulsion>
    <engine file="mars_motor_300w">
      <thruster file="mars_prop_0p9m">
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
