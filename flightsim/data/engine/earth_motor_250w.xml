<?xml version="1.0"?>
<!-- Brushless motor of the small Earth fixed-wing: 250 W shaft power at full throttle. -->
<electric_engine name="earth_motor_250w">
  <power unit="WATTS">250.0</power>
</electric_engine>
