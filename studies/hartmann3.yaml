# Hartmann-3 (known minimum -3.86278 at (0.114614, 0.555649, 0.852547)) through the python
# evaluator, solved by SRSM with quadratic surfaces.
name: hartmann3
seed: 1
parameters:
  x1: {lower: 0.0, upper: 1.0}
  x2: {lower: 0.0, upper: 1.0}
  x3: {lower: 0.0, upper: 1.0}
evaluator:
  type: python
  function: "neckopt.examples.analytic:hartmann3"
responses:
  f: {scalar: f}
objective:
  terms:
    - {type: response, response: f, goal: min}
strategy:
  type: srsm
  iterations: 10
  surface: quadratic
benchmark: {optimum: -3.86278}
