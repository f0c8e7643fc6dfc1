# Paper C, Opt.1: the APF controller's six parameters (KP, KD, TND, TNA_a, TNA_d, TNE) of the
# female model in the 5.8 km/h case, optimised on head kinematics only (head CG x relative to T1, head rotation), against the
# six-parameter twin target (studies/headneck/data/twin6_target.csv: KP 1, KD 0.08, TND 25 ms,
# TNA_a 10 ms, TNA_d 40 ms, TNE 25 ms + 2 % noise).  correlation.csv is the Fig. 4.4 counterpart.
name: thesis-paper-c-opt1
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
  pulse: {type: sled, delta_v: 1.61, peak: 42.0}       # Sato 2014's 5.8 km/h sled pulse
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
  twin: {file: ../headneck/data/twin6_target.csv, time: time}
objective:
  terms:
    - {type: curve_mse, response: retraction, target: twin.head_cg_x_rel_t1}
    - {type: curve_mse, response: head_rot,   target: twin.head_rot_rel_t1}
ratings:
  - {response: retraction, target: twin.head_cg_x_rel_t1}
  - {response: head_rot,   target: twin.head_rot_rel_t1}
  - {response: c2_rot,     target: twin.c2_rot_y}
  - {response: c4_rot,     target: twin.c4_rot_y}
  - {response: c6_rot,     target: twin.c6_rot_y}
strategy: {type: srsm, iterations: 10, design: d_optimal, surface: linear, optimizer: hybrid_sa}
benchmark:
  truth: {KP: 1.0, KD: 0.08, TND: 0.025, TNA_a: 0.010, TNA_d: 0.040, TNE: 0.025}
