# Hartmann-6 (known minimum -3.32237 at (0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573))
# through the python evaluator, solved by SRSM with quadratic surfaces (the neck-size
# dimensionality of lsopt-methods.md §7.2).
name: hartmann6
seed: 1
parameters:
  x1: {lower: 0.0, upper: 1.0}
  x2: {lower: 0.0, upper: 1.0}
  x3: {lower: 0.0, upper: 1.0}
  x4: {lower: 0.0, upper: 1.0}
  x5: {lower: 0.0, upper: 1.0}
  x6: {lower: 0.0, upper: 1.0}
evaluator:
  type: python
  function: "neckopt.examples.analytic:hartmann6"
responses:
  f: {scalar: f}
objective:
  terms:
    - {type: response, response: f, goal: min}
strategy:
  type: srsm
  iterations: 10
  surface: quadratic
benchmark:
  optimum: -3.32237
  truth: {x1: 0.20169, x2: 0.150011, x3: 0.476874, x4: 0.275332, x5: 0.311652, x6: 0.6573}   # the minimiser
