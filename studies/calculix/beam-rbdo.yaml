# Reliability-based design on a real CalculiX model: the lightest cantilever cross-section (height
# h, width b) whose static tip deflection exceeds 0.5 mm with probability at most 1e-3 when Young's
# modulus and the tip load scatter (noise variables; the scatter is an example, E: 5 % and 10 %
# coefficients of variation).  The surfaces are fitted over h, b, E and the load; each iteration
# SORA keeps the constraint at the deflection's 99.9 % point on them; at the end the design is
# checked through CalculiX by importance sampling around the final metamodel's FORM point.
# The load bends the beam across b (mesh y), so the answer has h at its lower bound and b the
# depth: nominal loads need b = 9.1 mm (Euler-Bernoulli), the scatter about 11 % more.
name: calculix-beam-rbdo
seed: 5
parameters:
  h: {lower: 5.0, upper: 20.0, unit: mm}
  b: {lower: 5.0, upper: 20.0, unit: mm}
  E: {noise: true, unit: MPa, distribution: {type: normal, mean: 210000.0, std: 10500.0}}
  load: {noise: true, unit: N, distribution: {type: normal, mean: 100.0, std: 10.0}}
evaluator:
  type: command
  copy: [cantilever.py]
  pre:
    - [python3, cantilever.py, static, "<<h:.10g>>", "<<b:.10g>>", "<<E:.10g>>", "<<load:.10g>>"]
  command: [ccx, -i, beam_static]
  success: {preset: calculix, files: [beam_static.dat]}
  extract:
    mass: {reader: stdout_float, file: pre1.stdout.txt}
    tip_uy: {reader: calculix_dat, file: beam_static.dat, set: TIPNODE, quantity: displacements, component: 2,
             value: absmax}
  bounds: {tip_uy: [0.0, 1000.0]}
responses:
  mass: {scalar: mass, unit: kg}
  deflection: {scalar: tip_uy, unit: mm}
objective:
  terms:
    - {type: response, response: mass, goal: min}
constraints:
  - {response: deflection, upper: 0.5, probability: 0.001}
strategy: {type: srsm, iterations: 10, surface: quadratic, reliability_samples: 100}
execution: {jobs: 2, timeout: 60}
