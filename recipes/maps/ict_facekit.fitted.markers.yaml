# facebake marker map: 41 markers of JawMoCap.trc (row 0) on neutral.obj (6706 welded vertices, 13120 triangles).
# Written by `facebake markers fit`; re-run it rather than editing by hand (see docs/markers.md).
# Landmarks: Chin, Leye_Inside, Leye_Outside, Mouth_Lend, Mouth_Rend, NoseHead, Reye_Inside, Reye_Outside.
# similarity: scale 0.949219, rotation 5.86 deg, landmark residual RMS 6.91 mm, max 13.44 mm (target); warp sigma 105.7 mm; 0 refinement passes; 12192 of 13120 triangles outer; face width 138.2 mm.
# point: mesh space (OBJ: file units). Comment: this mesh's triangle, barycentric, nearest vertex (0-based) | landmark or fitted | distance from the surface before projection and of the plain similarity image, in mm of the source face (mesh distance / scale) | flags.
markers:
  ForeHead_M:       { point: [0.806738649, 9.466011608, 9.616125562] }  # t 7636 bary [0.2347, 0.7653, 0.0000] | v 3824 | fitted | off 15.64 mm | similarity off 9.25 mm
  ForeHead_L:       { point: [4.578848064, 9.285334055, 7.805422385] }  # t 6720 bary [0.7574, 0.2426, 0.0000] | v 4103 | fitted | off 2.37 mm | similarity off 3.55 mm
  ForeHead_R:       { point: [-4.076480201, 9.430728089, 8.223568886] }  # t 2487 bary [0.0000, 0.9096, 0.0904] | v 1293 | fitted | off 4.99 mm | similarity off 0.08 mm
  Leyebrow_M:       { point: [3.676977095, 7.199034548, 9.500094821] }  # t 4865 bary [0.5230, 0.1060, 0.3710] | v 4320 | fitted | off 0.31 mm | similarity off 1.12 mm
  Leyebrow_Inside:  { point: [1.432486991, 6.804919106, 10.530117575] }  # t 8249 bary [0.2771, 0.6199, 0.1030] | v 3645 | fitted | off 0.59 mm | similarity off 2.78 mm
  Leyebrow_Outside: { point: [5.952044474, 5.923413727, 7.358688064] }  # t 8211 bary [0.7222, 0.0912, 0.1866] | v 3217 | fitted | off 5.23 mm | similarity off 5.26 mm
  Eyebrow_Center:   { point: [-0.075763155, 6.667247424, 10.616870169] }  # t 4021 bary [0.6898, 0.2528, 0.0574] | v 2138 | fitted | off 1.92 mm | similarity off 1.58 mm
  Reyebrow_M:       { point: [-4.035815815, 7.074561900, 9.292155500] }  # t 3996 bary [0.0350, 0.7075, 0.2575] | v 2125 | fitted | off 0.39 mm | similarity off 0.56 mm
  Reyebrow_Inside:  { point: [-2.189356355, 6.881001164, 10.356554951] }  # t 4008 bary [0.0259, 0.1006, 0.8735] | v 2024 | fitted | off 0.72 mm | similarity off 2.13 mm
  Reyebrow_Outside: { point: [-5.781907977, 6.249500801, 7.587876029] }  # t 3978 bary [0.2966, 0.1916, 0.5118] | v 2117 | fitted | off 3.23 mm | similarity off 3.41 mm
  NoseTop:          { point: [-0.127765697, 3.196442979, 11.044460648] }  # t 8664 bary [0.5089, 0.0454, 0.4457] | v 4512 | fitted | off 4.59 mm | similarity off 8.50 mm
  NoseHead:         { point: [0.066684612, -0.091243162, 13.028342323] }  # t 9728 bary [0.2588, 0.1251, 0.6161] | v 4553 | landmark | off 0.00 mm | similarity off 7.81 mm
  NoseHead_L:       { point: [2.079081156, 0.468788072, 10.220501075] }  # t 4340 bary [0.2713, 0.1668, 0.5619] | v 2313 | fitted | off 1.38 mm | similarity off 0.25 mm
  NoseHead_R:       { point: [-2.121821686, -0.101840873, 10.215289775] }  # t 90 bary [0.4597, 0.2506, 0.2897] | v 1135 | fitted | off 0.43 mm | similarity off 1.42 mm
  Leye_Up:          { point: [3.225040448, 4.672615550, 9.778032227] }  # t 7773 bary [0.3260, 0.1872, 0.4867] | v 3258 | fitted | off 6.29 mm | similarity off 2.73 mm
  Leye_Down:        { point: [3.158236482, 2.290260791, 9.425990523] }  # t 6414 bary [0.2101, 0.3343, 0.4556] | v 3301 | fitted | off 0.20 mm | similarity off 1.39 mm
  Leye_Inside:      { point: [0.920833858, 3.129385330, 10.123146029] }  # t 6342 bary [0.4627, 0.2639, 0.2734] | v 3533 | landmark | off 0.00 mm | similarity off 4.36 mm
  Leye_Outside:     { point: [5.461733626, 2.823791531, 7.932298037] }  # t 6568 bary [0.1023, 0.0609, 0.8368] | v 2279 | landmark | off 0.00 mm | similarity off 2.53 mm
  Reye_Up:          { point: [-3.362378817, 4.687766820, 9.766875561] }  # t 1258 bary [0.4246, 0.0000, 0.5754] | v 677 | fitted | off 6.58 mm | similarity off 3.48 mm
  Reye_Down:        { point: [-2.892914307, 1.986385085, 9.498378523] }  # t 4037 bary [0.1943, 0.7402, 0.0656] | v 1071 | fitted | off 1.65 mm | similarity off 2.91 mm
  Reye_Inside:      { point: [-0.837945922, 3.233035952, 10.212941676] }  # t 2100 bary [0.7639, 0.1183, 0.1178] | v 1316 | landmark | off 0.00 mm | similarity off 4.92 mm
  Reye_Outside:     { point: [-5.784795568, 3.032820182, 7.602614774] }  # t 2993 bary [0.5788, 0.1331, 0.2882] | v 1633 | landmark | off 0.00 mm | similarity off 2.48 mm
  Lcheek_Up:        { point: [5.461454426, 0.117569292, 8.616836168] }  # t 6597 bary [0.2032, 0.6618, 0.1350] | v 3425 | fitted | off 4.46 mm | similarity off 4.11 mm
  Lcheek_Down:      { point: [5.220270365, -2.654716172, 8.124189775] }  # t 6787 bary [0.1723, 0.4666, 0.3611] | v 3179 | fitted | off 6.16 mm | similarity off 6.52 mm
  Lcheek_Outside:   { point: [6.834600074, -0.255574341, 5.380007809] }  # t 6617 bary [0.4187, 0.1410, 0.4403] | v 3432 | fitted | off 8.35 mm | similarity off 7.21 mm
  Rcheek_Up:        { point: [-4.966428271, -0.147920687, 9.043399994] }  # t 318 bary [0.0639, 0.3566, 0.5795] | v 1204 | fitted | off 3.49 mm | similarity off 3.03 mm
  Rcheek_Down:      { point: [-5.271588480, -2.754239876, 8.015661075] }  # t 2552 bary [0.1124, 0.1558, 0.7318] | v 939 | fitted | off 4.92 mm | similarity off 4.72 mm
  Rcheek_Outside:   { point: [-6.988176886, 0.090694188, 4.806457218] }  # t 2390 bary [0.6113, 0.1182, 0.2706] | v 1217 | fitted | off 4.12 mm | similarity off 2.75 mm
  Mouth_Up:         { point: [0.047381935, -2.135413041, 11.637382405] }  # t 8722 bary [0.3906, 0.4581, 0.1513] | v 1 | fitted | off 0.60 mm | similarity off 2.57 mm
  Mouth_Down:       { point: [0.050285178, -5.516229602, 10.957139148] }  # t 5367 bary [0.4615, 0.2173, 0.3212] | v 7 | fitted | off 1.71 mm | similarity off 0.28 mm
  Mouth_UpL1:       { point: [1.868863943, -2.077412256, 10.923935323] }  # t 7271 bary [0.1680, 0.2804, 0.5516] | v 2338 | fitted | off 2.70 mm | similarity off 4.28 mm
  Mouth_Lend:       { point: [3.202343323, -3.528547160, 9.990670948] }  # t 4516 bary [0.1967, 0.3641, 0.4392] | v 2405 | landmark | off 0.00 mm | similarity off 1.56 mm
  Mouth_UpR1:       { point: [-1.759324519, -2.124476199, 11.016942476] }  # t 140 bary [0.7219, 0.2154, 0.0627] | v 97 | fitted | off 2.34 mm | similarity off 4.25 mm
  Mouth_Rend:       { point: [-3.264208649, -3.340339950, 10.006269858] }  # t 1234 bary [0.1316, 0.1135, 0.7549] | v 175 | landmark | off 0.00 mm | similarity off 0.85 mm
  Mouth_DownL:      { point: [1.817265509, -4.657618266, 10.690775349] }  # t 12443 bary [0.2487, 0.4884, 0.2629] | v 2442 | fitted | off 0.27 mm | similarity off 1.70 mm
  Mouth_DownR:      { point: [-1.755874261, -4.993415421, 10.597668411] }  # t 321 bary [0.4491, 0.4989, 0.0520] | v 451 | fitted | off 1.15 mm | similarity off 0.98 mm
  Chin:             { point: [-0.111361553, -7.626564512, 10.329728774] }  # t 953 bary [0.2484, 0.7272, 0.0244] | v 966 | landmark | off 0.00 mm | similarity off 4.95 mm
  Chin_R1:          { point: [-3.191825459, -6.928342788, 8.459043812] }  # t 672 bary [0.2470, 0.4391, 0.3140] | v 803 | fitted | off 0.82 mm | similarity off 1.27 mm
  Chin_R2:          { point: [-5.510202592, -4.326283108, 6.822218241] }  # t 3055 bary [0.2515, 0.7307, 0.0178] | v 1669 | fitted | off 6.36 mm | similarity off 5.45 mm
  Chin_L1:          { point: [3.110246361, -6.906063535, 8.648915849] }  # t 4909 bary [0.2587, 0.1285, 0.6128] | v 4390 | fitted | off 2.92 mm | similarity off 4.00 mm
  Chin_L2:          { point: [5.485022541, -4.777308467, 6.436898670] }  # t 5376 bary [0.2340, 0.1568, 0.6092] | v 3000 | fitted | off 11.17 mm | similarity off 10.01 mm
