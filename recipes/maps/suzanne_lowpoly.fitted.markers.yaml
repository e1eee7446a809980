# facebake marker map: 41 markers of JawMoCap.trc (row 0) on suzanne_lowpoly.obj (505 welded vertices, 968 triangles).
# Written by `facebake markers fit`; re-run it rather than editing by hand (see docs/markers.md).
# Landmarks: Chin, Leye_Inside, Leye_Outside, Mouth_Lend, Mouth_Rend, NoseHead, Reye_Inside, Reye_Outside.
# similarity: scale 9.926397, rotation 82.42 deg, landmark residual RMS 241.90 mm, max 353.61 mm (target); warp sigma 1198.1 mm; 0 refinement passes; 954 of 968 triangles outer; face width 1252.4 mm.
# point: mesh space (OBJ: file units). Comment: this mesh's triangle, barycentric, nearest vertex (0-based) | landmark or fitted | distance from the surface before projection and of the plain similarity image, in mm of the source face (mesh distance / scale) | flags.
markers:
  ForeHead_M:       { point: [0.173839888, 0.755299225, -0.722938133] }  # t 160 bary [0.1072, 0.8928, 0.0000] | v 105 | fitted | off 49.16 mm | similarity off 19.77 mm | FLAG: a midline forehead marker 192.0 mm off the midline (tolerance 100.2 mm)
  ForeHead_L:       { point: [0.320311993, 0.734375000, -0.757812977] }  # t 156 bary [0.0000, 1.0000, 0.0000] | v 103 | fitted | off 32.22 mm | similarity off 9.06 mm
  ForeHead_R:       { point: [-0.320311993, 0.734375000, -0.757812977] }  # t 158 bary [0.0000, 1.0000, 0.0000] | v 104 | fitted | off 35.04 mm | similarity off 10.70 mm
  Leyebrow_M:       { point: [0.355712053, 0.731829866, -0.716744640] }  # t 156 bary [0.2092, 0.7193, 0.0715] | v 103 | fitted | off 6.27 mm | similarity off 2.67 mm
  Leyebrow_Inside:  { point: [0.178319706, 0.801951435, -0.670932529] }  # t 160 bary [0.0000, 0.5292, 0.4708] | v 105 | fitted | off 4.39 mm | similarity off 7.01 mm
  Leyebrow_Outside: { point: [0.564812692, 0.609748631, -0.543277535] }  # t 491 bary [0.5971, 0.3880, 0.0149] | v 289 | fitted | off 6.42 mm | similarity off 7.29 mm
  Eyebrow_Center:   { point: [-0.116271453, 0.755289064, -0.620733825] }  # t 166 bary [0.0089, 0.4212, 0.5698] | v 106 | fitted | off 13.79 mm | similarity off 10.85 mm | FLAG: a midline brow marker -101.1 mm off the midline (tolerance 100.2 mm)
  Reyebrow_M:       { point: [-0.388454915, 0.728997454, -0.679356867] }  # t 158 bary [0.1328, 0.4647, 0.4025] | v 104 | fitted | off 6.54 mm | similarity off 1.58 mm
  Reyebrow_Inside:  { point: [-0.232450035, 0.808903293, -0.667341508] }  # t 162 bary [0.6170, 0.0948, 0.2882] | v 160 | fitted | off 2.69 mm | similarity off 10.20 mm
  Reyebrow_Outside: { point: [-0.559285742, 0.651949107, -0.560071601] }  # t 492 bary [0.1156, 0.2077, 0.6768] | v 102 | fitted | off 5.94 mm | similarity off 3.64 mm
  NoseTop:          { point: [-0.000377816, 0.785774281, -0.263034257] }  # t 218 bary [0.6285, 0.3684, 0.0030] | v 177 | fitted | off 7.48 mm | similarity off 20.92 mm
  NoseHead:         { point: [0.000000000, 0.828125000, 0.203125000] }  # t 280 bary [0.0000, 1.0000, 0.0000] | v 198 | landmark | off 0.00 mm | similarity off 29.74 mm
  NoseHead_L:       { point: [0.176917808, 0.721738037, 0.122187099] }  # t 133 bary [0.3053, 0.1026, 0.5920] | v 163 | fitted | off 2.73 mm | similarity off 5.13 mm
  NoseHead_R:       { point: [-0.159652365, 0.722403107, 0.226312125] }  # t 311 bary [0.8871, 0.0000, 0.1129] | v 211 | fitted | off 3.41 mm | similarity off 7.96 mm
  Leye_Up:          { point: [0.332849895, 0.721704612, -0.445246195] }  # t 45 bary [0.0000, 0.8739, 0.1261] | v 32 | fitted | off 0.97 mm | similarity off 8.50 mm
  Leye_Down:        { point: [0.313849160, 0.740950511, -0.103923379] }  # t 455 bary [0.0000, 0.5396, 0.4604] | v 263 | fitted | off 3.07 mm | similarity off 0.21 mm
  Leye_Inside:      { point: [0.101609598, 0.761358736, -0.232753869] }  # t 217 bary [0.2327, 0.2212, 0.5460] | v 182 | landmark | off 0.00 mm | similarity off 6.97 mm
  Leye_Outside:     { point: [0.626484640, 0.652097320, -0.233022337] }  # t 398 bary [0.5771, 0.3292, 0.0937] | v 119 | landmark | off 0.00 mm | similarity off 5.00 mm
  Reye_Up:          { point: [-0.335517819, 0.730368968, -0.433649602] }  # t 47 bary [0.8265, 0.1381, 0.0354] | v 33 | fitted | off 0.37 mm | similarity off 7.85 mm
  Reye_Down:        { point: [-0.273311375, 0.721198974, -0.051772359] }  # t 207 bary [0.1943, 0.6181, 0.1875] | v 15 | fitted | off 0.96 mm | similarity off 3.00 mm
  Reye_Inside:      { point: [-0.101608602, 0.761358794, -0.232753865] }  # t 219 bary [0.2213, 0.2327, 0.5460] | v 183 | landmark | off 0.00 mm | similarity off 8.38 mm
  Reye_Outside:     { point: [-0.626483512, 0.652098145, -0.233022355] }  # t 400 bary [0.0937, 0.3292, 0.5771] | v 120 | landmark | off 0.00 mm | similarity off 7.16 mm
  Lcheek_Up:        { point: [0.447159638, 0.566662156, 0.104430690] }  # t 137 bary [0.7166, 0.0948, 0.1886] | v 91 | fitted | off 8.10 mm | similarity off 8.74 mm
  Lcheek_Down:      { point: [0.322188862, 0.570312260, 0.501447204] }  # t 129 bary [0.7520, 0.0000, 0.2480] | v 80 | fitted | off 10.07 mm | similarity off 24.02 mm
  Lcheek_Outside:   { point: [0.521629403, 0.355222206, 0.061253490] }  # t 688 bary [0.5620, 0.1795, 0.2585] | v 297 | fitted | off 10.70 mm | similarity off 11.91 mm
  Rcheek_Up:        { point: [-0.392025271, 0.574001357, 0.122203942] }  # t 134 bary [0.2709, 0.5802, 0.1489] | v 92 | fitted | off 14.10 mm | similarity off 12.15 mm
  Rcheek_Down:      { point: [-0.328639011, 0.570312417, 0.544018655] }  # t 131 bary [0.0000, 0.5868, 0.4132] | v 81 | fitted | off 9.02 mm | similarity off 24.32 mm
  Rcheek_Outside:   { point: [-0.578292896, 0.322253293, 0.039264357] }  # t 691 bary [0.1972, 0.6881, 0.1147] | v 298 | fitted | off 11.40 mm | similarity off 12.35 mm
  Mouth_Up:         { point: [0.006985638, 0.747238661, 0.487197821] }  # t 249 bary [0.0596, 0.8233, 0.1171] | v 188 | fitted | off 6.42 mm | similarity off 13.28 mm
  Mouth_Down:       { point: [0.015303929, 0.689413108, 0.888711892] }  # t 344 bary [0.7551, 0.2449, 0.0000] | v 136 | fitted | off 4.61 mm | similarity off 1.51 mm
  Mouth_UpL1:       { point: [0.158332896, 0.726052940, 0.466209186] }  # t 236 bary [0.5785, 0.3352, 0.0863] | v 165 | fitted | off 5.18 mm | similarity off 11.21 mm
  Mouth_Lend:       { point: [0.118222206, 0.718179918, 0.787903081] }  # t 232 bary [0.4351, 0.5271, 0.0378] | v 132 | landmark | off 0.00 mm | similarity off 7.30 mm | FLAG: should be farther from the midline than Mouth_UpL1 but is 49.7 mm nearer; should be farther from the midline than Mouth_DownL but is 24.7 mm nearer
  Mouth_UpR1:       { point: [-0.138460161, 0.731538960, 0.487219281] }  # t 238 bary [0.1730, 0.4236, 0.4034] | v 187 | fitted | off 5.39 mm | similarity off 11.78 mm
  Mouth_Rend:       { point: [-0.118220672, 0.718180753, 0.787903217] }  # t 234 bary [0.0378, 0.5271, 0.4351] | v 133 | landmark | off 0.00 mm | similarity off 9.71 mm | FLAG: should be farther from the midline than Mouth_UpR1 but is 11.3 mm nearer; should be farther from the midline than Mouth_DownR but is 12.9 mm nearer
  Mouth_DownL:      { point: [0.142608003, 0.705625472, 0.781413577] }  # t 232 bary [0.6383, 0.1023, 0.2595] | v 132 | fitted | off 1.23 mm | similarity off 1.06 mm | FLAG: a lower-lip marker 5.2 mm above the line through the mouth corners (on the upper lip?)
  Mouth_DownR:      { point: [-0.129777975, 0.704066747, 0.834979835] }  # t 234 bary [0.1130, 0.8035, 0.0835] | v 133 | fitted | off 1.08 mm | similarity off 0.50 mm
  Chin:             { point: [0.000000000, 0.626423664, 0.954187967] }  # t 113 bary [0.0000, 0.7728, 0.2272] | v 175 | landmark | off 0.00 mm | similarity off 0.67 mm
  Chin_R1:          { point: [-0.231389745, 0.530486748, 0.957723014] }  # t 528 bary [0.1105, 0.5295, 0.3599] | v 89 | fitted | off 5.04 mm | similarity off 0.16 mm
  Chin_R2:          { point: [-0.315158527, 0.462503391, 0.701940113] }  # t 537 bary [0.5642, 0.4245, 0.0112] | v 330 | fitted | off 10.70 mm | similarity off 28.18 mm
  Chin_L1:          { point: [0.227586954, 0.530079868, 0.958063837] }  # t 526 bary [0.3354, 0.5441, 0.1206] | v 88 | fitted | off 1.99 mm | similarity off 0.74 mm
  Chin_L2:          { point: [0.293425731, 0.406073981, 0.691890619] }  # t 535 bary [0.1207, 0.7980, 0.0814] | v 329 | fitted | off 10.48 mm | similarity off 28.57 mm
