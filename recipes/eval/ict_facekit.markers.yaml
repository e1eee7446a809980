# facebake eval marker map: the 41 markers of JawMoCap.trc (frame 0) on neutral.obj (6706 vertices).
# Written by `facebake eval ict.yaml --place-markers`; re-run it rather than editing by hand.
# Anchors: Multi-PIE 68 landmark vertices from landmarks.json (iBUG numbering, 0-based); see src/tools/eval/place.rs.
# triangle: index after fan-triangulating the OBJ's faces in file order; bary: barycentric in it.
# Similarity fit of the capture's feature-group centroids to their landmark centroids: scale 0.938029, rotation 6.44 deg, residual RMS 7.80 mm, max 12.92 mm.
# Every marker: the fit, plus its group's centroid residual (group markers) or a normalized Gaussian spread (sigma 25 mm) of them (`spread`), projected onto the surface.
# Comment columns: how placed | nearest vertex (0-based OBJ v) | point (cm) | projected by (mm) | moved from the plain fit (mm).
markers:
  ForeHead_M:        { triangle: 7636, bary: [0.357628537, 0.642371463, 0.000000000] }  # spread | v 3824 | [0.8506, 9.4696, 9.6090] | 6.25 | 6.11
  ForeHead_L:        { triangle: 7741, bary: [0.326849441, 0.438049182, 0.235101376] }  # spread | v 4063 | [4.6516, 8.4438, 8.2123] | 2.41 | 4.09
  ForeHead_R:        { triangle: 3329, bary: [0.323545434, 0.388036352, 0.288418214] }  # spread | v 1816 | [-3.8644, 9.0520, 8.6339] | 1.08 | 2.97
  Leyebrow_M:        { triangle: 5196, bary: [0.178895280, 0.504908465, 0.316196255] }  # left brow | v 2680 | [3.6318, 6.4142, 9.8574] | 2.75 | 2.27
  Leyebrow_Inside:   { triangle: 8043, bary: [0.000000000, 0.027243348, 0.972756652] }  # left brow | v 4246 | [1.4707, 6.2191, 10.6723] | 5.19 | 2.64
  Leyebrow_Outside:  { triangle: 5173, bary: [0.019836728, 0.537317387, 0.442845885] }  # left brow | v 2508 | [5.9519, 4.9577, 7.6593] | 4.22 | 5.83
  Eyebrow_Center:    { triangle: 8072, bary: [0.137080995, 0.196319583, 0.666599422] }  # spread | v 972 | [0.0996, 6.4491, 10.6705] | 1.23 | 2.99
  Reyebrow_M:        { triangle: 960, bary: [0.022844249, 0.727300754, 0.249854997] }  # right brow | v 1914 | [-3.7320, 6.2633, 9.8601] | 0.19 | 4.33
  Reyebrow_Inside:   { triangle: 3804, bary: [0.140535224, 0.523497101, 0.335967675] }  # right brow | v 1432 | [-1.8194, 6.1490, 10.6303] | 3.83 | 3.91
  Reyebrow_Outside:  { triangle: 462, bary: [0.059570431, 0.868274266, 0.072155303] }  # right brow | v 995 | [-5.7097, 5.3316, 8.0922] | 5.19 | 6.18
  NoseTop:           { triangle: 2094, bary: [1.000000000, 0.000000000, 0.000000000] }  # nose bridge | v 978 | [0.0000, 3.7410, 10.7344] | 0.00 | 10.92
  NoseHead:          { triangle: 9728, bary: [0.258802536, 0.125080681, 0.616116783] }  # nose | v 4553 | [0.0667, -0.0912, 13.0283] | 7.06 | 12.10
  NoseHead_L:        { triangle: 5254, bary: [0.530342470, 0.214506891, 0.255150639] }  # nose | v 3388 | [2.0423, -0.9864, 10.3273] | 0.45 | 13.03
  NoseHead_R:        { triangle: 1014, bary: [0.378770548, 0.509403622, 0.111825830] }  # nose | v 460 | [-2.1685, -1.4569, 10.4692] | 0.84 | 13.13
  Leye_Up:           { triangle: 7770, bary: [0.388451895, 0.351713029, 0.259835076] }  # left eye | v 3257 | [3.2604, 4.8174, 9.8410] | 5.49 | 6.22
  Leye_Down:         { triangle: 6454, bary: [0.371263444, 0.503945345, 0.124791210] }  # left eye | v 3315 | [3.1661, 2.6145, 9.4849] | 0.25 | 7.20
  Leye_Inside:       { triangle: 6342, bary: [0.462670767, 0.263935012, 0.273394221] }  # left eye | v 3533 | [0.9208, 3.1294, 10.1231] | 5.41 | 8.63
  Leye_Outside:      { triangle: 6568, bary: [0.102339284, 0.060855498, 0.836805218] }  # left eye | v 2279 | [5.4617, 2.8238, 7.9323] | 2.71 | 7.43
  Reye_Up:           { triangle: 3536, bary: [0.963560024, 0.000000000, 0.036439976] }  # right eye | v 1037 | [-3.3075, 4.7694, 9.8123] | 5.45 | 5.15
  Reye_Down:         { triangle: 2167, bary: [0.259401605, 0.280456230, 0.460142165] }  # right eye | v 1074 | [-2.8941, 2.3447, 9.4595] | 2.62 | 6.95
  Reye_Inside:       { triangle: 2100, bary: [0.763898264, 0.118305741, 0.117795995] }  # right eye | v 1316 | [-0.8379, 3.2330, 10.2129] | 5.12 | 6.83
  Reye_Outside:      { triangle: 2993, bary: [0.578750518, 0.133069812, 0.288179670] }  # right eye | v 1633 | [-5.7848, 3.0328, 7.6026] | 2.72 | 6.36
  Lcheek_Up:         { triangle: 8159, bary: [0.361295405, 0.250974853, 0.387729742] }  # spread | v 3425 | [5.5804, -0.0946, 8.4569] | 5.12 | 4.67
  Lcheek_Down:       { triangle: 6790, bary: [0.235840029, 0.355700910, 0.408459062] }  # spread | v 3178 | [5.1682, -3.2382, 7.9852] | 5.04 | 6.80
  Lcheek_Outside:    { triangle: 6644, bary: [0.135786647, 0.804932100, 0.059281253] }  # spread | v 3274 | [6.8473, -0.5481, 5.0351] | 8.91 | 8.61
  Rcheek_Up:         { triangle: 318, bary: [0.467202110, 0.184803882, 0.347994008] }  # spread | v 905 | [-4.9972, -0.3420, 8.9987] | 3.13 | 3.07
  Rcheek_Down:       { triangle: 2555, bary: [0.304996806, 0.252380883, 0.442622311] }  # spread | v 938 | [-5.2091, -3.2582, 7.9180] | 2.51 | 5.27
  Rcheek_Outside:    { triangle: 2389, bary: [0.092688958, 0.703695517, 0.203615525] }  # spread | v 1220 | [-6.9814, -0.1754, 4.5438] | 4.09 | 5.46
  Mouth_Up:          { triangle: 5050, bary: [0.699198154, 0.000000000, 0.300801846] }  # mouth | v 4540 | [0.0997, -2.2494, 11.7156] | 6.47 | 4.50
  Mouth_Down:        { triangle: 5341, bary: [0.625491571, 0.160275304, 0.214233125] }  # mouth | v 7 | [0.0360, -5.2217, 10.9333] | 4.53 | 0.68
  Mouth_UpL1:        { triangle: 4377, bary: [0.450710669, 0.009112643, 0.540176688] }  # mouth | v 2335 | [1.6994, -2.1300, 11.0603] | 6.94 | 5.23
  Mouth_Lend:        { triangle: 4516, bary: [0.196675490, 0.364114485, 0.439210025] }  # mouth | v 2405 | [3.2023, -3.5285, 9.9907] | 2.33 | 3.16
  Mouth_UpR1:        { triangle: 829, bary: [0.053603528, 0.211875222, 0.734521250] }  # mouth | v 94 | [-1.5567, -2.1273, 11.1557] | 7.16 | 4.47
  Mouth_Rend:        { triangle: 1234, bary: [0.131573876, 0.113521318, 0.754904806] }  # mouth | v 175 | [-3.2642, -3.3403, 10.0063] | 4.85 | 2.18
  Mouth_DownL:       { triangle: 12268, bary: [0.378598214, 0.369721263, 0.251680523] }  # mouth | v 6411 | [1.7468, -4.4648, 10.8233] | 2.03 | 3.57
  Mouth_DownR:       { triangle: 11625, bary: [0.646865668, 0.288876292, 0.064258040] }  # mouth | v 201 | [-1.7189, -4.7513, 10.7144] | 3.39 | 2.25
  Chin:              { triangle: 953, bary: [0.248440915, 0.727191709, 0.024367376] }  # spread | v 966 | [-0.1114, -7.6266, 10.3297] | 0.34 | 5.02
  Chin_R1:           { triangle: 672, bary: [0.032918156, 0.739041790, 0.228040055] }  # spread | v 803 | [-3.1338, -7.0089, 8.4340] | 1.86 | 3.80
  Chin_R2:           { triangle: 3056, bary: [0.200283318, 0.311178531, 0.488538151] }  # spread | v 759 | [-5.3396, -4.8523, 6.7203] | 2.71 | 6.24
  Chin_L1:           { triangle: 6092, bary: [0.379433337, 0.143650900, 0.476915762] }  # spread | v 4390 | [2.9721, -7.0925, 8.5655] | 1.09 | 5.41
  Chin_L2:           { triangle: 6018, bary: [0.089822911, 0.774584803, 0.135592286] }  # spread | v 3086 | [5.1745, -5.5180, 6.2028] | 8.03 | 10.49
