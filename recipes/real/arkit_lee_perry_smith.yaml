# yaml-language-server: $schema=../../docs/recipe.schema.json
# An ARKit morph library for Lee Perry-Smith: the ICT-FaceKit ARKit shapes (MIT) as a
# template face, sampled at the 41 points of its map and cloned onto the head through the
# head's own 41-marker map. Needs ../shared/data beside the repository (tests skip without it).
version: 1

characters:
  - name: arkit_lee_perry_smith
    mesh: ../../../shared/data/lee_perry_smith/LeePerrySmith.obj
    units: 0.0594                 # metres per OBJ unit (as `facebake check` suggests)
    marker_file: ../maps/lee_perry_smith.markers.yaml

expressions:
  - name: arkit
    template:
      neutral: ../../../shared/data/ict_facekit/neutral.obj   # shapes: every other .obj beside it
      units: cm
      marker_file: ../eval/ict_facekit.markers.yaml            # the same 41 point names
      naming: arkit               # eyeBlinkLeft …; ICT's browInnerUp_L + _R become browInnerUp
      complete: true              # ICT has no tongueOut: an empty target of that name

output:
  targets: keyshapes

takes:                          # a Live Link Face take (60 fps, 180 rows, 8 frames dropped) played on the 52 targets
  - name: dao
    file: ../../../shared/data/arkit_livelink/dao_blendshapes.csv
