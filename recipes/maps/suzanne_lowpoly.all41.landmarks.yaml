# Landmarks for `facebake markers fit` on suzanne/suzanne_lowpoly.obj: all 41 points of the hand map
# recipes/maps/suzanne_subdiv.markers.yaml, taken into this mesh's frame by the rotation (x, y, z) -> (-x, -z, -y)
# (this OBJ: face +Y, chin +Z, top of the head -Z; found from the two meshes' extreme points) and the bounding
# boxes' size (scale 0.010212, centre to centre). The subdiv mesh is this head after smoothing
# subdivision (the surfaces are up to ~0.02 units apart), so the hand map's places carry over; `markers fit`
# projects each onto the lowpoly surface.
markers:
  ForeHead_M: { point: [0.000001, 0.411695, -0.742684] }
  ForeHead_L: { point: [0.388069, 0.330121, -0.722260] }
  ForeHead_R: { point: [-0.388068, 0.330121, -0.722260] }
  Leyebrow_M: { point: [0.367644, 0.792266, -0.558862] }
  Leyebrow_Inside: { point: [0.102124, 0.827554, -0.466952] }
  Leyebrow_Outside: { point: [0.633165, 0.734199, -0.466952] }
  Eyebrow_Center: { point: [0.000001, 0.796430, -0.415890] }
  Reyebrow_M: { point: [-0.469766, 0.774295, -0.528225] }
  Reyebrow_Inside: { point: [-0.245095, 0.808090, -0.548650] }
  Reyebrow_Outside: { point: [-0.633164, 0.734199, -0.466952] }
  NoseTop: { point: [0.000001, 0.785994, -0.262705] }
  NoseHead: { point: [0.000002, 0.834530, 0.202743] }
  NoseHead_L: { point: [0.132761, 0.739435, 0.247911] }
  NoseHead_R: { point: [-0.132760, 0.739434, 0.247911] }
  Leye_Up: { point: [0.347220, 0.763010, -0.431208] }
  Leye_Down: { point: [0.357432, 0.706272, -0.017609] }
  Leye_Inside: { point: [0.102124, 0.770103, -0.232068] }
  Leye_Outside: { point: [0.633165, 0.661259, -0.232068] }
  Reye_Up: { point: [-0.347219, 0.763011, -0.431208] }
  Reye_Down: { point: [-0.357431, 0.706272, -0.017609] }
  Reye_Inside: { point: [-0.102123, 0.770103, -0.232068] }
  Reye_Outside: { point: [-0.633164, 0.661260, -0.232068] }
  Lcheek_Up: { point: [0.479980, 0.612547, 0.053877] }
  Lcheek_Down: { point: [0.275733, 0.657478, 0.666617] }
  Lcheek_Outside: { point: [0.597908, 0.421271, 0.013028] }
  Rcheek_Up: { point: [-0.479979, 0.612548, 0.053877] }
  Rcheek_Down: { point: [-0.275732, 0.657477, 0.666617] }
  Rcheek_Outside: { point: [-0.597905, 0.421271, 0.013028] }
  Mouth_Up: { point: [0.000001, 0.741748, 0.743209] }
  Mouth_Down: { point: [0.000001, 0.677437, 0.921925] }
  Mouth_UpL1: { point: [0.066381, 0.740170, 0.748316] }
  Mouth_Lend: { point: [0.122549, 0.725932, 0.789165] }
  Mouth_UpR1: { point: [-0.066380, 0.740170, 0.748316] }
  Mouth_Rend: { point: [-0.122547, 0.725932, 0.789165] }
  Mouth_DownL: { point: [0.071487, 0.680880, 0.911713] }
  Mouth_DownR: { point: [-0.071486, 0.680880, 0.911713] }
  Chin: { point: [0.000001, 0.631790, 0.962774] }
  Chin_R1: { point: [-0.183821, 0.611146, 0.952562] }
  Chin_R2: { point: [-0.316582, 0.607108, 0.850439] }
  Chin_L1: { point: [0.183823, 0.611146, 0.952562] }
  Chin_L2: { point: [0.316583, 0.607109, 0.850439] }
