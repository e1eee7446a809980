# facebake eval, capture kind: the real AnimFace capture cloned onto suzanne with every method,
# drawn as a contact sheet (no ground truth on this target: a picture to look at).
#
#   facebake eval recipes/eval/capture_suzanne.yaml [--report out/capture_suzanne.json]
#
# Each row is the bake of ../real/animface_suzanne.yaml with its solve section replaced (plain
# methods: refinements off; default: the bake's defaults); columns are clips at their apex.
# Needs ../shared/data beside the repository. Every path is relative to this file.
version: 1
name: suzanne

capture:
  bake: ../real/animface_suzanne.yaml

methods: [convex, cotangent, uniform, rbf, default]
variants:                      # more rows: the default with one setting changed
  - { name: no_jaw_bulge, solve: { jaw_bulge: 0 } }

markdown: ../../docs/eval.md   # the table of every measure, between its markers

sheet:
  path: ../../docs/images/capture_sheet_suzanne.png
  cell_height: 170
  yaw_deg: 20                  # the camera turned from the face front (the face frame of the markers)
  motion_scale_mm: 20          # |U| at the top of the colour bar, mm of the performer's face

renders:                       # full size, plain convex beside the default, front and three quarters
  path: ../../docs/images/capture_renders_suzanne.png
  height: 600
