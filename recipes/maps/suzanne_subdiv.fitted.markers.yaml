# facebake marker map: 41 markers of JawMoCap.trc (row 0) on suzanne_subdiv.obj (2946 welded vertices, 5808 triangles).
# Written by `facebake markers fit`; re-run it rather than editing by hand (see docs/markers.md).
# Landmarks: Chin, Leye_Inside, Leye_Outside, Mouth_Lend, Mouth_Rend, NoseHead, Reye_Inside, Reye_Outside.
# similarity: scale 978.676843, rotation 173.95 deg, landmark residual RMS 23646.73 mm, max 34342.65 mm (target); warp sigma 117963.3 mm; 0 refinement passes; 5428 of 5808 triangles outer; face width 123959.4 mm.
# point: mesh space (OBJ: file units). Comment: this mesh's triangle, barycentric, nearest vertex (0-based) | landmark or fitted | distance from the surface before projection and of the plain similarity image, in mm of the source face (mesh distance / scale) | flags.
markers:
  ForeHead_M:       { point: [-24.088638306, 72.395790100, -74.283866882] }  # t 872 bary [0.0000, 1.0000, 0.0000] | v 1171 | fitted | off 49.09 mm | similarity off 21.92 mm | FLAG: a midline forehead marker 25932.9 mm off the midline (tolerance 9916.7 mm)
  ForeHead_L:       { point: [-32.329296784, 71.660518661, -69.683567016] }  # t 2819 bary [0.4175, 0.5463, 0.0362] | v 2543 | fitted | off 32.79 mm | similarity off 7.43 mm
  ForeHead_R:       { point: [31.301990509, 72.604125977, -72.239669800] }  # t 860 bary [0.0000, 0.0000, 1.0000] | v 2544 | fitted | off 36.01 mm | similarity off 10.31 mm
  Leyebrow_M:       { point: [-35.945105674, 68.144242801, -74.523408298] }  # t 849 bary [0.7488, 0.2470, 0.0042] | v 826 | fitted | off 6.13 mm | similarity off 3.11 mm
  Leyebrow_Inside:  { point: [-17.912860072, 64.911911705, -80.198372600] }  # t 895 bary [0.0461, 0.0000, 0.9539] | v 1172 | fitted | off 4.64 mm | similarity off 8.55 mm
  Leyebrow_Outside: { point: [-56.621193764, 54.022685997, -60.995922871] }  # t 2838 bary [0.6701, 0.2720, 0.0579] | v 494 | fitted | off 4.71 mm | similarity off 11.76 mm
  Eyebrow_Center:   { point: [13.194858896, 60.676195896, -76.966773741] }  # t 904 bary [0.4335, 0.0697, 0.4968] | v 817 | fitted | off 14.45 mm | similarity off 11.45 mm | FLAG: a midline brow marker -11641.4 mm off the midline (tolerance 9916.7 mm)
  Reyebrow_M:       { point: [38.346481291, 66.132835450, -74.515286910] }  # t 858 bary [0.5820, 0.2271, 0.1909] | v 824 | fitted | off 5.70 mm | similarity off 2.63 mm
  Reyebrow_Inside:  { point: [22.493827736, 65.743383003, -81.567276986] }  # t 882 bary [0.9603, 0.0000, 0.0397] | v 820 | fitted | off 1.57 mm | similarity off 9.99 mm
  Reyebrow_Outside: { point: [55.574104617, 55.406261009, -64.438622002] }  # t 2846 bary [0.5373, 0.2519, 0.2108] | v 493 | fitted | off 4.49 mm | similarity off 9.82 mm
  NoseTop:          { point: [0.620258989, 24.940253391, -77.583197303] }  # t 1223 bary [0.0982, 0.4544, 0.4473] | v 1236 | fitted | off 8.17 mm | similarity off 21.16 mm
  NoseHead:         { point: [-0.000106012, -20.577042072, -82.466621287] }  # t 1715 bary [0.0000, 1.0000, 0.0000] | v 2638 | landmark | off 0.00 mm | similarity off 29.84 mm
  NoseHead_L:       { point: [-16.404314412, -14.669076066, -71.982124229] }  # t 1881 bary [0.5353, 0.1412, 0.3236] | v 1130 | fitted | off 2.58 mm | similarity off 5.92 mm
  NoseHead_R:       { point: [15.868858554, -22.665807187, -71.271213712] }  # t 1769 bary [0.1452, 0.8548, 0.0000] | v 2651 | fitted | off 4.14 mm | similarity off 8.39 mm
  Leye_Up:          { point: [-32.718702859, 43.207733698, -72.034641284] }  # t 267 bary [0.0649, 0.7102, 0.2249] | v 2472 | fitted | off 0.84 mm | similarity off 8.95 mm
  Leye_Down:        { point: [-30.226173701, 7.392497442, -73.638937007] }  # t 96 bary [0.5498, 0.2712, 0.1789] | v 951 | fitted | off 3.34 mm | similarity off 0.20 mm
  Leye_Inside:      { point: [-10.000000001, 22.000000030, -76.157900553] }  # t 1200 bary [0.2856, 0.3569, 0.3575] | v 1237 | landmark | off 0.00 mm | similarity off 7.03 mm
  Leye_Outside:     { point: [-62.000000183, 21.999999954, -65.499831279] }  # t 2291 bary [0.3350, 0.3854, 0.2796] | v 2250 | landmark | off 0.00 mm | similarity off 10.06 mm
  Reye_Up:          { point: [33.182815244, 41.870491143, -73.291264477] }  # t 287 bary [0.3296, 0.4741, 0.1963] | v 1030 | fitted | off 0.22 mm | similarity off 8.00 mm
  Reye_Down:        { point: [26.992922291, 3.993699500, -72.442863371] }  # t 1143 bary [0.5223, 0.2970, 0.1807] | v 1225 | fitted | off 0.63 mm | similarity off 2.99 mm
  Reye_Inside:      { point: [10.000000000, 22.000000012, -76.157923826] }  # t 1213 bary [0.2856, 0.3575, 0.3569] | v 1240 | landmark | off 0.00 mm | similarity off 8.27 mm
  Reye_Outside:     { point: [61.999999947, 22.000000013, -65.499869919] }  # t 2299 bary [0.2796, 0.3854, 0.3350] | v 2249 | landmark | off 0.00 mm | similarity off 9.49 mm
  Lcheek_Up:        { point: [-45.029376326, -9.423321758, -57.543201951] }  # t 730 bary [0.4553, 0.3303, 0.2144] | v 1128 | fitted | off 8.80 mm | similarity off 10.26 mm
  Lcheek_Down:      { point: [-30.551116980, -50.625730337, -55.796819893] }  # t 3203 bary [0.1354, 0.5316, 0.3330] | v 2520 | fitted | off 11.21 mm | similarity off 23.65 mm
  Lcheek_Outside:   { point: [-51.869798497, -6.803575429, -36.287454524] }  # t 4018 bary [0.0000, 0.4269, 0.5731] | v 298 | fitted | off 10.64 mm | similarity off 12.55 mm
  Rcheek_Up:        { point: [37.815016680, -11.408658098, -58.792545476] }  # t 716 bary [0.5551, 0.3977, 0.0471] | v 848 | fitted | off 14.92 mm | similarity off 13.60 mm
  Rcheek_Down:      { point: [31.358741878, -54.757656508, -56.265328363] }  # t 3210 bary [0.0467, 0.7536, 0.1998] | v 1126 | fitted | off 10.12 mm | similarity off 24.02 mm
  Rcheek_Outside:   { point: [55.390704535, -4.818290758, -34.356983856] }  # t 4027 bary [0.1375, 0.3861, 0.4763] | v 2105 | fitted | off 11.91 mm | similarity off 13.76 mm
  Mouth_Up:         { point: [-0.750103123, -48.756960840, -74.623448871] }  # t 1395 bary [0.2880, 0.5825, 0.1295] | v 2628 | fitted | off 6.40 mm | similarity off 14.07 mm
  Mouth_Down:       { point: [-0.913701246, -87.868609802, -68.749934504] }  # t 1969 bary [0.5847, 0.0000, 0.4153] | v 639 | fitted | off 4.69 mm | similarity off 1.52 mm
  Mouth_UpL1:       { point: [-14.880517237, -46.532469836, -72.710045507] }  # t 1331 bary [0.1506, 0.0815, 0.7679] | v 1257 | fitted | off 5.33 mm | similarity off 11.81 mm
  Mouth_Lend:       { point: [-12.000000009, -78.000000013, -71.832669058] }  # t 1931 bary [0.2227, 0.0046, 0.7727] | v 1253 | landmark | off 0.00 mm | similarity off 7.69 mm | FLAG: should be farther from the midline than Mouth_UpL1 but is 3612.5 mm nearer; should be farther from the midline than Mouth_DownL but is 2615.8 mm nearer
  Mouth_UpR1:       { point: [13.953456741, -48.745405955, -73.065725548] }  # t 1341 bary [0.4628, 0.0172, 0.5200] | v 1261 | fitted | off 5.35 mm | similarity off 11.87 mm
  Mouth_Rend:       { point: [12.000000006, -78.000000009, -71.832670039] }  # t 1939 bary [0.7728, 0.0047, 0.2226] | v 1255 | landmark | off 0.00 mm | similarity off 9.53 mm | FLAG: should be farther from the midline than Mouth_UpR1 but is 1275.6 mm nearer; should be farther from the midline than Mouth_DownR but is 1236.4 mm nearer
  Mouth_DownL:      { point: [-14.603062040, -77.725736554, -71.120540794] }  # t 1306 bary [0.1154, 0.2736, 0.6110] | v 1253 | fitted | off 0.47 mm | similarity off 1.20 mm | FLAG: a lower-lip marker 204.4 mm above the line through the mouth corners (on the upper lip?)
  Mouth_DownR:      { point: [13.136855990, -82.835355034, -70.423351532] }  # t 1312 bary [0.1523, 0.0185, 0.8292] | v 2573 | fitted | off 0.92 mm | similarity off 0.48 mm
  Chin:             { point: [0.000000013, -95.000000224, -62.614178157] }  # t 598 bary [0.0000, 0.5846, 0.4154] | v 1098 | landmark | off 0.00 mm | similarity off 0.91 mm
  Chin_R1:          { point: [22.902329744, -95.375044885, -52.528964341] }  # t 3069 bary [0.4321, 0.0917, 0.4762] | v 1108 | fitted | off 4.62 mm | similarity off 0.65 mm
  Chin_R2:          { point: [31.612648637, -69.492336392, -47.125246534] }  # t 3110 bary [0.1039, 0.8961, 0.0000] | v 2181 | fitted | off 10.51 mm | similarity off 28.72 mm
  Chin_L1:          { point: [-22.601032864, -95.441748114, -52.926522709] }  # t 3056 bary [0.3394, 0.5019, 0.1587] | v 1105 | fitted | off 1.58 mm | similarity off 0.32 mm
  Chin_L2:          { point: [-29.167720300, -68.209063042, -42.606295774] }  # t 3098 bary [0.3765, 0.1244, 0.4991] | v 2769 | fitted | off 10.95 mm | similarity off 29.47 mm
