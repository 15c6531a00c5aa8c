<?xml version="1.0"?>
<!--
  Mars for JSBSim: IAU/IAG 2015 reference ellipsoid radii (Archinal et al. 2018, Celest. Mech. Dyn. Astr.
  130:22) rounded to 0.1 km; GM and J2 rounded from JPL's Mars gravity-field solutions; rotation from the
  sidereal day of 88642.66 s.
  The atmosphere is JSBSim's FGMars model (the NASA Glenn curve fit).
-->
<planet name="Mars">
  <equatorial_radius unit="KM">3396.2</equatorial_radius>
  <polar_radius unit="KM">3376.2</polar_radius>
  <rotation_rate unit="RAD/SEC">7.0882181e-5</rotation_rate>
  <GM unit="M3/SEC2">4.2828372e13</GM>
  <J2>1.9605e-3</J2>
  <atmosphere model="Mars"/>
</planet>
