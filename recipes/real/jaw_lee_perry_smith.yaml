# yaml-language-server: $schema=../../docs/recipe.schema.json
# The real 41-marker jaw take (AnimFace, CC BY-SA 4.0) cloned onto a real target.
# Needs ../shared/data beside the repository (tests skip without it).
# LeePerrySmith.obj: Y up, face +Z, arbitrary units (~0.17 per cm of the scan).
version: 1

characters:
  - name: jaw_lee_perry_smith
    mesh: ../../../shared/data/lee_perry_smith/LeePerrySmith.obj
    units: 0.0594                 # metres per OBJ unit: the face at the performer's size (as `facebake check` suggests)
    marker_file: ../maps/lee_perry_smith.markers.yaml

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

solve:
  weights: convex

output:
  targets: keyshapes
