# Calibrating the passive joints of the male head-neck model against real PMHS data:
# Stemper et al. 2004, 1.8 m/s rear impact of isolated head-necks, T1 potted at 25° (no muscle
# activity).  The objective is the MSE against the corridor mid-lines (data/stemper2004-midlines.csv,
# made by `python -m neckopt.headneck.validation data/stemper2004-midlines.csv` from the shipped
# corridors); CORA against the same mid-lines is reported for every run.  The shipped joints
# are NOT this study's result: they come from the quasi-static segment data alone, and this
# case validates them (docs/validation.md).  The study shows how far a fit to the one PMHS case
# would move the scales (1 = the shipped joints), and how well they are determined.
name: stemper2004-1.8ms
seed: 2004
parameters:
  damping_scale:   {lower: 0.2, upper: 3.0}    # × 10 % of each law's stiffness at neutral (HYOID's ratio)
  failure_reach:   {lower: 0.25, upper: 1.0}   # past the data, 90 % of the failure moment within × ROM
  stiffness_scale: {lower: 0.5, upper: 2.0}    # × the moments fitted to the segment data
evaluator:
  type: headneck
  model: male50
  duration: 0.13
  gravity: balanced
  pulse: {type: t1, file: ../../src/neckopt/headneck/data/stemper2004-1.8ms/t1_pulse.csv, t1_inclination: 0.436332}
  controller: {type: none}
  joints:
    damping_scale: "{damping_scale}"
    stiffness_scale: "{stiffness_scale}"
    failure_reach: "{failure_reach}"
  channels: [head_rot_rel_t1, head_cg_x_rel_t1, c2c3, c3c4, c4c5, c5c6, c6c7]
responses:
  ht1_angle:  {history: head_rot_rel_t1}
  retraction: {history: head_cg_x_rel_t1}
  c23: {history: c2c3}
  c34: {history: c3c4}
  c45: {history: c4c5}
  c56: {history: c5c6}
  c67: {history: c6c7}
targets:
  pmhs: {file: data/stemper2004-midlines.csv, time: time}
objective:
  terms:
    - {type: curve_mse, response: ht1_angle,  target: pmhs.head_rot_rel_t1}
    - {type: curve_mse, response: retraction, target: pmhs.head_cg_x_rel_t1}
    - {type: curve_mse, response: c23, target: pmhs.c2c3}
    - {type: curve_mse, response: c34, target: pmhs.c3c4}
    - {type: curve_mse, response: c45, target: pmhs.c4c5}
    - {type: curve_mse, response: c56, target: pmhs.c5c6}
    - {type: curve_mse, response: c67, target: pmhs.c6c7}
ratings:
  - {response: ht1_angle,  target: pmhs.head_rot_rel_t1}
  - {response: retraction, target: pmhs.head_cg_x_rel_t1}
  - {response: c45, target: pmhs.c4c5}
  - {response: c67, target: pmhs.c6c7}
strategy:
  type: srsm
  iterations: 8
  design: d_optimal
  surface: linear
  optimizer: hybrid_sa
