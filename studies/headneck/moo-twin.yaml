# The trade-off a calibration makes: head retraction against head rotation.  The APF controller
# (KP, KD, TND) of the female model in the 5.8 km/h sled case, against the twin target of
# twin-apf-3.yaml (made with KP 1 /rad, KD 0.08 s/rad, TND 25 ms plus 2 % noise), with the two
# curve errors as two objectives instead of one weighted sum: the Pareto front shows what fitting
# one curve better costs the other.  Strategy moo (RBF surfaces, NSGA-II on them).
name: headneck-moo-twin
seed: 3
parameters:
  KP:  {lower: 0.0,   upper: 10.0, unit: 1/rad}
  KD:  {lower: 0.0,   upper: 1.0, unit: s/rad}
  TND: {lower: 0.010, upper: 0.060, unit: s}
evaluator:
  type: headneck
  model: female50
  duration: 0.25
  pulse: {type: sled, delta_v: 1.61, peak: 42.0}
  controller: {type: apf, kp: "{KP}", kd: "{KD}", delay: "{TND}"}
  muscles: {damping: 30000.0, cocontraction: 0.02}
  channels: [head_cg_x_rel_t1, head_rot_rel_t1]
responses:
  retraction: {history: head_cg_x_rel_t1}
  head_rot:   {history: head_rot_rel_t1}
targets:
  twin: {file: data/twin3_target.csv, time: time}
objectives:
  - {name: retraction_error, terms: [{type: curve_mse, response: retraction, target: twin.head_cg_x_rel_t1}]}
  - {name: rotation_error, terms: [{type: curve_mse, response: head_rot, target: twin.head_rot_rel_t1}]}
strategy: {type: moo, iterations: 6, points: 8, surface: rbf, reference_point: [0.1, 0.15]}
