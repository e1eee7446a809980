# facebake eval: the seed paper's comparison (convex vs cotangent vs uniform Laplacian vs RBF)
# measured against dense ground truth.
#
#   facebake eval recipes/eval/ict.yaml --report out/eval/ict.json
#   facebake eval recipes/eval/ict.yaml --place-markers     # rewrites ict_facekit.markers.yaml
#
# Ground truth: the ICT FaceKit narrow face (6706 vertices, cm, MIT licence) and its 53 ARKit
# shapes, from ../shared/data beside the repository (not committed; see shared/data/SOURCES.md).
# The six basic expressions are composed from the shapes after the EMFACS prototypes
# (Ekman & Friesen); the AU -> ARKit mapping and the intensity choices are explained in
# docs/eval.md. Every path is relative to this file.
version: 1
name: ict_facekit

source:
  neutral: ../../../shared/data/ict_facekit/neutral.obj
  shapes: ../../../shared/data/ict_facekit          # <shape>.obj, same vertex order
  units: cm
  markers: ict_facekit.markers.yaml                 # written by --place-markers (committed)

placement:                                          # how --place-markers builds the map
  capture: ../../../shared/data/animface_mocap/JawMoCap.trc   # the real 41-marker layout
  frame: 0                                          # its neutral frame
  landmarks: ../../../shared/data/ict_facekit/landmarks.json  # Multi-PIE 68 vertex ids
  sigma_mm: 25

correspondence:                                     # retarget::correspond from landmarks (docs/eval.md)
  landmark_file: ../../../shared/data/ict_facekit/landmarks.json
  landmarks: [36, 39, 42, 45, 30, 48, 54, 8]        # iBUG 0-based: eye corners, nose tip, mouth corners, chin
  points: [41, 150, 500, 2000]                      # the curve: single shapes through N found points
  methods: [convex, default]

methods: [convex, cotangent, uniform, rbf, default]   # plain methods (Laplacian at w = 5, no anchors) and the bake default
targets: [same, subdivided, warped]                # warped: a different face, its map found from landmarks
far_from_markers_mm: 30                             # 1.5 marker spacings: the far region is the border, not the gaps

expressions:
  - name: anger                                     # AU4 + AU5 + AU7 + AU23
    facs: 4+5+7+23
    shapes: { browDown_L: 1.0, browDown_R: 1.0, eyeWide_L: 0.3, eyeWide_R: 0.3,
              eyeSquint_L: 0.6, eyeSquint_R: 0.6, mouthPress_L: 0.8, mouthPress_R: 0.8 }
  - name: disgust                                   # AU9 + AU15 + AU16
    facs: 9+15+16
    shapes: { noseSneer_L: 1.0, noseSneer_R: 1.0, mouthFrown_L: 0.6, mouthFrown_R: 0.6,
              mouthLowerDown_L: 0.5, mouthLowerDown_R: 0.5 }
  - name: fear                                      # AU1 + AU2 + AU4 + AU5 + AU7 + AU20 + AU26
    facs: 1+2+4+5+7+20+26
    shapes: { browInnerUp_L: 1.0, browInnerUp_R: 1.0, browOuterUp_L: 0.6, browOuterUp_R: 0.6,
              browDown_L: 0.3, browDown_R: 0.3, eyeWide_L: 0.8, eyeWide_R: 0.8,
              eyeSquint_L: 0.2, eyeSquint_R: 0.2, mouthStretch_L: 0.8, mouthStretch_R: 0.8,
              jawOpen: 0.3 }
  - name: happiness                                 # AU6 + AU12
    facs: 6+12
    shapes: { cheekSquint_L: 1.0, cheekSquint_R: 1.0, mouthSmile_L: 1.0, mouthSmile_R: 1.0 }
  - name: sadness                                   # AU1 + AU4 + AU15
    facs: 1+4+15
    shapes: { browInnerUp_L: 1.0, browInnerUp_R: 1.0, browDown_L: 0.4, browDown_R: 0.4,
              mouthFrown_L: 0.8, mouthFrown_R: 0.8 }
  - name: surprise                                  # AU1 + AU2 + AU5B + AU26
    facs: 1+2+5B+26
    shapes: { browInnerUp_L: 1.0, browInnerUp_R: 1.0, browOuterUp_L: 1.0, browOuterUp_R: 1.0,
              eyeWide_L: 0.5, eyeWide_R: 0.5, jawOpen: 0.6 }

single_shapes: all                                  # and each of the 53 shapes on its own

outputs:
  markdown: ../../docs/eval.md                      # tables between the eval markers
  contact_sheet:
    path: ../../docs/images/eval_contact_sheet.png
    target: same
    cell_height: 150
    error_scale_mm: 5
    motion_scale_mm: 20
    yaw_deg: 20
    methods: [convex, cotangent, uniform, rbf, default]   # default: convex + rbf prior + 1 rotation step
  marker_preview: ../../docs/images/eval_markers.png
