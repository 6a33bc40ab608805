%
(A small pocket: arcs in the three planes [IJK and R forms], a helix, G91 moves, a rapid)
(and A/B tool tilts. Coordinates in mm relative to the cube centre: read with)
(origin = CUBE_CENTRE = [-0.067, -0.067, -0.067] m; every point stays within +-100 mm)
(of it, well inside the machine's 500 mm cube.)
N10 G21 G90 G17
N20 G0 X-40 Y0 Z30 A0 B0          (start above the pocket: positions only)
N30 G1 Z0 F30000                  (plunge at 0.5 m/s)
N40 G2 X0 Y40 I40 J0 A10          (G17 quarter, clockwise, IJK; the tool tilts about X)
N50 G3 X40 Y0 R-40                (G17 long arc of 270 deg, counter-clockwise, R < 0)
N60 G3 X40 Y0 Z-20 I-40 J0 F20000 (G17 helix: one full turn down, pitch 20 mm)
N70 G91 G1 X-10 Y10 B15           (incremental, to X30 Y10; B tilts about Y)
N80 X0 Y-10 Z-10                  ; incremental, to X30 Y0 Z-30
N90 G90 G18 G2 X0 Z-60 R30        (ZX plane, clockwise about +Y, short R arc)
N100 G19 G2 Y-30 Z-30 J0 K30 A0 B0 (YZ plane, clockwise about +X, quarter by IJK)
N110 G3 Y0 Z0 R30 A-10            (YZ plane, counter-clockwise, short R arc)
N120 G0 Z50                       (rapid retract)
N130 M30
%
