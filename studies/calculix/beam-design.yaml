# Constrained design on a real CalculiX model: the lightest cantilever cross-section (height h,
# width b) whose static tip deflection under 100 N stays within 0.5 mm.  A pre-processor writes
# the deck for each (h, b) and prints the mass; ccx solves; the deflection is read from the .dat.
name: calculix-beam-design
seed: 5
parameters:
  h: {lower: 5.0, upper: 20.0}    # mm
  b: {lower: 5.0, upper: 20.0}    # mm
evaluator:
  type: command
  copy: [cantilever.py]
  pre:
    - [python3, cantilever.py, static, "<<h:.10g>>", "<<b:.10g>>"]
  command: [ccx, -i, beam_static]
  success: {preset: calculix, files: [beam_static.dat]}
  extract:
    mass: {reader: stdout_float, file: pre1.stdout.txt}
    tip_uy: {reader: calculix_dat, file: beam_static.dat, set: TIPNODE, quantity: displacements, component: 2,
             value: absmax}
  bounds: {tip_uy: [0.0, 1000.0]}
responses:
  mass: {scalar: mass}
  deflection: {scalar: tip_uy}
objective:
  terms:
    - {type: response, response: mass, goal: min}
constraints:
  - {response: deflection, upper: 0.5}
strategy: {type: srsm, iterations: 10, surface: quadratic}
execution: {jobs: 2, timeout: 60}
