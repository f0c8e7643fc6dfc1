# Paper B: the MLF controller — muscle-length feedback on each element's strain (the CCR) — with its gains KP, KD and delay
# TND optimised against the same reference: the head kinematics (head CG x relative to T1, head
# rotation) of the 5.8 km/h three-parameter twin target (studies/headneck/data/twin3_target.csv,
# made with the APF controller at KP 1, KD 0.08, TND 25 ms + 2 % noise).  Compare the two with
#   neckopt rate results/thesis-paper-b-apf results/thesis-paper-b-mlf
name: thesis-paper-b-mlf
seed: 2
parameters:
  KP:  {lower: 0.0,   upper: 10.0, unit: 1/rad}     # 1/rad   (MLF: per unit of muscle strain)
  KD:  {lower: 0.0,   upper: 1.0, unit: s/rad}      # s/rad   (MLF: s per unit strain)
  TND: {lower: 0.010, upper: 0.060, unit: s}    # s
constants: {pde: 30000.0}
evaluator:
  type: headneck
  model: female50
  duration: 0.25
  pulse: {type: sled, delta_v: 1.61, peak: 42.0}       # Sato 2014's 5.8 km/h sled pulse
  controller: {type: mlf, kp_mlf: "{KP}", kd_mlf: "{KD}", delay: "{TND}"}
  activation: {}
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
  twin: {file: ../headneck/data/twin3_target.csv, time: time}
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
