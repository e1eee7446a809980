# facebake eval, capture kind, on the demo fixtures (runs offline): the synthetic capture of
# ../demo.yaml cloned with every method onto the demo head, as a contact sheet.
#
#   facebake eval recipes/eval/capture_demo.yaml --out out/capture_demo
#
# See capture_lee_perry_smith.yaml for the real capture. Every path is relative to this file.
version: 1
name: demo_head

capture:
  bake: ../demo.yaml
  character: demo_head        # default: the recipe's first character
  # clips: [anger, surprise]  # default: every clip of the character, in recipe order

methods: [convex, cotangent, uniform, rbf, default]

sheet:
  path: ../../out/capture_sheet_demo.png
  cell_height: 120
  motion_scale_mm: 20
