# facebake marker map: 41 markers of JawMoCap.trc (row 0) on canonical_face_model.obj (468 welded vertices, 898 triangles).
# Written by `facebake markers fit`; re-run it rather than editing by hand (see docs/markers.md).
# Landmarks: Chin, Leye_Inside, Leye_Outside, Mouth_Lend, Mouth_Rend, NoseHead, Reye_Inside, Reye_Outside.
# similarity: scale 0.868110, rotation 5.78 deg, landmark residual RMS 12.49 mm, max 16.13 mm (target); warp sigma 99.1 mm; 0 refinement passes; 898 of 898 triangles outer; face width 133.8 mm.
# point: mesh space (OBJ: file units). Comment: this mesh's triangle, barycentric, nearest vertex (0-based) | landmark or fitted | distance from the surface before projection and of the plain similarity image, in mm of the source face (mesh distance / scale) | flags.
markers:
  ForeHead_M:       { point: [0.569426499, 8.254130875, 4.419354517] }  # t 508 bary [0.3011, 0.6989, 0.0000] | v 10 | fitted | off 25.81 mm | similarity off 9.96 mm
  ForeHead_L:       { point: [4.263350766, 7.766883252, 3.238125004] }  # t 32 bary [0.4595, 0.5405, 0.0000] | v 297 | fitted | off 16.74 mm | similarity off 10.41 mm
  ForeHead_R:       { point: [-3.785913246, 7.921270416, 3.555198620] }  # t 33 bary [0.1628, 0.0000, 0.8372] | v 67 | fitted | off 17.98 mm | similarity off 6.66 mm
  Leyebrow_M:       { point: [3.448818573, 6.895368105, 4.169781805] }  # t 30 bary [0.5605, 0.1801, 0.2594] | v 299 | fitted | off 6.07 mm | similarity off 4.10 mm
  Leyebrow_Inside:  { point: [1.223067869, 6.406620406, 4.990288174] }  # t 52 bary [0.6573, 0.2291, 0.1136] | v 337 | fitted | off 5.32 mm | similarity off 0.11 mm
  Leyebrow_Outside: { point: [5.751503696, 5.606240884, 2.489446144] }  # t 110 bary [0.7989, 0.1586, 0.0425] | v 298 | fitted | off 13.16 mm | similarity off 11.97 mm
  Eyebrow_Center:   { point: [-0.138725043, 6.231678850, 5.090800986] }  # t 51 bary [0.0972, 0.8034, 0.0994] | v 151 | fitted | off 6.76 mm | similarity off 1.12 mm
  Reyebrow_M:       { point: [-3.745925336, 6.605423812, 4.084281684] }  # t 31 bary [0.4681, 0.1010, 0.4310] | v 69 | fitted | off 5.25 mm | similarity off 4.47 mm
  Reyebrow_Inside:  { point: [-2.062912015, 6.403028945, 4.852065846] }  # t 505 bary [0.2072, 0.1264, 0.6665] | v 108 | fitted | off 4.83 mm | similarity off 0.49 mm
  Reyebrow_Outside: { point: [-5.348251890, 5.853704827, 2.953487792] }  # t 409 bary [0.7613, 0.0040, 0.2347] | v 68 | fitted | off 10.69 mm | similarity off 9.47 mm
  NoseTop:          { point: [-0.203491331, 2.904048527, 5.368633694] }  # t 385 bary [0.0237, 0.6150, 0.3613] | v 168 | fitted | off 0.70 mm | similarity off 4.89 mm
  NoseHead:         { point: [0.000000000, -0.463169999, 7.586579770] }  # t 114 bary [1.0000, 0.0000, 0.0000] | v 4 | landmark | off 0.00 mm | similarity off 6.10 mm
  NoseHead_L:       { point: [1.945654159, -0.002457839, 4.671784220] }  # t 196 bary [0.6791, 0.0000, 0.3209] | v 371 | fitted | off 3.90 mm | similarity off 0.55 mm
  NoseHead_R:       { point: [-1.881187844, -0.733891695, 4.765132860] }  # t 347 bary [0.3001, 0.0000, 0.6999] | v 129 | fitted | off 2.07 mm | similarity off 1.07 mm
  Leye_Up:          { point: [2.974484864, 3.960207569, 4.422261708] }  # t 536 bary [0.0000, 0.3101, 0.6899] | v 442 | fitted | off 11.73 mm | similarity off 3.78 mm
  Leye_Down:        { point: [2.696404463, 1.842572013, 3.845648936] }  # t 776 bary [0.3650, 0.4383, 0.1967] | v 252 | fitted | off 0.05 mm | similarity off 2.40 mm
  Leye_Inside:      { point: [1.856431924, 2.585244924, 3.757904097] }  # t 2 bary [0.0000, 0.0000, 1.0000] | v 362 | landmark | off 0.00 mm | similarity off 2.48 mm
  Leye_Outside:     { point: [4.445859045, 2.663991041, 3.173422068] }  # t 3 bary [1.0000, 0.0000, 0.0000] | v 263 | landmark | off 0.00 mm | similarity off 4.75 mm
  Reye_Up:          { point: [-2.970133024, 3.957071512, 4.421528128] }  # t 537 bary [0.0000, 0.6938, 0.3062] | v 222 | fitted | off 10.14 mm | similarity off 3.94 mm
  Reye_Down:        { point: [-2.393103169, 1.386196961, 3.987778377] }  # t 15 bary [0.4357, 0.1302, 0.4341] | v 120 | fitted | off 1.34 mm | similarity off 3.48 mm
  Reye_Inside:      { point: [-1.856431924, 2.585244924, 3.757904097] }  # t 0 bary [0.0000, 0.0000, 1.0000] | v 133 | landmark | off 0.00 mm | similarity off 2.59 mm
  Reye_Outside:     { point: [-4.445859045, 2.663991041, 3.173422068] }  # t 1 bary [0.0000, 1.0000, 0.0000] | v 33 | landmark | off 0.00 mm | similarity off 5.54 mm
  Lcheek_Up:        { point: [4.676029705, -0.186613009, 3.510985812] }  # t 532 bary [0.3208, 0.6438, 0.0353] | v 280 | fitted | off 6.40 mm | similarity off 5.04 mm
  Lcheek_Down:      { point: [4.675096817, -3.096758057, 3.213664367] }  # t 714 bary [0.0243, 0.2700, 0.7057] | v 427 | fitted | off 10.17 mm | similarity off 9.48 mm
  Lcheek_Outside:   { point: [6.642667238, -0.692335072, 1.138213480] }  # t 726 bary [0.5839, 0.0402, 0.3759] | v 352 | fitted | off 19.02 mm | similarity off 15.95 mm
  Rcheek_Up:        { point: [-4.049552627, -0.716974885, 3.892783509] }  # t 631 bary [0.3943, 0.3068, 0.2989] | v 50 | fitted | off 4.44 mm | similarity off 3.85 mm
  Rcheek_Down:      { point: [-4.565829381, -3.433787360, 3.275805291] }  # t 715 bary [0.2916, 0.5940, 0.1144] | v 207 | fitted | off 9.93 mm | similarity off 8.19 mm
  Rcheek_Outside:   { point: [-6.750802388, -0.558011031, 0.924152094] }  # t 339 bary [0.4210, 0.5092, 0.0698] | v 123 | fitted | off 18.34 mm | similarity off 12.57 mm
  Mouth_Up:         { point: [0.040101118, -2.714675358, 5.937016141] }  # t 602 bary [0.1665, 0.0564, 0.7772] | v 164 | fitted | off 0.55 mm | similarity off 0.62 mm
  Mouth_Down:       { point: [0.029145596, -5.894529525, 5.216836477] }  # t 84 bary [0.2796, 0.6787, 0.0417] | v 18 | fitted | off 4.42 mm | similarity off 1.96 mm
  Mouth_UpL1:       { point: [1.615551590, -2.579690645, 5.289218014] }  # t 642 bary [0.7888, 0.0889, 0.1222] | v 391 | fitted | off 1.71 mm | similarity off 5.57 mm
  Mouth_Lend:       { point: [2.456206083, -4.342620820, 4.283884168] }  # t 88 bary [1.0000, 0.0000, 0.0000] | v 291 | landmark | off 0.00 mm | similarity off 0.33 mm
  Mouth_UpR1:       { point: [-1.491481519, -2.717745596, 5.384462384] }  # t 291 bary [0.6702, 0.0854, 0.2444] | v 165 | fitted | off 1.46 mm | similarity off 4.94 mm
  Mouth_Rend:       { point: [-2.456206083, -4.342620820, 4.283884168] }  # t 89 bary [1.0000, 0.0000, 0.0000] | v 61 | landmark | off 0.00 mm | similarity off 1.51 mm
  Mouth_DownL:      { point: [1.454491616, -5.193510067, 5.055604399] }  # t 136 bary [0.6407, 0.1886, 0.1707] | v 405 | fitted | off 1.76 mm | similarity off 2.10 mm
  Mouth_DownR:      { point: [-1.333722733, -5.586415058, 4.977890598] }  # t 689 bary [0.1748, 0.6198, 0.2055] | v 182 | fitted | off 2.77 mm | similarity off 0.13 mm
  Chin:             { point: [0.000000000, -7.942193747, 5.181172863] }  # t 294 bary [1.0000, 0.0000, 0.0000] | v 199 | landmark | off 0.00 mm | similarity off 8.31 mm
  Chin_R1:          { point: [-2.896764836, -7.567474209, 3.782798451] }  # t 229 bary [0.0000, 0.3971, 0.6029] | v 170 | fitted | off 7.53 mm | similarity off 10.48 mm
  Chin_R2:          { point: [-4.890444124, -5.030603089, 2.462372902] }  # t 105 bary [0.4821, 0.2027, 0.3153] | v 214 | fitted | off 13.99 mm | similarity off 12.30 mm
  Chin_L1:          { point: [2.896097159, -7.329349925, 3.846466817] }  # t 226 bary [0.2976, 0.3329, 0.3695] | v 431 | fitted | off 7.50 mm | similarity off 10.85 mm
  Chin_L2:          { point: [5.095633785, -5.134829038, 2.146496754] }  # t 104 bary [0.1594, 0.4718, 0.3688] | v 364 | fitted | off 18.28 mm | similarity off 18.03 mm
