# Calibrating the reflex controller of the built-in head-neck simulator (a planar T1 - C7 ... C1 -
# head chain with 51 Hill-type muscles; docs/headneck.md) on curves: the APF controller's gains KP,
# KD and delay TND of the female model in a 5.8 km/h rear impact.  target.csv holds the shipped
# twin's curves (studies/headneck/make_target.py: KP 1 /rad, KD 0.08 s/rad, TND 25 ms, 2 % noise);
# replace it by your curves (a time column in s, one column per channel, SI units: rotations in
# rad, positive in extension).  `neckopt channels headneck` lists every channel with its unit.
# Check: neckopt check FILE; then: neckopt run FILE.  Every key: docs/keywords.md.
name: headneck-starter
seed: 1                                    # every random choice derives from it
parameters:
  KP:  {lower: 0.0,   upper: 10.0, unit: 1/rad}
  KD:  {lower: 0.0,   upper: 1.0,  unit: s/rad}
  TND: {lower: 0.010, upper: 0.060, unit: s}
evaluator:
  type: headneck
  model: female50                          # or male50
  duration: 0.25                           # s
  pulse: {type: sled, delta_v: 1.61, peak: 42.0}      # m/s, m/s² (Sato 2014's 5.8 km/h pulse)
  controller: {type: apf, kp: "{KP}", kd: "{KD}", delay: "{TND}"}   # "{NAME}": a parameter's value
  muscles: {damping: 30000.0, cocontraction: 0.02}    # Pa s, fraction of the maximum activation
  channels: [head_cg_x_rel_t1, head_rot_rel_t1]       # the histories kept (default: all)
responses:
  retraction: {history: head_cg_x_rel_t1, unit: m}
  head_rot:   {history: head_rot_rel_t1, unit: rad}
  nic_max:    {scalar: nic_max, unit: m²/s²}
targets:
  test: {file: target.csv, time: time}
objective:
  terms:                                   # LS-OPT's curve MSE, computed from predicted curves
    - {type: curve_mse, response: retraction, target: test.head_cg_x_rel_t1}
    - {type: curve_mse, response: head_rot,   target: test.head_rot_rel_t1}
strategy:
  type: srsm
  iterations: 10
  end_game: {iterations: 10}               # go on while the fit improves or is ill-conditioned
benchmark:
  truth: {KP: 1.0, KD: 0.08, TND: 0.025}   # what target.csv was made with (a twin study)
