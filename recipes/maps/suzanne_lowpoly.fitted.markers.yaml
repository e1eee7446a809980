# facebake marker map: 41 markers of JawMoCap.trc (row 0) on suzanne_lowpoly.obj (505 welded vertices, 968 triangles).
# Written by `facebake markers fit`; re-run it rather than editing by hand (see docs/markers.md).
# Landmarks: Chin, Leye_Inside, Leye_Outside, Mouth_Lend, Mouth_Rend, NoseHead, Reye_Inside, Reye_Outside.
# similarity: scale 8.778528, rotation 177.42 deg, landmark residual RMS 215.69 mm, max 318.54 mm (target); warp sigma 1061.0 mm; 0 refinement passes; 936 of 968 triangles outer; face width 1387.1 mm.
# point: mesh space (OBJ: file units). Comment: this mesh's triangle, barycentric, nearest vertex (0-based) | landmark or fitted | distance from the surface before projection and of the plain similarity image, in mm of the source face (mesh distance / scale) | flags.
markers:
  ForeHead_M:       { point: [-0.043740058, 0.638542261, 0.941146545] }  # t 114 bary [0.7334, 0.2666, 0.0000] | v 175 | fitted | off 12.86 mm | similarity off 4.72 mm
  ForeHead_L:       { point: [-0.362801179, 0.542216492, 0.835793074] }  # t 127 bary [0.0000, 0.2807, 0.7193] | v 85 | fitted | off 10.28 mm | similarity off 8.29 mm
  ForeHead_R:       { point: [0.337747289, 0.569749346, 0.870242928] }  # t 120 bary [0.7101, 0.2899, 0.0000] | v 84 | fitted | off 12.10 mm | similarity off 10.85 mm
  Leyebrow_M:       { point: [-0.276095363, 0.644545035, 0.626789125] }  # t 131 bary [0.6335, 0.2850, 0.0816] | v 168 | fitted | off 12.08 mm | similarity off 15.00 mm
  Leyebrow_Inside:  { point: [-0.121100708, 0.735114444, 0.576817726] }  # t 238 bary [0.5430, 0.2931, 0.1639] | v 185 | fitted | off 5.87 mm | similarity off 13.43 mm
  Leyebrow_Outside: { point: [-0.319479424, 0.570312194, 0.483564709] }  # t 552 bary [0.0000, 0.1787, 0.8213] | v 81 | fitted | off 24.85 mm | similarity off 23.14 mm
  Eyebrow_Center:   { point: [0.009561008, 0.742673533, 0.555846446] }  # t 249 bary [0.0816, 0.5311, 0.3873] | v 188 | fitted | off 4.59 mm | similarity off 10.09 mm
  Reyebrow_M:       { point: [0.289331370, 0.623918111, 0.594785973] }  # t 129 bary [0.4038, 0.4574, 0.1388] | v 82 | fitted | off 15.20 mm | similarity off 17.89 mm
  Reyebrow_Inside:  { point: [0.188907870, 0.713817822, 0.571161720] }  # t 237 bary [0.4928, 0.3151, 0.1922] | v 165 | fitted | off 7.90 mm | similarity off 14.21 mm
  Reyebrow_Outside: { point: [0.321386050, 0.570312240, 0.496148585] }  # t 129 bary [0.7725, 0.0000, 0.2275] | v 80 | fitted | off 23.60 mm | similarity off 25.42 mm
  NoseTop:          { point: [0.020052043, 0.823926374, 0.189672446] }  # t 297 bary [0.7313, 0.1591, 0.1096] | v 198 | fitted | off 0.03 mm | similarity off 11.04 mm
  NoseHead:         { point: [0.000000000, 0.771908458, -0.227095610] }  # t 216 bary [0.0000, 0.1149, 0.8851] | v 177 | landmark | off 0.00 mm | similarity off 29.34 mm
  NoseHead_L:       { point: [-0.177426425, 0.742187977, -0.154784324] }  # t 31 bary [0.4112, 0.0000, 0.5888] | v 15 | fitted | off 4.60 mm | similarity off 5.50 mm
  NoseHead_R:       { point: [0.158696786, 0.746896381, -0.219698853] }  # t 29 bary [0.0861, 0.8077, 0.1062] | v 20 | fitted | off 4.74 mm | similarity off 4.81 mm
  Leye_Up:          { point: [-0.243305972, 0.643577064, 0.372375961] }  # t 322 bary [0.5210, 0.0000, 0.4790] | v 209 | fitted | off 8.24 mm | similarity off 12.98 mm
  Leye_Down:        { point: [-0.300543879, 0.691168266, 0.081484236] }  # t 135 bary [0.5997, 0.1480, 0.2523] | v 146 | fitted | off 4.26 mm | similarity off 2.07 mm
  Leye_Inside:      { point: [-0.115564225, 0.767863108, 0.242521412] }  # t 258 bary [0.3405, 0.1541, 0.5054] | v 142 | landmark | off 0.00 mm | similarity off 3.44 mm
  Leye_Outside:     { point: [-0.558029787, 0.536070909, 0.077949050] }  # t 508 bary [0.0000, 0.3829, 0.6171] | v 94 | landmark | off 0.00 mm | similarity off 3.11 mm
  Reye_Up:          { point: [0.237650041, 0.649565761, 0.367052711] }  # t 320 bary [0.4364, 0.0000, 0.5636] | v 212 | fitted | off 9.81 mm | similarity off 14.32 mm
  Reye_Down:        { point: [0.270051382, 0.725621915, -0.000676192] }  # t 204 bary [0.4075, 0.1784, 0.4140] | v 14 | fitted | off 3.64 mm | similarity off 1.07 mm
  Reye_Inside:      { point: [0.115563838, 0.767863006, 0.242521888] }  # t 256 bary [0.5054, 0.1541, 0.3405] | v 141 | landmark | off 0.00 mm | similarity off 2.75 mm
  Reye_Outside:     { point: [0.558029032, 0.536070879, 0.077949442] }  # t 136 bary [0.3829, 0.6171, 0.0000] | v 93 | landmark | off 0.00 mm | similarity off 0.49 mm
  Lcheek_Up:        { point: [-0.557231929, 0.627764485, -0.159613080] }  # t 7 bary [0.4404, 0.5338, 0.0258] | v 45 | fitted | off 14.24 mm | similarity off 13.81 mm
  Lcheek_Down:      { point: [-0.386035636, 0.476130108, -0.511735333] }  # t 660 bary [0.7234, 0.0596, 0.2170] | v 360 | fitted | off 5.05 mm | similarity off 12.68 mm
  Lcheek_Outside:   { point: [-0.682641245, 0.395635239, -0.077393612] }  # t 505 bary [0.5283, 0.0000, 0.4717] | v 298 | fitted | off 23.86 mm | similarity off 24.88 mm
  Rcheek_Up:        { point: [0.499558913, 0.721061122, -0.277290781] }  # t 60 bary [0.4085, 0.1267, 0.4648] | v 46 | fitted | off 16.92 mm | similarity off 15.64 mm
  Rcheek_Down:      { point: [0.390984681, 0.487424681, -0.515348436] }  # t 658 bary [0.2097, 0.1605, 0.6298] | v 359 | fitted | off 1.04 mm | similarity off 9.64 mm
  Rcheek_Outside:   { point: [0.705092320, 0.368516371, -0.086631565] }  # t 590 bary [0.5481, 0.3817, 0.0702] | v 295 | fitted | off 21.92 mm | similarity off 19.26 mm
  Mouth_Up:         { point: [-0.015788333, 0.764880600, -0.424756884] }  # t 170 bary [0.2652, 0.4822, 0.2526] | v 66 | fitted | off 1.87 mm | similarity off 0.32 mm
  Mouth_Down:       { point: [-0.159783313, 0.728321751, -0.696425886] }  # t 480 bary [0.2070, 0.7444, 0.0486] | v 106 | fitted | off 20.19 mm | similarity off 15.18 mm | FLAG: a midline lower lip marker 136.2 mm off the midline (tolerance 111.0 mm); a lower-lip marker 19.1 mm above the line through the mouth corners (on the upper lip?)
  Mouth_UpL1:       { point: [-0.173472921, 0.771726805, -0.420051688] }  # t 174 bary [0.0000, 0.1095, 0.8905] | v 110 | fitted | off 4.16 mm | similarity off 0.50 mm
  Mouth_Lend:       { point: [-0.156250000, 0.757812023, -0.718750000] }  # t 162 bary [0.0000, 1.0000, 0.0000] | v 106 | landmark | off 0.00 mm | similarity off 2.17 mm | FLAG: should be farther from the midline than Mouth_UpL1 but is 25.4 mm nearer; should be farther from the midline than Mouth_DownL but is 22.4 mm nearer
  Mouth_UpR1:       { point: [0.165413793, 0.776141509, -0.421092275] }  # t 172 bary [0.9654, 0.0000, 0.0346] | v 109 | fitted | off 4.36 mm | similarity off 1.43 mm
  Mouth_Rend:       { point: [0.156250000, 0.757812023, -0.718750000] }  # t 160 bary [0.0000, 1.0000, 0.0000] | v 105 | landmark | off 0.00 mm | similarity off 4.71 mm | FLAG: should be farther from the midline than Mouth_UpR1 but is 1.0 mm nearer; should be farther from the midline than Mouth_DownR but is 21.6 mm nearer
  Mouth_DownL:      { point: [-0.176260737, 0.665128271, -0.669342349] }  # t 480 bary [0.6558, 0.2844, 0.0598] | v 286 | fitted | off 4.05 mm | similarity off 3.19 mm | FLAG: a lower-lip marker 39.2 mm above the line through the mouth corners (on the upper lip?)
  Mouth_DownR:      { point: [0.179732472, 0.673274599, -0.685873826] }  # t 478 bary [0.0000, 0.3988, 0.6012] | v 285 | fitted | off 7.62 mm | similarity off 0.71 mm | FLAG: a lower-lip marker 23.7 mm above the line through the mouth corners (on the upper lip?)
  Chin:             { point: [0.000000000, 0.402427365, -0.766178006] }  # t 651 bary [0.4031, 0.0000, 0.5969] | v 301 | landmark | off 0.00 mm | similarity off 20.20 mm
  Chin_R1:          { point: [0.211150294, 0.334606656, -0.793728070] }  # t 651 bary [0.2525, 0.4660, 0.2815] | v 301 | fitted | off 14.08 mm | similarity off 6.77 mm
  Chin_R2:          { point: [0.399289372, 0.379540694, -0.643876599] }  # t 650 bary [0.1278, 0.5234, 0.3488] | v 359 | fitted | off 2.31 mm | similarity off 9.61 mm
  Chin_L1:          { point: [-0.208949887, 0.350341101, -0.775908624] }  # t 653 bary [0.4611, 0.3075, 0.2313] | v 301 | fitted | off 12.95 mm | similarity off 5.22 mm
  Chin_L2:          { point: [-0.397241107, 0.369913183, -0.661060054] }  # t 652 bary [0.4006, 0.4680, 0.1314] | v 360 | fitted | off 8.46 mm | similarity off 17.12 mm
