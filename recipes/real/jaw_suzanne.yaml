# yaml-language-server: $schema=../../docs/recipe.schema.json
# The real 41-marker jaw take (AnimFace, CC BY-SA 4.0) cloned onto a real target.
# Needs ../shared/data beside the repository (tests skip without it).
# suzanne_subdiv.obj: Y up, face -Z (the alignment rotates the capture ~180 deg), ~268 units wide;
# its two eyeballs are separate pieces with no marker: they are held at rest.
version: 1

characters:
  - name: jaw_suzanne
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

solve:
  weights: convex

output:
  targets: keyshapes
