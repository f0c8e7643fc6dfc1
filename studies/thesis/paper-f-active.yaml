# Paper F: the nine real-world rear-impact pulses of the thesis' Table 3.1 (Folksam recorder
# data: delta-v, mean and peak acceleration; data/table-3-1.csv) as matched sled pulses, with a head
# restraint 56.3 mm behind the head, on the active female model (APF KP 1 /rad, KD 0.08 s/rad, TND 25 ms, PDE 3e4 Pa s, CCo 2 %: the
# twin studies' truth, the reduced model's stand-in for the thesis' calibrated VIVA+).  A design of experiments
# (strategy doe, the user's points): no optimisation; the runs table gives NIC max in the first
# 100 ms and the head-restraint contact times per pulse.  paper_f.py runs this and the passive
# twin and compares passive vs active and injured vs uninjured with t-tests.
name: thesis-paper-f-active
seed: 9
parameters:
  DV:   {lower: 2.0,  upper: 6.0, unit: m/s}     # velocity change, m/s
  MEAN: {lower: 15.0, upper: 60.0, unit: m/s²}    # mean acceleration, m/s²
  PEAK: {lower: 35.0, upper: 130.0, unit: m/s²}   # peak acceleration, m/s²
evaluator:
  type: headneck
  model: female50
  duration: 0.3
  pulse: {type: sled, shape: matched, delta_v: "{DV}", mean: "{MEAN}", peak: "{PEAK}"}
  controller: {type: apf, kp: 1.0, kd: 0.08, delay: 0.025}
  muscles: {damping: 30000.0, cocontraction: 0.02}
  head_restraint: {distance: 0.0563}
  channels: [nic, head_rot_rel_t1, head_cg_x_rel_t1, hr_force]
responses:
  nic: {history: nic}                            # m²/s²
  nic_100: {from: nic, op: max, t_max: 0.1}      # m²/s², first 100 ms (the thesis' NIC max)
  nic_max: {scalar: nic_max}                   # m²/s², up to the end of head-restraint contact
  head_rot_max: {scalar: head_rot_max}         # rad, extension relative to T1
  retraction_max: {scalar: retraction_max}     # m
  hr_contact_start: {scalar: hr_contact_start} # s
  hr_contact_end: {scalar: hr_contact_end}     # s
objective:
  terms:
    - {type: response, response: nic_100, goal: min}
strategy: {type: doe, design: user, points_file: data/table-3-1.csv, surface: linear}
