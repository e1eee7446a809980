# Landmarks for `facebake markers fit` on mediapipe_canonical/canonical_face_model.obj (cm, Y up, face +Z,
# subject's left +X): MediaPipe's fixed vertex numbering (0-based `v` lines): 4 nose tip, 263/362 left eye
# outer/inner corner, 33/133 right eye outer/inner corner, 291/61 left/right mouth corner, 199 chin front.
markers:
  NoseHead: 4
  Leye_Inside: 362
  Leye_Outside: 263
  Reye_Inside: 133
  Reye_Outside: 33
  Mouth_Lend: 291
  Mouth_Rend: 61
  Chin: 199
