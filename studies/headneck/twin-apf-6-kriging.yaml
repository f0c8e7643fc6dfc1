# twin-apf-6.yaml with LS-OPT's recipe for nonlinear responses: Kriging surfaces and the
# sequential strategy (11 space-filling points per iteration over the whole space, no domain
# reduction): 1 + 10 x (11 + 1) = 121 runs, the linear SRSM study's 10 iterations without its
# global phase and end-game. BENCHMARKS.md compares the two at the SRSM study's budget
# (benchmarks/kriging_vs_srsm.py gives both 261 runs).
name: headneck-twin-apf-6-kriging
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
  type: sequential
  iterations: 10
  points: 11
  surface: kriging
  kriging: {kernel: gaussian, trend: constant, nugget: fitted}   # the defaults, written out
  optimizer: hybrid_sa
benchmark:
  truth: {KP: 1.0, KD: 0.08, TND: 0.025, TNA_a: 0.010, TNA_d: 0.040, TNE: 0.025}    # make_target.py
