(rprkin example: a circle of radius 20 mm about X20 Y20, clockwise from its left side)
G21 G90 G17
G0 X0 Y20
G2 X0 Y20 I20 J0 F1200
M2
