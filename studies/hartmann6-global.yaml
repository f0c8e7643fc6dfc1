# Hartmann-6 (known minimum -3.32237) with a global phase before the domain reduction (#21):
# fifteen iterations over the whole space, then four with the region shrinking, every
# iteration's 11 new points chosen by batch expected improvement on a Kriging model of the
# objective, and Kriging surfaces for the optimum each iteration verifies (the twelfth run of
# its round).  19 iterations = 20 rounds, 1 + 19 x 12 = 229 runs.
name: hartmann6-global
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
  iterations: 19
  global_iterations: 15
  infill: expected_improvement
  surface: kriging
  design: space_filling
  points: 11
benchmark:
  optimum: -3.32237
  truth: {x1: 0.20169, x2: 0.150011, x3: 0.476874, x4: 0.275332, x5: 0.311652, x6: 0.6573}   # the minimiser
