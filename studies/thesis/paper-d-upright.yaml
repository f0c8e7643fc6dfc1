# Paper D (i): co-contraction level per muscle group so that the head stays upright under
# gravity.  Gravity is switched on unbalanced ("on": the neutral posture is not pre-balanced), no
# pulse, 0.2 s; the objective is the head's rotation and vertical displacement against zero
# (data/upright_target.csv), scaled so 0.01 rad and 1 mm count alike.  The thesis grouped the
# VIVA muscles into eight groups (Olafsdottir 2019); the reduced model has ten.  Without
# co-contraction the head flexes 16 degrees in 0.2 s; 2 % everywhere extends it 3 degrees.
name: thesis-paper-d-upright
seed: 4
parameters:
  CCO_scm: {lower: 0.0, upper: 0.05, unit: fraction}
  CCO_trapezius: {lower: 0.0, upper: 0.05, unit: fraction}
  CCO_splenius: {lower: 0.0, upper: 0.05, unit: fraction}
  CCO_semispinalis_capitis: {lower: 0.0, upper: 0.05, unit: fraction}
  CCO_levator_scapulae: {lower: 0.0, upper: 0.05, unit: fraction}
  CCO_scalenes: {lower: 0.0, upper: 0.05, unit: fraction}
  CCO_infrahyoid: {lower: 0.0, upper: 0.05, unit: fraction}
  CCO_deep_anterior: {lower: 0.0, upper: 0.05, unit: fraction}
  CCO_deep_posterior: {lower: 0.0, upper: 0.05, unit: fraction}
  CCO_suboccipitals: {lower: 0.0, upper: 0.05, unit: fraction}
evaluator:
  type: headneck
  model: female50
  duration: 0.2
  gravity: "on"
  pulse: {type: none}
  controller: {type: none}
  muscles: {damping: 0.0, cocontraction: {scm: "{CCO_scm}", trapezius: "{CCO_trapezius}", splenius: "{CCO_splenius}", semispinalis_capitis: "{CCO_semispinalis_capitis}", levator_scapulae: "{CCO_levator_scapulae}", scalenes: "{CCO_scalenes}", infrahyoid: "{CCO_infrahyoid}", deep_anterior: "{CCO_deep_anterior}", deep_posterior: "{CCO_deep_posterior}", suboccipitals: "{CCO_suboccipitals}"}}
  channels: [head_rot_y, head_cg_z]
responses:
  head_rot: {history: head_rot_y}
  head_z:   {history: head_cg_z}
  head_rot_end: {from: head_rot, op: final}
targets:
  upright: {file: data/upright_target.csv, time: time}
objective:
  terms:
    - {type: curve_mse, response: head_rot, target: upright.head_rot_y, scale: 0.01}
    - {type: curve_mse, response: head_z,   target: upright.head_cg_z, scale: 0.001}
ratings: []
strategy: {type: srsm, iterations: 10, design: d_optimal, surface: linear, optimizer: hybrid_sa}
