# Paper D (ii): the combined controller — APF and MLF both drive every muscle, the larger signal wins (min-max) — with APF gains KP, KD, delay TND
# and the MLF gain KP_MLF optimised on the head and cervical kinematics (head CG x relative to T1,
# head, C2, C4, C6 rotations) of the three-parameter twin target (../headneck/data/twin3_target.csv).
name: thesis-paper-d-combined
seed: 2
parameters:
  KP:  {lower: 0.0,   upper: 10.0, unit: 1/rad}     # 1/rad   (MLF: per unit of muscle strain)
  KD:  {lower: 0.0,   upper: 1.0, unit: s/rad}      # s/rad   (MLF: s per unit strain)
  TND: {lower: 0.010, upper: 0.060, unit: s}    # s
  KP_MLF: {lower: 0.0, upper: 20.0, unit: 1/strain}    # per unit muscle strain
constants: {pde: 30000.0}
evaluator:
  type: headneck
  model: female50
  duration: 0.25
  pulse: {type: sled, delta_v: 1.61, peak: 42.0}       # Sato 2014's 5.8 km/h sled pulse
  controller: {type: combined, kp: "{KP}", kd: "{KD}", delay: "{TND}", kp_mlf: "{KP_MLF}"}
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
    - {type: curve_mse, response: c2_rot,     target: twin.c2_rot_y}
    - {type: curve_mse, response: c4_rot,     target: twin.c4_rot_y}
    - {type: curve_mse, response: c6_rot,     target: twin.c6_rot_y}
    - {type: curve_mse, response: retraction, target: twin.head_cg_x_rel_t1}
    - {type: curve_mse, response: head_rot,   target: twin.head_rot_rel_t1}
ratings:
  - {response: retraction, target: twin.head_cg_x_rel_t1}
  - {response: head_rot,   target: twin.head_rot_rel_t1}
  - {response: c2_rot,     target: twin.c2_rot_y}
  - {response: c4_rot,     target: twin.c4_rot_y}
  - {response: c6_rot,     target: twin.c6_rot_y}
strategy: {type: srsm, iterations: 10, design: d_optimal, surface: linear, optimizer: hybrid_sa}
