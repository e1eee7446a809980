# facebake marker map: 41 markers of JawMoCap.trc (row 0) on LeePerrySmith.obj (8838 welded vertices, 17672 triangles).
# Written by `facebake markers fit`; re-run it rather than editing by hand (see docs/markers.md).
# Landmarks: Chin, Leye_Inside, Leye_Outside, Mouth_Lend, Mouth_Rend, NoseHead, Reye_Inside, Reye_Outside.
# similarity: scale 17.165438, rotation 9.57 deg, landmark residual RMS 200.88 mm, max 283.27 mm (target); warp sigma 1937.6 mm; 0 refinement passes; 12517 of 17672 triangles outer; face width 2523.7 mm.
# point: mesh space (OBJ: file units). Comment: this mesh's triangle, barycentric, nearest vertex (0-based) | landmark or fitted | distance from the surface before projection and of the plain similarity image, in mm of the source face (mesh distance / scale) | flags.
markers:
  ForeHead_M:       { point: [-0.027823416, 3.334759718, 1.750887893] }  # t 10502 bary [0.1999, 0.4175, 0.3825] | v 5445 | fitted | off 18.05 mm | similarity off 17.54 mm
  ForeHead_L:       { point: [0.910833900, 2.899404109, 1.497323447] }  # t 10539 bary [0.1730, 0.1932, 0.6338] | v 5451 | fitted | off 18.31 mm | similarity off 16.97 mm
  ForeHead_R:       { point: [-1.041224587, 3.022229738, 1.557024323] }  # t 11975 bary [0.1445, 0.8146, 0.0409] | v 6154 | fitted | off 12.63 mm | similarity off 15.23 mm
  Leyebrow_M:       { point: [0.683980084, 2.495087308, 1.869016789] }  # t 10415 bary [0.0000, 0.6113, 0.3887] | v 5407 | fitted | off 13.92 mm | similarity off 9.23 mm
  Leyebrow_Inside:  { point: [0.131686491, 2.495935973, 2.115568330] }  # t 10371 bary [0.2371, 0.1164, 0.6466] | v 5383 | fitted | off 15.57 mm | similarity off 9.21 mm
  Leyebrow_Outside: { point: [1.042259228, 2.198558654, 1.421702143] }  # t 10477 bary [0.0767, 0.5254, 0.3980] | v 5424 | fitted | off 10.99 mm | similarity off 9.66 mm
  Eyebrow_Center:   { point: [-0.136470553, 2.429876384, 2.133987403] }  # t 10368 bary [0.4578, 0.5422, 0.0000] | v 5380 | fitted | off 15.48 mm | similarity off 8.77 mm
  Reyebrow_M:       { point: [-0.972302965, 2.450652686, 1.891415920] }  # t 11870 bary [0.7556, 0.0237, 0.2208] | v 6114 | fitted | off 12.53 mm | similarity off 10.34 mm
  Reyebrow_Inside:  { point: [-0.540237902, 2.467334867, 2.124161681] }  # t 11837 bary [0.3518, 0.2889, 0.3593] | v 6097 | fitted | off 15.31 mm | similarity off 9.54 mm
  Reyebrow_Outside: { point: [-1.237869066, 2.231442962, 1.546047854] }  # t 11929 bary [0.0955, 0.6440, 0.2605] | v 6138 | fitted | off 10.09 mm | similarity off 8.82 mm
  NoseTop:          { point: [-0.147570444, 1.770023752, 2.157347644] }  # t 11739 bary [0.4807, 0.3439, 0.1754] | v 6047 | fitted | off 1.81 mm | similarity off 4.32 mm
  NoseHead:         { point: [-0.087915003, 1.098693013, 2.593257904] }  # t 9751 bary [0.0000, 0.0000, 1.0000] | v 5093 | landmark | off 0.00 mm | similarity off 9.55 mm
  NoseHead_L:       { point: [0.296109480, 1.185912072, 1.997150222] }  # t 9954 bary [0.2327, 0.4727, 0.2947] | v 5207 | fitted | off 1.01 mm | similarity off 1.60 mm
  NoseHead_R:       { point: [-0.451449138, 1.059625416, 2.072183475] }  # t 11390 bary [0.1565, 0.0000, 0.8435] | v 5916 | fitted | off 1.32 mm | similarity off 0.38 mm
  Leye_Up:          { point: [0.461865008, 1.987913966, 1.670302033] }  # t 13782 bary [0.0000, 1.0000, 0.0000] | v 7023 | fitted | off 2.92 mm | similarity off 8.73 mm
  Leye_Down:        { point: [0.481796151, 1.507144892, 1.853074188] }  # t 9138 bary [0.2992, 0.2347, 0.4662] | v 4724 | fitted | off 2.63 mm | similarity off 1.67 mm
  Leye_Inside:      { point: [0.190000001, 1.669999997, 1.837995523] }  # t 9196 bary [0.0722, 0.4242, 0.5036] | v 4758 | landmark | off 0.00 mm | similarity off 6.47 mm
  Leye_Outside:     { point: [0.870000008, 1.659999998, 1.613267296] }  # t 9182 bary [0.1266, 0.3973, 0.4762] | v 4184 | landmark | off 0.00 mm | similarity off 3.73 mm
  Reye_Up:          { point: [-0.679625041, 1.922691360, 1.952870457] }  # t 10717 bary [0.5802, 0.0000, 0.4198] | v 5547 | fitted | off 12.10 mm | similarity off 7.26 mm
  Reye_Down:        { point: [-0.576694262, 1.442625902, 1.865826451] }  # t 11613 bary [0.8022, 0.1855, 0.0124] | v 5966 | fitted | off 3.01 mm | similarity off 3.93 mm
  Reye_Inside:      { point: [-0.370000000, 1.700000000, 1.841304190] }  # t 10648 bary [0.3423, 0.3663, 0.2914] | v 5508 | landmark | off 0.00 mm | similarity off 3.17 mm
  Reye_Outside:     { point: [-1.050000007, 1.659999994, 1.670171456] }  # t 10631 bary [0.4580, 0.1449, 0.3970] | v 4346 | landmark | off 0.00 mm | similarity off 4.16 mm
  Lcheek_Up:        { point: [0.884298764, 1.128155401, 1.708292365] }  # t 9337 bary [0.5722, 0.1471, 0.2806] | v 4840 | fitted | off 2.56 mm | similarity off 2.39 mm
  Lcheek_Down:      { point: [0.887242772, 0.612770042, 1.715677938] }  # t 12077 bary [0.2991, 0.5478, 0.1531] | v 6201 | fitted | off 6.54 mm | similarity off 7.61 mm
  Lcheek_Outside:   { point: [1.153379032, 1.038910032, 1.200103325] }  # t 12406 bary [0.2910, 0.2352, 0.4738] | v 4833 | fitted | off 8.74 mm | similarity off 8.99 mm
  Rcheek_Up:        { point: [-0.906538177, 1.048132114, 1.911072106] }  # t 11579 bary [0.5267, 0.1156, 0.3577] | v 5990 | fitted | off 3.55 mm | similarity off 3.34 mm
  Rcheek_Down:      { point: [-0.997038206, 0.542071832, 1.857505532] }  # t 12910 bary [0.1433, 0.5869, 0.2698] | v 6568 | fitted | off 9.85 mm | similarity off 8.62 mm
  Rcheek_Outside:   { point: [-1.372915827, 1.026422558, 1.247762743] }  # t 12872 bary [0.5666, 0.0841, 0.3493] | v 5583 | fitted | off 11.44 mm | similarity off 5.68 mm
  Mouth_Up:         { point: [-0.039037669, 0.700414612, 2.315077217] }  # t 9578 bary [0.2054, 0.5810, 0.2136] | v 5003 | fitted | off 1.48 mm | similarity off 3.21 mm
  Mouth_Down:       { point: [-0.018278213, 0.049568222, 2.204314985] }  # t 12348 bary [0.0000, 0.3157, 0.6843] | v 6336 | fitted | off 7.51 mm | similarity off 2.40 mm
  Mouth_UpL1:       { point: [0.267640587, 0.706056309, 2.158765684] }  # t 9454 bary [0.0000, 0.5819, 0.4181] | v 4946 | fitted | off 4.60 mm | similarity off 7.90 mm
  Mouth_Lend:       { point: [0.520000004, 0.409999999, 2.042557098] }  # t 12111 bary [0.2062, 0.6310, 0.1628] | v 6177 | landmark | off 0.00 mm | similarity off 0.84 mm
  Mouth_UpR1:       { point: [-0.353620304, 0.695626364, 2.245416043] }  # t 11063 bary [0.1842, 0.6608, 0.1549] | v 5701 | fitted | off 2.09 mm | similarity off 4.73 mm
  Mouth_Rend:       { point: [-0.539999993, 0.410000015, 2.121163697] }  # t 12572 bary [0.2492, 0.0642, 0.6866] | v 5776 | landmark | off 0.00 mm | similarity off 0.20 mm
  Mouth_DownL:      { point: [0.251837368, 0.237126380, 2.166464318] }  # t 12360 bary [0.3857, 0.3127, 0.3016] | v 6339 | fitted | off 4.16 mm | similarity off 3.00 mm
  Mouth_DownR:      { point: [-0.307383375, 0.172008807, 2.214277420] }  # t 12824 bary [0.0604, 0.0637, 0.8759] | v 6546 | fitted | off 3.73 mm | similarity off 0.06 mm
  Chin:             { point: [-0.050000006, -0.299999960, 2.254782781] }  # t 12806 bary [0.6404, 0.2092, 0.1504] | v 6328 | landmark | off 0.00 mm | similarity off 7.97 mm
  Chin_R1:          { point: [-0.594028836, -0.250640732, 1.976793771] }  # t 12791 bary [0.1032, 0.4190, 0.4777] | v 6475 | fitted | off 4.14 mm | similarity off 5.77 mm
  Chin_R2:          { point: [-1.039128828, 0.175645424, 1.693690142] }  # t 12525 bary [0.1500, 0.7462, 0.1038] | v 6393 | fitted | off 12.68 mm | similarity off 9.38 mm
  Chin_L1:          { point: [0.514062557, -0.182065259, 1.913079818] }  # t 12319 bary [0.4932, 0.4418, 0.0650] | v 6321 | fitted | off 2.10 mm | similarity off 5.73 mm
  Chin_L2:          { point: [0.947264661, 0.186703431, 1.461732720] }  # t 12057 bary [0.6494, 0.2717, 0.0789] | v 6187 | fitted | off 11.71 mm | similarity off 11.50 mm
