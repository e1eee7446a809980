# Landmarks for `facebake markers fit` on suzanne/suzanne_lowpoly.obj: the 8 landmarks of suzanne_subdiv.landmarks.yaml
# taken into this mesh's frame like suzanne_lowpoly.all41.landmarks.yaml (rotation (x, y, z) -> (-x, -z, -y): this OBJ
# faces +Y with the chin at +Z; scale 0.010212, centre to centre); `markers fit` projects them onto the surface.
markers:
  NoseHead: { point: [0.000002, 0.834530, 0.202743] }
  Leye_Inside: { point: [0.102124, 0.770103, -0.232068] }
  Leye_Outside: { point: [0.633165, 0.661259, -0.232068] }
  Reye_Inside: { point: [-0.102123, 0.770103, -0.232068] }
  Reye_Outside: { point: [-0.633164, 0.661260, -0.232068] }
  Mouth_Lend: { point: [0.122549, 0.725932, 0.789165] }
  Mouth_Rend: { point: [-0.122547, 0.725932, 0.789165] }
  Chin: { point: [0.000001, 0.631790, 0.962774] }
