# Paper E in one study: the APF controller (KP, KD, TND) of the female model calibrated against
# the head retraction, head rotation and C4 rotation of Sato 2014's three sled pulses at once —
# 5.8, 8.1 and 10 km/h, three load cases of one study — instead of a study per severity glued by a
# script.  The targets are the model's own curves at KP 1 /rad, KD 0.08 s/rad, TND 25 ms plus 2 %
# noise (make_target_multicase.py): a twin, so the answer is known.  Each case changes only the
# pulse of the base evaluator; responses are addressed case.response.
name: thesis-paper-e-multicase
seed: 5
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
  channels: [head_cg_x_rel_t1, head_rot_rel_t1, c4_rot_y]
responses:
  retraction: {history: head_cg_x_rel_t1}       # m
  head_rot:   {history: head_rot_rel_t1}        # rad
  c4_rot:     {history: c4_rot_y}               # rad
  peak_rot:   {from: head_rot, op: max}         # rad
cases:
  v58:  {description: 5.8 km/h, evaluator: {pulse: {delta_v: 1.61, peak: 42.0}}}
  v81:  {description: 8.1 km/h, evaluator: {pulse: {delta_v: 2.25, peak: 27.0}}}
  v100: {description: 10 km/h,  evaluator: {pulse: {delta_v: 2.78, peak: 37.0}}}
composites:
  rot_growth: "v100.peak_rot - v58.peak_rot"    # rad: how much more the head rotates at 10 km/h
targets:
  t58:  {file: data/multicase_v58.csv, time: time}
  t81:  {file: data/multicase_v81.csv, time: time}
  t100: {file: data/multicase_v100.csv, time: time}
objective:
  terms:
    - {type: curve_mse, response: v58.retraction,  target: t58.head_cg_x_rel_t1}
    - {type: curve_mse, response: v58.head_rot,    target: t58.head_rot_rel_t1}
    - {type: curve_mse, response: v58.c4_rot,      target: t58.c4_rot_y}
    - {type: curve_mse, response: v81.retraction,  target: t81.head_cg_x_rel_t1}
    - {type: curve_mse, response: v81.head_rot,    target: t81.head_rot_rel_t1}
    - {type: curve_mse, response: v81.c4_rot,      target: t81.c4_rot_y}
    - {type: curve_mse, response: v100.retraction, target: t100.head_cg_x_rel_t1}
    - {type: curve_mse, response: v100.head_rot,   target: t100.head_rot_rel_t1}
    - {type: curve_mse, response: v100.c4_rot,     target: t100.c4_rot_y}
# Two global iterations first: from the centre, plain SRSM zooms into a second basin at KP = 0
# (KD 0.24 s/rad, TND 48 ms: objective 0.00467 against the truth's 0.00329).
strategy: {type: srsm, iterations: 10, design: d_optimal, surface: linear, optimizer: hybrid_sa, global_iterations: 2}
benchmark:
  truth: {KP: 1.0, KD: 0.08, TND: 0.025}
