# Twin parameter identification: recover k, c, k3 of a base-excited cubic oscillator from
# displacement and acceleration histories generated with k = 1500, c = 20, k3 = 8e5
# (src/neckopt/examples/oscillator.py; target: studies/data/oscillator_target.csv).
# The same identification with 1 - CORA (CORAplus defaults) as the objective terms.
name: twin-oscillator-cora
seed: 7
parameters:
  k:  {lower: 500.0, upper: 3000.0, unit: 1/s²}     # 1/s²
  c:  {lower: 5.0,   upper: 50.0, unit: 1/s}       # 1/s
  k3: {lower: 0.0,   upper: 2.0e6, unit: 1/(m² s²)}      # 1/(m² s²)
evaluator:
  type: python
  function: "neckopt.examples.oscillator:simulate"
responses:
  disp:     {history: disp}
  acc:      {history: acc}
  disp_max: {scalar: disp_max}
  acc_peak: {from: acc, op: max}
targets:
  truth: {file: data/oscillator_target.csv, time: time}
objective:
  terms:
    - {type: cora, response: disp, target: truth.disp, weight: 1.0}
    - {type: cora, response: acc,  target: truth.acc,  weight: 1.0}
strategy:
  type: srsm
  iterations: 10
  design: d_optimal
  surface: linear
  optimizer: hybrid_sa
