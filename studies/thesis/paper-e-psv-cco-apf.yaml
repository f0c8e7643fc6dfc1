# Paper E, Table 4.3 configuration PSV+CCO+APF: calibrate CCO, KP, KD, TND of the female model in
# the 5.8 km/h sled case against the head (x, z, rotation) and C1-C7 rotation curves of
# data/paper_e_target.csv (made by make_target_e.py with the distributed APF + MLF controller,
# PDE and CCo: a configuration none of the ranked ones has).  paper_e_table.py runs
# the seven calibrations, evaluates the passive model, and writes Table 4.4 (CORA per curve).
name: thesis-paper-e-psv-cco-apf
seed: 5
parameters:
  CCO: {lower: 0.0, upper: 0.05, unit: fraction}        # co-contraction, fraction of full activation (Paper D: up to 4.94 %)
  KP:  {lower: 0.0,   upper: 10.0, unit: 1/rad}      # 1/rad
  KD:  {lower: 0.0,   upper: 1.0, unit: s/rad}       # s/rad
  TND: {lower: 0.010, upper: 0.060, unit: s}     # s
evaluator:
  type: headneck
  model: female50
  duration: 0.25
  pulse: {type: sled, delta_v: 1.61, peak: 42.0}
  controller: {type: apf, kp: "{KP}", kd: "{KD}", delay: "{TND}"}
  muscles: {damping: 0.0, cocontraction: "{CCO}"}
  channels: [head_cg_x_rel_t1, head_cg_z_rel_t1, head_rot_y, c1_rot_y, c2_rot_y, c3_rot_y, c4_rot_y, c5_rot_y, c6_rot_y, c7_rot_y]
responses:
  hcg_x: {history: head_cg_x_rel_t1}
  hcg_z: {history: head_cg_z_rel_t1}
  hcg_ry: {history: head_rot_y}
  c1_ry: {history: c1_rot_y}
  c2_ry: {history: c2_rot_y}
  c3_ry: {history: c3_rot_y}
  c4_ry: {history: c4_rot_y}
  c5_ry: {history: c5_rot_y}
  c6_ry: {history: c6_rot_y}
  c7_ry: {history: c7_rot_y}
targets:
  ref: {file: data/paper_e_target.csv, time: time}
objective:
  terms:
    - {type: curve_mse, response: hcg_x, target: ref.head_cg_x_rel_t1}
    - {type: curve_mse, response: hcg_z, target: ref.head_cg_z_rel_t1}
    - {type: curve_mse, response: hcg_ry, target: ref.head_rot_y}
    - {type: curve_mse, response: c1_ry, target: ref.c1_rot_y}
    - {type: curve_mse, response: c2_ry, target: ref.c2_rot_y}
    - {type: curve_mse, response: c3_ry, target: ref.c3_rot_y}
    - {type: curve_mse, response: c4_ry, target: ref.c4_rot_y}
    - {type: curve_mse, response: c5_ry, target: ref.c5_rot_y}
    - {type: curve_mse, response: c6_ry, target: ref.c6_rot_y}
    - {type: curve_mse, response: c7_ry, target: ref.c7_rot_y}
ratings:
  - {response: hcg_x, target: ref.head_cg_x_rel_t1}
  - {response: hcg_z, target: ref.head_cg_z_rel_t1}
  - {response: hcg_ry, target: ref.head_rot_y}
  - {response: c1_ry, target: ref.c1_rot_y}
  - {response: c2_ry, target: ref.c2_rot_y}
  - {response: c3_ry, target: ref.c3_rot_y}
  - {response: c4_ry, target: ref.c4_rot_y}
  - {response: c5_ry, target: ref.c5_rot_y}
  - {response: c6_ry, target: ref.c6_rot_y}
  - {response: c7_ry, target: ref.c7_rot_y}
strategy: {type: srsm, iterations: 10, design: d_optimal, surface: linear, optimizer: hybrid_sa}
