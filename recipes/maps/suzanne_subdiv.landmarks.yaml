# Landmarks for `facebake markers fit` on suzanne/suzanne_subdiv.obj (OBJ units, Y up, face -Z, monkey's left -X):
# the 8 hand-picked landmark points of suzanne_subdiv.markers.yaml (see its .check.txt).
markers:
  NoseHead: { point: [-0.000106, -20.577042, -82.466621] }
  Leye_Inside: { point: [-10.000000, 22.000000, -76.157901] }
  Leye_Outside: { point: [-62.000000, 22.000000, -65.499831] }
  Reye_Inside: { point: [10.000000, 22.000000, -76.157924] }
  Reye_Outside: { point: [62.000000, 22.000000, -65.499870] }
  Mouth_Lend: { point: [-12.000000, -78.000000, -71.832669] }
  Mouth_Rend: { point: [12.000000, -78.000000, -71.832670] }
  Chin: { point: [0.000000, -95.000000, -62.614178] }
