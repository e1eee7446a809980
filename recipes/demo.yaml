# yaml-language-server: $schema=../docs/recipe.schema.json
# facebake demo recipe: the six basic expressions of a synthetic 41-marker capture,
# cloned onto the project's own demo head. Every path is relative to this file.
# Bake it:   cargo run --release -- bake recipes/demo.yaml --out out/demo
version: 1

characters:
  - name: demo_head
    mesh: ../fixtures/demo_head.glb       # glTF target (metres, +Y up)
    node: Head                            # the node whose mesh is deformed
    marker_file: ../fixtures/demo_head.markers.yaml

expressions:
  - name: basic
    file: ../fixtures/demo_expressions.trc   # 60 Hz, mm (stated in the file), Y up
    up_axis: y
    neutral_frame: 0
    stable_markers: [ForeHead_M, ForeHead_L, ForeHead_R, NoseTop]
    clips:                                # rows are 0-based and inclusive
      - { name: anger,     frames: [30, 99] }
      - { name: disgust,   frames: [100, 169] }
      - { name: fear,      frames: [170, 239] }
      - { name: happiness, frames: [240, 309] }
      - { name: sadness,   frames: [310, 379] }
      - { name: surprise,  frames: [380, 449], apex: auto }

solve:
  method: laplacian      # or rbf
  weights: convex        # mean-value weights (the seed paper's); cotangent, uniform
  constraint_weight: 5.0  # soft-constraint weight (residual at the markers falls as 1/w^2)

output:
  format: glb
  targets: keyshapes     # one morph target per clip at its apex; or `frames`
  animations: true       # one weights animation per clip
