<?xml version="1.0"?>
<!-- Brushless motor of the Mars airplane: 300 W shaft power at full throttle (our sizing: cruise at 3 km
     needs about 120 W of shaft power, docs/aircraft.md). -->
<electric_engine name="mars_motor_300w">
  <power unit="WATTS">300.0</power>
</electric_engine>
