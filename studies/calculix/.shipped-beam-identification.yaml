name: calculix-beam-identification
seed: 3
parameters:
  E:
    lower: 150000.0
    upper: 250000.0
    unit: MPa
  alpha:
    lower: 0.0
    upper: 2000.0
    unit: 1/s
evaluator:
  type: command
  files:
  - beam_dynamic.inp
  command:
  - ccx
  - -i
  - beam_dynamic
  success:
    preset: calculix
    files:
    - beam_dynamic.dat
  extract:
    tip_uy:
      reader: calculix_dat
      file: beam_dynamic.dat
      set: TIPNODE
      quantity: displacements
      component: 2
  bounds:
    tip_uy:
    - -100.0
    - 100.0
responses:
  tip_uy:
    history: tip_uy
  tip_min:
    from: tip_uy
    op: min
targets:
  truth:
    file: /work/main/studies/calculix/target.csv
    time: time
objective:
  terms:
  - type: curve_mse
    response: tip_uy
    target: truth.tip_uy
strategy:
  type: srsm
  iterations: 10
  surface: linear
execution:
  jobs: 2
  timeout: 120
benchmark:
  truth:
    E: 200000.0
    alpha: 800.0
analysis:
  report: false
