<?xml version="1.0"?>
<!--
  flightsim's Mars glider: the Mars airplane (mars_airplane.xml) without its motor and propeller, as the
  UAV would fly after its battery is drained; 4.0 kg, same aerodynamics (shared aero.xml).
  Structural frame: x aft from the nose, y right, z up, metres. Sizing and sources: docs/aircraft.md.
-->
<fdm_config name="mars_glider" version="2.0" release="BETA">
  <fileheader>
    <author>flightsim</author>
    <description>Mars glider: the Mars airplane without motor and propeller, 4.0 kg</description>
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
    <emptywt unit="KG"> 4.0 </emptywt>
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

  <system file="surfaces"/>

  <aerodynamics file="../mars_airplane/aero.xml"/>
</fdm_config>
