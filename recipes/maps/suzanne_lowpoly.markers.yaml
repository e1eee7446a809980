# facebake marker map: 41 markers of JawMoCap.trc (row 0) on suzanne_lowpoly.obj (505 welded vertices, 968 triangles).
# Written by `facebake markers fit`; re-run it rather than editing by hand (see docs/markers.md).
# Landmarks: Chin, Chin_L1, Chin_L2, Chin_R1, Chin_R2, Eyebrow_Center, ForeHead_L, ForeHead_M, ForeHead_R, Lcheek_Down, Lcheek_Outside, Lcheek_Up, Leye_Down, Leye_Inside, Leye_Outside, Leye_Up, Leyebrow_Inside, Leyebrow_M, Leyebrow_Outside, Mouth_Down, Mouth_DownL, Mouth_DownR, Mouth_Lend, Mouth_Rend, Mouth_Up, Mouth_UpL1, Mouth_UpR1, NoseHead, NoseHead_L, NoseHead_R, NoseTop, Rcheek_Down, Rcheek_Outside, Rcheek_Up, Reye_Down, Reye_Inside, Reye_Outside, Reye_Up, Reyebrow_Inside, Reyebrow_M, Reyebrow_Outside.
# similarity: scale 9.561253, rotation 89.60 deg, landmark residual RMS 251.95 mm, max 396.51 mm (target); warp sigma 1356.2 mm; 0 refinement passes; 954 of 968 triangles outer; face width 1254.9 mm.
# point: mesh space (OBJ: file units). Comment: this mesh's triangle, barycentric, nearest vertex (0-based) | landmark or fitted | distance from the surface before projection and of the plain similarity image, in mm of the source face (mesh distance / scale) | flags.
markers:
  ForeHead_M:       { point: [0.001280549, 0.417806717, -0.747922600] }  # t 651 bary [0.4583, 0.0028, 0.5389] | v 301 | landmark | off 0.00 mm | similarity off 16.37 mm
  ForeHead_L:       { point: [0.389582629, 0.334250919, -0.724754327] }  # t 650 bary [0.1448, 0.2624, 0.5929] | v 357 | landmark | off 0.00 mm | similarity off 4.35 mm
  ForeHead_R:       { point: [-0.389581719, 0.334251164, -0.724754475] }  # t 652 bary [0.5929, 0.2624, 0.1448] | v 358 | landmark | off 0.00 mm | similarity off 7.55 mm
  Leyebrow_M:       { point: [0.367894034, 0.791085822, -0.559687126] }  # t 180 bary [0.3418, 0.1227, 0.5355] | v 155 | landmark | off 0.00 mm | similarity off 0.31 mm
  Leyebrow_Inside:  { point: [0.104001229, 0.826283186, -0.466219033] }  # t 164 bary [0.1074, 0.0879, 0.8047] | v 161 | landmark | off 0.00 mm | similarity off 2.25 mm
  Leyebrow_Outside: { point: [0.627459024, 0.727793930, -0.459602254] }  # t 153 bary [0.1648, 0.2556, 0.5795] | v 153 | landmark | off 0.00 mm | similarity off 10.66 mm
  Eyebrow_Center:   { point: [0.013933586, 0.784045260, -0.403505412] }  # t 168 bary [0.2229, 0.2636, 0.5135] | v 66 | landmark | off 0.00 mm | similarity off 4.20 mm
  Reyebrow_M:       { point: [-0.468283148, 0.779949519, -0.522440138] }  # t 186 bary [0.8441, 0.0605, 0.0954] | v 156 | landmark | off 0.00 mm | similarity off 1.49 mm
  Reyebrow_Inside:  { point: [-0.244122675, 0.804358220, -0.550699857] }  # t 179 bary [0.1713, 0.4750, 0.3538] | v 160 | landmark | off 0.00 mm | similarity off 5.74 mm
  Reyebrow_Outside: { point: [-0.627458279, 0.727794217, -0.459602582] }  # t 155 bary [0.2556, 0.1648, 0.5795] | v 154 | landmark | off 0.00 mm | similarity off 7.58 mm
  NoseTop:          { point: [0.000000000, 0.785787641, -0.262785250] }  # t 216 bary [0.0000, 0.3687, 0.6313] | v 177 | landmark | off 0.00 mm | similarity off 19.01 mm
  NoseHead:         { point: [0.000000000, 0.828125000, 0.203125000] }  # t 280 bary [0.0000, 1.0000, 0.0000] | v 198 | landmark | off 0.00 mm | similarity off 30.88 mm
  NoseHead_L:       { point: [0.133301711, 0.741504613, 0.248507626] }  # t 312 bary [0.7250, 0.0718, 0.2031] | v 141 | landmark | off 0.00 mm | similarity off 6.73 mm
  NoseHead_R:       { point: [-0.133300997, 0.741504708, 0.248507942] }  # t 314 bary [0.2031, 0.0719, 0.7250] | v 142 | landmark | off 0.00 mm | similarity off 9.20 mm
  Leye_Up:          { point: [0.346091509, 0.759311058, -0.426255084] }  # t 411 bary [0.0062, 0.8824, 0.1114] | v 235 | landmark | off 0.00 mm | similarity off 12.43 mm
  Leye_Down:        { point: [0.357431994, 0.704548043, -0.018470976] }  # t 205 bary [0.1157, 0.0991, 0.7851] | v 115 | landmark | off 0.00 mm | similarity off 0.80 mm
  Leye_Inside:      { point: [0.101609598, 0.761358736, -0.232753869] }  # t 217 bary [0.2327, 0.2212, 0.5460] | v 182 | landmark | off 0.00 mm | similarity off 4.95 mm
  Leye_Outside:     { point: [0.626484640, 0.652097320, -0.233022337] }  # t 398 bary [0.5771, 0.3292, 0.0937] | v 119 | landmark | off 0.00 mm | similarity off 5.87 mm
  Reye_Up:          { point: [-0.346090436, 0.759311817, -0.426254762] }  # t 413 bary [0.8824, 0.0062, 0.1114] | v 236 | landmark | off 0.00 mm | similarity off 13.12 mm
  Reye_Down:        { point: [-0.357430994, 0.704548043, -0.018470976] }  # t 207 bary [0.0991, 0.1157, 0.7851] | v 116 | landmark | off 0.00 mm | similarity off 1.32 mm
  Reye_Inside:      { point: [-0.101608602, 0.761358794, -0.232753865] }  # t 219 bary [0.2213, 0.2327, 0.5460] | v 183 | landmark | off 0.00 mm | similarity off 5.89 mm
  Reye_Outside:     { point: [-0.626483512, 0.652098145, -0.233022355] }  # t 400 bary [0.0937, 0.3292, 0.5771] | v 120 | landmark | off 0.00 mm | similarity off 6.05 mm
  Lcheek_Up:        { point: [0.477118450, 0.608797079, 0.049444416] }  # t 137 bary [0.3495, 0.2973, 0.3533] | v 145 | landmark | off 0.00 mm | similarity off 13.49 mm
  Lcheek_Down:      { point: [0.272974551, 0.655059482, 0.667034951] }  # t 129 bary [0.1316, 0.7232, 0.1452] | v 167 | landmark | off 0.00 mm | similarity off 19.63 mm
  Lcheek_Outside:   { point: [0.595242360, 0.423868695, 0.006847807] }  # t 507 bary [0.0569, 0.0494, 0.8938] | v 297 | landmark | off 0.00 mm | similarity off 22.11 mm
  Rcheek_Up:        { point: [-0.477117389, 0.608798000, 0.049444322] }  # t 139 bary [0.2973, 0.3495, 0.3533] | v 146 | landmark | off 0.00 mm | similarity off 16.79 mm
  Rcheek_Down:      { point: [-0.272974599, 0.655059400, 0.667034792] }  # t 131 bary [0.7232, 0.1316, 0.1452] | v 168 | landmark | off 0.00 mm | similarity off 20.12 mm
  Rcheek_Outside:   { point: [-0.595239769, 0.423868296, 0.006848757] }  # t 509 bary [0.0494, 0.0569, 0.8938] | v 298 | landmark | off 0.00 mm | similarity off 21.83 mm
  Mouth_Up:         { point: [0.000001000, 0.734375000, 0.743209000] }  # t 253 bary [0.7392, 0.0000, 0.2608] | v 129 | landmark | off 0.00 mm | similarity off 17.15 mm
  Mouth_Down:       { point: [0.000173557, 0.667773864, 0.913642240] }  # t 224 bary [0.0028, 0.5759, 0.4213] | v 136 | landmark | off 0.00 mm | similarity off 10.74 mm
  Mouth_UpL1:       { point: [0.062347552, 0.734375000, 0.738904621] }  # t 252 bary [0.4300, 0.5700, 0.0000] | v 130 | landmark | off 0.00 mm | similarity off 15.67 mm
  Mouth_Lend:       { point: [0.118222206, 0.718179918, 0.787903081] }  # t 232 bary [0.4351, 0.5271, 0.0378] | v 132 | landmark | off 0.00 mm | similarity off 11.04 mm
  Mouth_UpR1:       { point: [-0.062346707, 0.734375000, 0.738904983] }  # t 254 bary [0.0000, 0.5700, 0.4300] | v 131 | landmark | off 0.00 mm | similarity off 15.90 mm
  Mouth_Rend:       { point: [-0.118220672, 0.718180753, 0.787903217] }  # t 234 bary [0.0378, 0.5271, 0.4351] | v 133 | landmark | off 0.00 mm | similarity off 12.59 mm
  Mouth_DownL:      { point: [0.070339525, 0.672951525, 0.903628048] }  # t 225 bary [0.6187, 0.1883, 0.1930] | v 134 | landmark | off 0.00 mm | similarity off 8.99 mm
  Mouth_DownR:      { point: [-0.070338535, 0.672951595, 0.903628120] }  # t 227 bary [0.1883, 0.6187, 0.1930] | v 135 | landmark | off 0.00 mm | similarity off 8.32 mm
  Chin:             { point: [0.000000000, 0.626423664, 0.954187967] }  # t 113 bary [0.0000, 0.7728, 0.2272] | v 175 | landmark | off 0.00 mm | similarity off 8.51 mm
  Chin_R1:          { point: [-0.180588355, 0.604616168, 0.940795334] }  # t 119 bary [0.6697, 0.0766, 0.2537] | v 174 | landmark | off 0.00 mm | similarity off 0.74 mm
  Chin_R2:          { point: [-0.312121793, 0.603504625, 0.850075157] }  # t 127 bary [0.5402, 0.0132, 0.4467] | v 170 | landmark | off 0.00 mm | similarity off 22.59 mm
  Chin_L1:          { point: [0.180590246, 0.604615948, 0.940794937] }  # t 117 bary [0.0766, 0.6697, 0.2537] | v 173 | landmark | off 0.00 mm | similarity off 1.53 mm
  Chin_L2:          { point: [0.312121704, 0.603504745, 0.850075068] }  # t 125 bary [0.0132, 0.5402, 0.4467] | v 169 | landmark | off 0.00 mm | similarity off 21.46 mm
