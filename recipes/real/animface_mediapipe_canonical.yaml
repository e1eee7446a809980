# The four real 41-marker AnimFace takes (CC BY-SA 4.0) cloned onto mediapipe_canonical/canonical_face_model.obj with the map
# fitted by `facebake markers fit` (recipes/maps/fit_maps.sh). Needs ../shared/data (tests skip without it).
version: 1

characters:
  - name: animface_mediapipe_canonical
    mesh: ../../../shared/data/mediapipe_canonical/canonical_face_model.obj
    units: cm
    marker_file: ../maps/mediapipe_canonical.fitted.markers.yaml

expressions:
  - name: cheeks
    file: ../../../shared/data/animface_mocap/CheeksMoCap.trc   # 60 Hz, cm, Y up
    neutral_frame: 0
    stable_markers: [ForeHead_M, ForeHead_L, ForeHead_R, NoseTop]
  - name: eyebrows
    file: ../../../shared/data/animface_mocap/EyebrowsMoCap.trc   # 60 Hz, cm, Y up
    neutral_frame: 0
    stable_markers: [ForeHead_M, ForeHead_L, ForeHead_R, NoseTop]
  - name: jaw
    file: ../../../shared/data/animface_mocap/JawMoCap.trc   # 60 Hz, cm, Y up
    neutral_frame: 0
    stable_markers: [ForeHead_M, ForeHead_L, ForeHead_R, NoseTop]
  - name: nose
    file: ../../../shared/data/animface_mocap/NoseMoCap.trc   # 60 Hz, cm, Y up
    neutral_frame: 0
    stable_markers: [ForeHead_M, ForeHead_L, ForeHead_R, NoseTop]

solve:
  weights: convex

output:
  targets: keyshapes
