# (c) The six-parameter version of twin-apf-3.yaml (the thesis' Paper C): KP, KD, TND and the
# activation time constants TNA_a, TNA_d, TNE, against curves made with KP = 1, KD = 0.08,
# TND = 0.025, TNA_a = 0.010, TNA_d = 0.040, TNE = 0.025 plus 2 % noise (make_target.py).  Its
# correlation matrix (correlation.csv: parameters vs responses and objective terms) is the
# counterpart of the thesis' Fig. 4.4.  The bounds are wide because the thesis' Table 4.1 units do not
# settle whether its gains are fractions or percentages (headneck-simulator.md §4).
name: headneck-twin-apf-6
seed: 6
parameters:
  KP:  {lower: 0.0,   upper: 10.0, unit: 1/rad}     # 1/rad
  KD:  {lower: 0.0,   upper: 1.0, unit: s/rad}      # s/rad
  TND: {lower: 0.010, upper: 0.060, unit: s}    # s
  TNA_a: {lower: 0.005, upper: 0.020, unit: s}  # s
  TNA_d: {lower: 0.020, upper: 0.060, unit: s}  # s
  TNE:   {lower: 0.010, upper: 0.040, unit: s}  # s
constants: {pde: 30000.0}
evaluator:
  type: headneck
  model: female50
  duration: 0.25
  pulse: {type: sled, delta_v: 1.61, peak: 42.0}
  controller: {type: apf, kp: "{KP}", kd: "{KD}", delay: "{TND}"}
  activation: {tna_a: "{TNA_a}", tna_d: "{TNA_d}", tne: "{TNE}"}
  muscles: {damping: "{pde}", cocontraction: 0.02}
  channels: [head_cg_x_rel_t1, head_rot_rel_t1, c2_rot_y, c4_rot_y, c6_rot_y, head_cg_ax, t1_ax]
responses:
  retraction: {history: head_cg_x_rel_t1}
  head_rot:   {history: head_rot_rel_t1}
  c2_rot:     {history: c2_rot_y}
  c4_rot:     {history: c4_rot_y}
  c6_rot:     {history: c6_rot_y}
  head_ax:    {history: head_cg_ax}
  nic_max:    {scalar: nic_max}
targets:
  twin: {file: data/twin6_target.csv, time: time}
objective:
  terms:
    - {type: curve_mse, response: retraction, target: twin.head_cg_x_rel_t1}
    - {type: curve_mse, response: head_rot,   target: twin.head_rot_rel_t1}
    - {type: curve_mse, response: c2_rot,     target: twin.c2_rot_y}
    - {type: curve_mse, response: c4_rot,     target: twin.c4_rot_y}
    - {type: curve_mse, response: c6_rot,     target: twin.c6_rot_y}
    - {type: curve_mse, response: head_ax,    target: twin.head_cg_ax}
ratings:
  - {response: retraction, target: twin.head_cg_x_rel_t1}
  - {response: head_rot,   target: twin.head_rot_rel_t1}
strategy:
  type: srsm
  iterations: 10
  design: d_optimal
  surface: linear
  optimizer: hybrid_sa
  global_iterations: 2           # the model has a second basin (BENCHMARKS.md, the end-game section)
  end_game: {iterations: 10}     # continue while the fit improves or is ill-conditioned (BENCHMARKS.md)
benchmark:
  truth: {KP: 1.0, KD: 0.08, TND: 0.025, TNA_a: 0.010, TNA_d: 0.040, TNE: 0.025}    # make_target.py
