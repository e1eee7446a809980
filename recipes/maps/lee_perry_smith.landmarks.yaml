# Landmarks for `facebake markers fit` on lee_perry_smith/LeePerrySmith.obj (OBJ units, Y up, face +Z):
# the 8 hand-picked landmark points of lee_perry_smith.markers.yaml (see its .check.txt).
markers:
  NoseHead: { point: [-0.08791500, 1.09869300, 2.59325800] }
  Leye_Inside: { point: [0.19000000, 1.67000000, 1.83799555] }
  Leye_Outside: { point: [0.87000000, 1.66000000, 1.61326729] }
  Reye_Inside: { point: [-0.37000000, 1.70000000, 1.84130418] }
  Reye_Outside: { point: [-1.05000000, 1.66000000, 1.67017145] }
  Mouth_Lend: { point: [0.52000000, 0.41000000, 2.04255709] }
  Mouth_Rend: { point: [-0.54000000, 0.41000000, 2.12116373] }
  Chin: { point: [-0.05000000, -0.30000000, 2.25478285] }
