# The four real 41-marker AnimFace takes (CC BY-SA 4.0) cloned onto ict_facekit/neutral.obj with the map
# fitted by `facebake markers fit` (recipes/maps/fit_maps.sh). Needs ../shared/data (tests skip without it).
version: 1

characters:
  - name: animface_ict_facekit
    mesh: ../../../shared/data/ict_facekit/neutral.obj
    units: cm
    marker_file: ../maps/ict_facekit.fitted.markers.yaml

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
