# Bayesian calibration of the APF controller (KP, KD, TND) of the female model: the posterior given
# the head retraction, head rotation and C4 rotation at 5.8 km/h, and what it predicts at 8.1 and
# 10 km/h (Sato 2014's sled pulses) — the thesis question "calibrated at 5.8, does it hold at 8.1
# and 10?" answered with bands instead of a point.  The targets are paper-e-multicase.yaml's twin
# curves (KP 1 /rad, KD 0.08 s/rad, TND 25 ms plus 2 % noise; make_target_multicase.py), so the
# answer is known.  The noise is left unknown (marginalised per curve).  Every design point runs in
# every case, so the emulator's runs at 8.1 and 10 km/h come free; only v58's curves enter the
# likelihood (strategy.predict), the others get posterior predictive bands from posterior draws run
# through the model (posterior_bands.csv).
name: thesis-bayes-apf-3
seed: 11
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
cases:
  v58:  {description: 5.8 km/h (calibrated), evaluator: {pulse: {delta_v: 1.61, peak: 42.0}}}
  v81:  {description: 8.1 km/h (predicted),  evaluator: {pulse: {delta_v: 2.25, peak: 27.0}}}
  v100: {description: 10 km/h (predicted),   evaluator: {pulse: {delta_v: 2.78, peak: 37.0}}}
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
strategy:
  type: bayes
  mode: metamodel
  predict: [v81, v100]
  initial_points: 30
  refine_points: 4
  iterations: 20
  steps: 500
  predictive_runs: 40
benchmark:
  truth: {KP: 1.0, KD: 0.08, TND: 0.025}
