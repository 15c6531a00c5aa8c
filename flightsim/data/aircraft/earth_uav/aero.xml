<?xml version="1.0"?>
<!--
  Aerodynamics of the small Earth fixed wing (2.0 kg, b = 1.6 m, S = 0.40 m^2, AR = 6.4, c = 0.25 m), our
  own estimates (docs/aircraft.md): Helmbold lift slope 2 pi AR / (2 + sqrt(AR^2 + 4)) = 4.7 /rad, taken
  as 4.5 /rad; CL0 = 0.30; CLmax 1.25 near 13 deg; CD0 = 0.030 at Re ~ 3e5 (foam airframe); K = 1 / (pi e AR),
  e = 0.83: 0.060; static margin 15 %; the Mars airplane's dimensionless damping and lateral derivatives.
  flightsim/rho-factor stays 1 on Earth.
-->
<aerodynamics>
  <function name="aero/qbar-eff-psf">
    <description>Dynamic pressure with the wrapper's density correction</description>
    <product>
      <property>aero/qbar-psf</property>
      <property>flightsim/rho-factor</property>
    </product>
  </function>
  <function name="aero/qbarS-eff-lbs">
    <product>
      <property>aero/qbar-eff-psf</property>
      <property>metrics/Sw-sqft</property>
    </product>
  </function>

  <function name="aero/cl-total">
    <description>Lift coefficient: CL(alpha) with stall, plus pitch-rate and elevator terms (JSBSim 1.3.3's
      aero/cl-squared stays 0 here, so the induced drag uses this coefficient)</description>
    <sum>
      <table>
      <independentVar lookup="row">aero/alpha-rad</independentVar>
      <tableData>
        -1.57  0.00
        -0.60 -0.45
        -0.35 -0.45
        -0.24 -0.65
        -0.20 -0.60
         0.00  0.30
         0.10  0.75
         0.20  1.20
         0.23  1.25
         0.27  1.15
         0.35  0.95
         0.60  0.85
         1.57  0.00
      </tableData>
      </table>
      <product>
        <property>aero/ci2vel</property>
        <property>velocities/q-aero-rad_sec</property>
        <value>5.0</value>
      </product>
      <product>
        <property>fcs/elevator-pos-rad</property>
        <value>0.40</value>
      </product>
    </sum>
  </function>

  <axis name="LIFT">
    <function name="aero/force/lift">
      <description>Lift: dynamic pressure x area x aero/cl-total</description>
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>aero/cl-total</property>
      </product>
    </function>
  </axis>

  <axis name="DRAG">
    <function name="aero/force/drag_polar">
      <description>Parabolic polar CD0 + K CL^2</description>
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <sum>
          <value>0.030</value>
          <product>
            <value>0.060</value>
            <pow>
              <property>aero/cl-total</property>
              <value>2.0</value>
            </pow>
          </product>
        </sum>
      </product>
    </function>
    <function name="aero/force/drag_stall">
      <description>Separated-flow drag beyond stall</description>
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <table>
          <independentVar lookup="row">aero/alpha-rad</independentVar>
          <tableData>
            -1.57 1.20
            -1.00 1.00
            -0.35 0.12
            -0.26 0.00
             0.24 0.00
             0.35 0.15
             1.00 1.00
             1.57 1.20
          </tableData>
        </table>
      </product>
    </function>
    <function name="aero/force/drag_beta">
      <description>Drag due to sideslip</description>
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>aero/mag-beta-rad</property>
        <property>aero/mag-beta-rad</property>
        <value>0.30</value>
      </product>
    </function>
  </axis>

  <axis name="SIDE">
    <function name="aero/force/side_beta">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>aero/beta-rad</property>
        <value>-0.35</value>
      </product>
    </function>
    <function name="aero/force/side_rudder">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>fcs/rudder-pos-rad</property>
        <value>0.12</value>
      </product>
    </function>
  </axis>

  <axis name="ROLL">
    <function name="aero/moment/roll_beta">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/bw-ft</property>
        <property>aero/beta-rad</property>
        <value>-0.06</value>
      </product>
    </function>
    <function name="aero/moment/roll_p">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/bw-ft</property>
        <property>aero/bi2vel</property>
        <property>velocities/p-aero-rad_sec</property>
        <value>-0.45</value>
      </product>
    </function>
    <function name="aero/moment/roll_r">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/bw-ft</property>
        <property>aero/bi2vel</property>
        <property>velocities/r-aero-rad_sec</property>
        <value>0.12</value>
      </product>
    </function>
    <function name="aero/moment/roll_aileron">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/bw-ft</property>
        <property>fcs/left-aileron-pos-rad</property>
        <value>0.18</value>
      </product>
    </function>
  </axis>

  <axis name="PITCH">
    <function name="aero/moment/pitch_basic">
      <description>Cm0 + Cm_alpha alpha</description>
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/cbarw-ft</property>
        <sum>
          <value>0.045</value>
          <product>
            <value>-0.68</value>
            <property>aero/alpha-rad</property>
          </product>
        </sum>
      </product>
    </function>
    <function name="aero/moment/pitch_q">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/cbarw-ft</property>
        <property>aero/ci2vel</property>
        <property>velocities/q-aero-rad_sec</property>
        <value>-12.0</value>
      </product>
    </function>
    <function name="aero/moment/pitch_alphadot">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/cbarw-ft</property>
        <property>aero/ci2vel</property>
        <property>aero/alphadot-rad_sec</property>
        <value>-4.0</value>
      </product>
    </function>
    <function name="aero/moment/pitch_elevator">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/cbarw-ft</property>
        <property>fcs/elevator-pos-rad</property>
        <value>-1.2</value>
      </product>
    </function>
  </axis>

  <axis name="YAW">
    <function name="aero/moment/yaw_beta">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/bw-ft</property>
        <property>aero/beta-rad</property>
        <value>0.07</value>
      </product>
    </function>
    <function name="aero/moment/yaw_r">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/bw-ft</property>
        <property>aero/bi2vel</property>
        <property>velocities/r-aero-rad_sec</property>
        <value>-0.09</value>
      </product>
    </function>
    <function name="aero/moment/yaw_p">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/bw-ft</property>
        <property>aero/bi2vel</property>
        <property>velocities/p-aero-rad_sec</property>
        <value>-0.03</value>
      </product>
    </function>
    <function name="aero/moment/yaw_rudder">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/bw-ft</property>
        <property>fcs/rudder-pos-rad</property>
        <value>-0.07</value>
      </product>
    </function>
    <function name="aero/moment/yaw_aileron">
      <product>
        <property>aero/qbarS-eff-lbs</property>
        <property>metrics/bw-ft</property>
        <property>fcs/left-aileron-pos-rad</property>
        <value>-0.008</value>
      </product>
    </function>
  </axis>
</aerodynamics>
