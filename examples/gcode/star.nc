(rprkin example: a five-pointed star, 20 mm to its points, inside a circle, with a dwell at each point of the star)
G21 G90 G17
M3 S1000 (spindle on: skipped with a warning)
G0 X20.000 Y40.000
G1 F900
G1 X15.510 Y26.180
G1 X0.979 Y26.180
G4 P0.2
G1 X12.735 Y17.639
G1 X8.244 Y3.820
G4 P0.2
G1 X20.000 Y12.361
G1 X31.756 Y3.820
G4 P0.2
G1 X27.265 Y17.639
G1 X39.021 Y26.180
G4 P0.2
G1 X24.490 Y26.180
G1 X20.000 Y40.000
G4 P0.2
G3 X20.000 Y40.000 I0 J-20.000 (the circle round the points, counter-clockwise)
M5
M30
