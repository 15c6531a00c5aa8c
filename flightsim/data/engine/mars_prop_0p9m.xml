<?xml version="1.0"?>
<!--
  Mars airplane, 0.9 m two-blade, 110 g. Our own generic fixed-pitch propeller model (pitch/diameter about 1.1):
  CT(J) = 0.12 - 0.0889 J (zero thrust at J = 1.35), CP(J) = 0.075 - 0.03 J, so the efficiency J CT / CP
  peaks near 0.77 at J = 0.85; CP goes negative (windmilling) beyond J = 2.5. Compressibility at the tips is
  not modelled (the Mars propeller's helical tip Mach number is about 0.8 at cruise).
-->
<propeller name="mars_prop_0p9m" version="1.1">
  <ixx unit="KG*M2"> 0.005 </ixx>
  <diameter unit="M"> 0.9 </diameter>
  <numblades> 2 </numblades>
  <constspeed> 0 </constspeed>
  <table name="C_THRUST" type="internal">
    <tableData>
      0.00   0.1200
      0.10   0.1111
      0.20   0.1022
      0.30   0.0933
      0.40   0.0844
      0.50   0.0755
      0.60   0.0667
      0.70   0.0578
      0.80   0.0489
      0.90   0.0400
      1.00   0.0311
      1.10   0.0222
      1.20   0.0133
      1.30   0.0044
      1.40  -0.0022
      1.50  -0.0067
      1.60  -0.0111
      1.70  -0.0156
      1.80  -0.0200
      1.90  -0.0244
      2.00  -0.0289
      2.10  -0.0333
      2.20  -0.0378
      2.30  -0.0422
      2.40  -0.0467
      2.50  -0.0511
      2.60  -0.0556
      2.70  -0.0600
      2.80  -0.0645
      2.90  -0.0689
      3.00  -0.0733
    </tableData>
  </table>
  <table name="C_POWER" type="internal">
    <tableData>
      0.00   0.0750
      0.10   0.0720
      0.20   0.0690
      0.30   0.0660
      0.40   0.0630
      0.50   0.0600
      0.60   0.0570
      0.70   0.0540
      0.80   0.0510
      0.90   0.0480
      1.00   0.0450
      1.10   0.0420
      1.20   0.0390
      1.30   0.0360
      1.40   0.0330
      1.50   0.0300
      1.60   0.0270
      1.70   0.0240
      1.80   0.0210
      1.90   0.0180
      2.00   0.0150
      2.10   0.0120
      2.20   0.0090
      2.30   0.0060
      2.40   0.0030
      2.50   0.0000
      2.60  -0.0030
      2.70  -0.0060
      2.80  -0.0090
      2.90  -0.0120
      3.00  -0.0150
    </tableData>
  </table>
</propeller>
