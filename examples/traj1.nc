%
(Traj I of the paper with phi = 90 deg: a semicircle of radius R = 200 mm in the plane)
(x = 0 through the cube centre, psi from 0 to 180 deg, p = R [0, cos psi, sin psi],)
(run at V = 1 m/s. The tool axis v = -[0, cos delta, sin delta] turns with)
(delta = 30 + 120 psi / 180 deg, a uniform turn about X: exactly the slerp from)
(A = -60 deg to A = 60 deg at B = 0, since v = Ry[B] Rx[A] [0, 0, -1] and A = delta - 90.)
(Coordinates in mm relative to the cube centre: read with origin = CUBE_CENTRE)
(= [-0.067, -0.067, -0.067] m, e.g. read_gcode[path, origin=CUBE_CENTRE].)
N10 G21 G90 G19
N20 G0 X0 Y200 Z0 A-60 B0              (the start, psi = 0, delta = 30 deg: positions only)
N30 G3 Y-200 Z0 J-200 K0 A60 B0 F60000 (YZ plane, counter-clockwise about +X, over +Z)
N40 M30
%
