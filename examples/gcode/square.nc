(rprkin example: a 40 mm square from the program's zero, counter-clockwise)
G21 G90 G17
G0 X0 Y0
G1 X40 F1200
Y40
X0
Y0
M2
