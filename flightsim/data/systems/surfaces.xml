<?xml version="1.0"?>
<!--
  Control surfaces of flightsim's fixed-wing aircraft: normalized commands in [-1, 1] through a first-order
  servo lag (time constant 40 ms; the elevator adds fcs/pitch-trim-cmd-norm, which JSBSim's trim sets) to deflections of at most 20 deg (0.35 rad). Positive elevator is
  trailing edge down (nose down), positive aileron rolls right, positive rudder yaws left.
  flightsim/rho-factor is the wrapper's density correction (1 unless the wrapper sets it).
-->
<system name="surfaces">
  <property value="1.0">flightsim/rho-factor</property>
  <channel name="surfaces">
    <summer name="fcs/elevator-sum">
      <input>fcs/elevator-cmd-norm</input>
      <input>fcs/pitch-trim-cmd-norm</input>
      <clipto><min>-1.0</min><max>1.0</max></clipto>
    </summer>
    <lag_filter name="fcs/elevator-servo">
      <input>fcs/elevator-sum</input>
      <c1>25.0</c1>
      <clipto><min>-1.0</min><max>1.0</max></clipto>
    </lag_filter>
    <pure_gain name="fcs/elevator-deflection">
      <input>fcs/elevator-servo</input>
      <gain>0.35</gain>
      <output>fcs/elevator-pos-rad</output>
    </pure_gain>
    <lag_filter name="fcs/aileron-servo">
      <input>fcs/aileron-cmd-norm</input>
      <c1>25.0</c1>
      <clipto><min>-1.0</min><max>1.0</max></clipto>
    </lag_filter>
    <pure_gain name="fcs/aileron-deflection">
      <input>fcs/aileron-servo</input>
      <gain>0.35</gain>
      <output>fcs/left-aileron-pos-rad</output>
    </pure_gain>
    <lag_filter name="fcs/rudder-servo">
      <input>fcs/rudder-cmd-norm</input>
      <c1>25.0</c1>
      <clipto><min>-1.0</min><max>1.0</max></clipto>
    </lag_filter>
    <pure_gain name="fcs/rudder-deflection">
      <input>fcs/rudder-servo</input>
      <gain>0.35</gain>
      <output>fcs/rudder-pos-rad</output>
    </pure_gain>
  </channel>
</system>
