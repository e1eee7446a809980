# Landmarks for `facebake markers fit` on ict_facekit/neutral.obj (cm, Y up, face +Z): 8 markers of the eval's
# placement (recipes/eval/ict_facekit.markers.yaml, from the 68 Multi-PIE landmark vertices of landmarks.json);
# the fit is compared with the other 33 there (tests/markers.rs).
markers:
  NoseHead: { triangle: 9728, bary: [0.258802536, 0.125080681, 0.616116783] }
  Leye_Inside: { triangle: 6342, bary: [0.462670767, 0.263935012, 0.273394221] }
  Leye_Outside: { triangle: 6568, bary: [0.102339284, 0.060855498, 0.836805218] }
  Reye_Inside: { triangle: 2100, bary: [0.763898264, 0.118305741, 0.117795995] }
  Reye_Outside: { triangle: 2993, bary: [0.578750518, 0.133069812, 0.288179670] }
  Mouth_Lend: { triangle: 4516, bary: [0.196675490, 0.364114485, 0.439210025] }
  Mouth_Rend: { triangle: 1234, bary: [0.131573876, 0.113521318, 0.754904806] }
  Chin: { triangle: 953, bary: [0.248440915, 0.727191709, 0.024367376] }
