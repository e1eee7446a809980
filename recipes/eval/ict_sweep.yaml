# facebake eval: sweeps of the plain methods' settings on the ICT ground truth (same mesh,
# six expressions), the evidence behind the defaults in docs/eval.md; the tables are in
# docs/eval_sweep.md.
#
#   facebake eval recipes/eval/ict_sweep.yaml
#
# Same source, markers and expressions as ict.yaml (see there).
version: 1
name: ict_sweep

source:
  neutral: ../../../shared/data/ict_facekit/neutral.obj
  shapes: ../../../shared/data/ict_facekit
  units: cm
  markers: ict_facekit.markers.yaml

methods:
  - { method: convex, constraint_weight: 0.5, label: convex_w0.5 }
  - { method: convex, constraint_weight: 1, label: convex_w1 }
  - { method: convex, constraint_weight: 2, label: convex_w2 }
  - { method: convex, constraint_weight: 5, label: convex_w5 }
  - { method: convex, constraint_weight: 20, label: convex_w20 }
  - { method: convex, constraint_weight: 100, label: convex_w100 }
  - { method: convex, anchor_beyond: 1.0, label: convex_anchor1 }     # 1 marker spacing = 20 mm here
  - { method: convex, anchor_beyond: 1.5, label: convex_anchor1.5 }
  - { method: convex, anchor_beyond: 2.0, label: convex_anchor2 }
  - { method: convex, anchor_beyond: 1.0, anchor_weight: 0.1, label: convex_anchor1_w0.1 }
  - default                                                            # the bake's default
  - { method: cotangent, constraint_weight: 1, label: cotangent_w1 }
  - { method: cotangent, constraint_weight: 100, label: cotangent_w100 }
  - { method: uniform, constraint_weight: 1, label: uniform_w1 }
  - { method: uniform, constraint_weight: 100, label: uniform_w100 }
  # The refinements (src/solve/deform.rs, docs/eval.md "The defaults"): RBF prior β, rotation steps.
  - { method: convex, rotations: 1, rbf_prior: 0, label: convex_rot1 }
  - { method: convex, rotations: 3, rbf_prior: 0, label: convex_rot3 }
  - { method: uniform, rotations: 1, rbf_prior: 0, label: uniform_rot1 }
  - { method: convex, rbf_prior: 0.1, label: convex_prior0.1 }
  - { method: convex, rbf_prior: 0.3, label: convex_prior0.3 }
  - { method: convex, rbf_prior: 1, label: convex_prior1 }
  - { method: uniform, rbf_prior: 0.3, label: uniform_prior0.3 }
  - { method: convex, rbf_prior: 0.3, rotations: 1, label: convex_prior0.3_rot1 }
  - { method: convex, rbf_prior: 0.3, rotations: 2, label: convex_prior0.3_rot2 }
  - { method: convex, rbf_prior: 0.5, rotations: 1, label: convex_prior0.5_rot1 }
  - { method: uniform, rbf_prior: 0.3, rotations: 1, label: uniform_prior0.3_rot1 }
  - { method: cotangent, rbf_prior: 0.3, rotations: 1, label: cotangent_prior0.3_rot1 }
  # The tension (membrane term, src/solve/deform.rs): alone, then with the prior and one rotation step.
  - { method: convex, tension: 0.1, label: convex_tension0.1 }
  - { method: convex, tension: 0.2, label: convex_tension0.2 }
  - { method: convex, tension: 0.3, label: convex_tension0.3 }
  - { method: convex, tension: 0.2, rbf_prior: 0.2, label: convex_tension0.2_prior0.2 }
  - { method: convex, tension: 0.2, rotations: 1, label: convex_tension0.2_rot1 }
  - { method: convex, tension: 1, label: convex_tension1 }
  - { method: convex, tension: 0.3, rotations: 1, label: convex_tension0.3_rot1 }
  - { method: convex, tension: 0.1, rbf_prior: 0.2, rotations: 1, label: convex_tension0.1_prior0.2_rot1 }
  - { method: convex, tension: 0.2, rbf_prior: 0.2, rotations: 1, label: convex_tension0.2_prior0.2_rot1 }
  - { method: convex, tension: 0.3, rbf_prior: 0.2, rotations: 1, label: convex_tension0.3_prior0.2_rot1 }
  - { method: convex, tension: 0.2, rbf_prior: 0.3, rotations: 1, label: convex_tension0.2_prior0.3_rot1 }
  - { method: convex, tension: 0.2, rbf_prior: 0.1, rotations: 1, label: convex_tension0.2_prior0.1_rot1 }
  - { method: uniform, tension: 0.2, rbf_prior: 0.2, rotations: 1, label: uniform_tension0.2_prior0.2_rot1 }
  - { method: cotangent, tension: 0.2, rbf_prior: 0.2, rotations: 1, label: cotangent_tension0.2_prior0.2_rot1 }
  # The far pull (src/solve/deform.rs): toward rest beyond far_pull_beyond spacings, with the other three.
  - { method: convex, far_pull: 0.4, label: convex_far0.4 }
  - { method: convex, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.3, label: convex_t0.2_p0.2_rot1_far0.3 }
  - { method: convex, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.5, label: convex_t0.2_p0.2_rot1_far0.5 }
  - { method: convex, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.7, label: convex_t0.2_p0.2_rot1_far0.7 }
  - { method: convex, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, far_pull_beyond: 0.5, label: convex_t0.2_p0.2_rot1_far0.4_from0.5 }
  - { method: convex, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, far_pull_beyond: 1.5, label: convex_t0.2_p0.2_rot1_far0.4_from1.5 }
  # The incompressible skin (src/solve/incompressible.rs): the default without it, and other weights.
  - { method: convex, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, label: convex_t0.2_p0.2_rot1_far0.4 }
  - { method: convex, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.003, label: convex_t0.2_p0.2_rot1_far0.4_inc0.003 }
  - { method: convex, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.03, label: convex_t0.2_p0.2_rot1_far0.4_inc0.03 }
  - { method: convex, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.1, label: convex_t0.2_p0.2_rot1_far0.4_inc0.1 }
  - { method: convex, incompressible: 0.01, label: convex_inc0.01 }
  - { method: uniform, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, label: uniform_t0.2_p0.2_rot1_far0.4_inc0.01 }
  # The prior against the mouth opening (docs/eval.md, "Lips, eyelids and the mouth opening"): the default with a weaker prior or none.
  - { method: convex, tension: 0.2, rbf_prior: 0.1, rotations: 1, far_pull: 0.4, label: convex_t0.2_p0.1_rot1_far0.4 }
  - { method: convex, tension: 0.2, rbf_prior: 0, rotations: 1, far_pull: 0.4, label: convex_t0.2_p0_rot1_far0.4 }
  - { method: uniform, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, label: uniform_t0.2_p0.2_rot1_far0.4 }
  - { method: cotangent, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, label: cotangent_t0.2_p0.2_rot1_far0.4 }
  # the whole default with its tension changed (fitted: the single shapes' mouth opening), then its jaw bulge
  - { method: convex, anchor_beyond: 3, tension: 0.05, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.3, lip_pull: 0.5, lip_line_tension: 0, label: default_tension0.05 }
  - { method: convex, anchor_beyond: 3, tension: 0.1, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.3, lip_pull: 0.5, lip_line_tension: 0, label: default_tension0.1 }
  - { method: convex, anchor_beyond: 3, tension: 0.15, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.3, lip_pull: 0.5, lip_line_tension: 0, label: default_tension0.15 }
  - { method: convex, anchor_beyond: 3, tension: 0.2, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.3, lip_pull: 0.5, lip_line_tension: 0, label: default_tension0.2 }
  - { method: convex, anchor_beyond: 3, tension: 0.1, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0, lip_pull: 0.5, lip_line_tension: 0, label: default_bulge0 }
  - { method: convex, anchor_beyond: 3, tension: 0.1, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.2, lip_pull: 0.5, lip_line_tension: 0, label: default_bulge0.2 }
  - { method: convex, anchor_beyond: 3, tension: 0.1, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.3, lip_pull: 0.5, lip_line_tension: 0, label: default_bulge0.3 }
  - { method: convex, anchor_beyond: 3, tension: 0.1, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.4, lip_pull: 0.5, lip_line_tension: 0, label: default_bulge0.4 }
  - { method: convex, anchor_beyond: 3, tension: 0.1, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.5, lip_pull: 0.5, lip_line_tension: 0, label: default_bulge0.5 }
  - { method: convex, anchor_beyond: 3, tension: 0.1, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.3, lip_pull: 0, lip_line_tension: 1, label: default_lip0 }
  - { method: convex, anchor_beyond: 3, tension: 0.1, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.3, lip_pull: 0.25, lip_line_tension: 0, label: default_lip0.25 }
  - { method: convex, anchor_beyond: 3, tension: 0.1, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.3, lip_pull: 1, lip_line_tension: 0, label: default_lip1 }
  - { method: convex, anchor_beyond: 3, tension: 0.1, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.3, lip_pull: 2, lip_line_tension: 0, label: default_lip2 }
  - { method: convex, anchor_beyond: 3, tension: 0.1, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.3, lip_pull: 0.5, lip_line_tension: 0.3, label: default_line0.3 }
  - { method: convex, anchor_beyond: 3, tension: 0.1, rbf_prior: 0.2, rotations: 1, far_pull: 0.4, incompressible: 0.01, jaw_bulge: 0.3, lip_pull: 0.5, lip_line_tension: 1, label: default_line1 }
  - { method: rbf, kernel: multiquadric, label: rbf_multiquadric }
  - { method: rbf, kernel: thin_plate, label: rbf_thin_plate }
  - { method: rbf, kernel: cubic, label: rbf_cubic }
  - { method: rbf, kernel: linear, label: rbf_linear }
targets: [same]
far_from_markers_mm: 30

expressions:
  - { name: anger, facs: 4+5+7+23, shapes: { browDown_L: 1.0, browDown_R: 1.0, eyeWide_L: 0.3, eyeWide_R: 0.3, eyeSquint_L: 0.6, eyeSquint_R: 0.6, mouthPress_L: 0.8, mouthPress_R: 0.8 } }
  - { name: disgust, facs: 9+15+16, shapes: { noseSneer_L: 1.0, noseSneer_R: 1.0, mouthFrown_L: 0.6, mouthFrown_R: 0.6, mouthLowerDown_L: 0.5, mouthLowerDown_R: 0.5 } }
  - { name: fear, facs: 1+2+4+5+7+20+26, shapes: { browInnerUp_L: 1.0, browInnerUp_R: 1.0, browOuterUp_L: 0.6, browOuterUp_R: 0.6, browDown_L: 0.3, browDown_R: 0.3, eyeWide_L: 0.8, eyeWide_R: 0.8, eyeSquint_L: 0.2, eyeSquint_R: 0.2, mouthStretch_L: 0.8, mouthStretch_R: 0.8, jawOpen: 0.3 } }
  - { name: happiness, facs: 6+12, shapes: { cheekSquint_L: 1.0, cheekSquint_R: 1.0, mouthSmile_L: 1.0, mouthSmile_R: 1.0 } }
  - { name: sadness, facs: 1+4+15, shapes: { browInnerUp_L: 1.0, browInnerUp_R: 1.0, browDown_L: 0.4, browDown_R: 0.4, mouthFrown_L: 0.8, mouthFrown_R: 0.8 } }
  - { name: surprise, facs: 1+2+5B+26, shapes: { browInnerUp_L: 1.0, browInnerUp_R: 1.0, browOuterUp_L: 1.0, browOuterUp_R: 1.0, eyeWide_L: 0.5, eyeWide_R: 0.5, jawOpen: 0.6 } }

single_shapes: all                                  # the tension and jaw bulge are fitted on these

outputs:
  markdown: ../../docs/eval_sweep.md    # its block (ict_sweep), between the markers
