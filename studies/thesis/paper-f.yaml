# Paper F in one study: the nine real-world rear-impact pulses of the thesis' Table 3.1 (Folksam
# recorder data: delta-v, mean and peak acceleration; data/table-3-1.csv) as nine load cases, on the
# female model with a head restraint 56.3 mm behind the head, passive (active = 0) and active
# (active = 1: APF KP 1 /rad, KD 0.08 s/rad, TND 25 ms, PDE 3e4 Pa s, CCo 2 %, the twin studies'
# truth) — one discrete parameter whose dependent variables switch the controller, the parallel
# damping and the co-contraction.  A design of experiments over the two models; the composites
# give the injured (3) and uninjured (6) groups' mean NIC.  paper_f.py runs it and the t-tests.
name: thesis-paper-f
seed: 9
parameters:
  active: {values: [0.0, 1.0]}
dependent:
  kp: "1.0 * active"             # 1/rad
  kd: "0.08 * active"            # s/rad
  pde: "30000.0 * active"        # Pa s
  cco: "0.02 * active"
evaluator:
  type: headneck
  model: female50
  duration: 0.3
  pulse: {type: sled, shape: matched, delta_v: 2.9444, mean: 47.088, peak: 84.366}
  controller: {type: apf, kp: "{kp}", kd: "{kd}", delay: 0.025}
  muscles: {damping: "{pde}", cocontraction: "{cco}"}
  head_restraint: {distance: 0.0563}
  channels: [nic, head_rot_rel_t1, head_cg_x_rel_t1, hr_force, head_cg_ax, head_rot_y, t1_rot_y,
             c1_rot_rel_t1, c2_rot_rel_t1, c3_rot_rel_t1, c4_rot_rel_t1, c5_rot_rel_t1, c6_rot_rel_t1, c7_rot_rel_t1]
responses:
  nic: {history: nic}                            # m²/s²
  nic_100: {from: nic, op: max, t_max: 0.1}      # m²/s², first 100 ms (the thesis' NIC max)
  head_rot_max: {scalar: head_rot_max}         # rad, extension relative to T1
  retraction_max: {scalar: retraction_max}     # m
  hr_contact_start: {scalar: hr_contact_start} # s
  hr_contact_end: {scalar: hr_contact_end}     # s
  hr_first_contact_end: {scalar: hr_first_contact_end}   # s, before any contact in the rebound
  head_ax: {history: head_cg_ax}                # m/s², head CG x-acceleration
  head_rot: {history: head_rot_y}               # rad
  t1_rot: {history: t1_rot_y}                   # rad
  head_ax_max: {from: head_ax, op: max}         # the peaks section 4.5 of the thesis reports
  head_rot_y_max: {from: head_rot, op: max}
  t1_rot_max: {from: t1_rot, op: max}
  c1_t1: {history: c1_rot_rel_t1}              # rad, C1 relative to T1 (Fig. 4.14)
  c1_t1_max: {from: c1_t1, op: max}
  c2_t1: {history: c2_rot_rel_t1}              # rad, C2 relative to T1 (Fig. 4.14)
  c2_t1_max: {from: c2_t1, op: max}
  c3_t1: {history: c3_rot_rel_t1}              # rad, C3 relative to T1 (Fig. 4.14)
  c3_t1_max: {from: c3_t1, op: max}
  c4_t1: {history: c4_rot_rel_t1}              # rad, C4 relative to T1 (Fig. 4.14)
  c4_t1_max: {from: c4_t1, op: max}
  c5_t1: {history: c5_rot_rel_t1}              # rad, C5 relative to T1 (Fig. 4.14)
  c5_t1_max: {from: c5_t1, op: max}
  c6_t1: {history: c6_rot_rel_t1}              # rad, C6 relative to T1 (Fig. 4.14)
  c6_t1_max: {from: c6_t1, op: max}
  c7_t1: {history: c7_rot_rel_t1}              # rad, C7 relative to T1 (Fig. 4.14)
  c7_t1_max: {from: c7_t1, op: max}
cases:
  injured_1: {description: "Injured-1 (10.6 km/h, injured)", evaluator: {pulse: {delta_v: 2.9444, mean: 47.088, peak: 84.366}}}
  injured_2: {description: "Injured-2 (10.7 km/h, injured)", evaluator: {pulse: {delta_v: 2.9722, mean: 30.411, peak: 48.069}}}
  injured_3: {description: "Injured-3 (15.9 km/h, injured)", evaluator: {pulse: {delta_v: 4.4167, mean: 47.088, peak: 113.796}}}
  uninjured_1: {description: "Uninjured-1 (9.0 km/h, uninjured)", evaluator: {pulse: {delta_v: 2.5, mean: 19.62, peak: 48.069}}}
  uninjured_2: {description: "Uninjured-2 (9.4 km/h, uninjured)", evaluator: {pulse: {delta_v: 2.6111, mean: 22.563, peak: 42.183}}}
  uninjured_3: {description: "Uninjured-3 (11.2 km/h, uninjured)", evaluator: {pulse: {delta_v: 3.1111, mean: 23.544, peak: 54.936}}}
  uninjured_4: {description: "Uninjured-4 (11.5 km/h, uninjured)", evaluator: {pulse: {delta_v: 3.1944, mean: 47.088, peak: 107.91}}}
  uninjured_5: {description: "Uninjured-5 (14.4 km/h, uninjured)", evaluator: {pulse: {delta_v: 4.0, mean: 51.993, peak: 124.587}}}
  uninjured_6: {description: "Uninjured-6 (20.4 km/h, uninjured)", evaluator: {pulse: {delta_v: 5.6667, mean: 45.126, peak: 108.891}}}
composites:
  nic_injured: "(injured_1.nic_100 + injured_2.nic_100 + injured_3.nic_100) / 3"
  nic_uninjured: "(uninjured_1.nic_100 + uninjured_2.nic_100 + uninjured_3.nic_100 + uninjured_4.nic_100 + uninjured_5.nic_100 + uninjured_6.nic_100) / 6"
  nic_gap: "nic_injured - nic_uninjured"
objective:
  terms:
    - {type: response, response: nic_injured, goal: min}
strategy: {type: doe, design: full_factorial, full_factorial: {levels: 2}, surface: linear}
