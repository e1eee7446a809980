# yaml-language-server: $schema=../../docs/recipe.schema.json
# The real 41-marker AnimFace takes (CC BY-SA 4.0) cloned onto a real target: the jaw take's four
# clips and the cheeks, eyebrows and nose takes (one keyshape each, apex found by the bake).
# Drawn with every method by recipes/eval/capture_suzanne.yaml (docs/eval.md).
# Needs ../shared/data beside the repository (tests skip without it).
# suzanne_subdiv.obj: Y up, face -Z (the alignment rotates the capture ~180 deg), ~268 units wide;
# its two eyeballs are separate pieces with no marker: they are held at rest.
version: 1

characters:
  - name: animface_suzanne
    mesh: ../../../shared/data/suzanne/suzanne_subdiv.obj
    units: mm                      # the face at about the performer's size (as `facebake check` suggests)
    marker_file: ../maps/suzanne_subdiv.markers.yaml

expressions:
  - name: jaw
    file: ../../../shared/data/animface_mocap/JawMoCap.trc   # 60 Hz, cm, Y up
    neutral_frame: 0
    stable_markers: [ForeHead_M, ForeHead_L, ForeHead_R, NoseTop]
    clips:
      - { name: jaw_open,    frames: [330, 500] }
      - { name: jaw_forward, frames: [540, 700] }
      - { name: jaw_right,   frames: [920, 1040] }
      - { name: jaw_left,    frames: [1100, 1210] }
  - name: cheeks
    file: ../../../shared/data/animface_mocap/CheeksMoCap.trc   # 60 Hz, cm, Y up
    neutral_frame: 0
    stable_markers: [ForeHead_M, ForeHead_L, ForeHead_R, NoseTop]
  - name: eyebrows
    file: ../../../shared/data/animface_mocap/EyebrowsMoCap.trc   # 60 Hz, cm, Y up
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
