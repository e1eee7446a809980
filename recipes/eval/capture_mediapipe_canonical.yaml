# facebake eval, capture kind: the real AnimFace capture cloned onto the MediaPipe canonical face with every
# method (no ground truth here: the measures that need none, and full-size renders).
#
#   facebake eval recipes/eval/capture_mediapipe_canonical.yaml [--report out/capture_mediapipe_canonical.json]
#
# Each row is the bake of ../real/animface_mediapipe_canonical.yaml with its solve section replaced (plain
# methods: refinements off; default: the bake's defaults); columns are clips at their apex.
# Needs ../shared/data beside the repository. Every path is relative to this file.
version: 1
name: mediapipe_canonical

capture:
  bake: ../real/animface_mediapipe_canonical.yaml

methods: [convex, cotangent, uniform, rbf, default]
variants:                      # more rows: the default with one setting changed
  - { name: no_jaw_bulge, solve: { jaw_bulge: 0 } }

markdown: ../../docs/eval.md   # the table of every measure, between its markers

renders:                       # full size, plain convex beside the default, front and three quarters
  path: ../../docs/images/capture_renders_mediapipe_canonical.png
  height: 600
