# The two-bar truss (LS-OPT manual example; Haftka & Gürdal) with the cross-section taken from a
# catalogue of sizes (a discrete variable) and the height an integer number of 0.1 m steps: the
# lightest truss whose two member stresses stay at or under 1 (their largest as one composite).
# SRSM with quadratic surfaces; the metamodel's discrete optimum is searched over every catalogue
# combination in the region.  tests/test_discrete.py checks it against brute force.
name: truss-discrete
seed: 1
parameters:
  x1: {values: [0.5, 0.8, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0], start: 2.0}    # cross-section (catalogue)
  steps: {lower: 1, upper: 16, type: integer, start: 10}                    # height in steps of 0.1 m
dependent:
  x2: "0.1 * steps"
evaluator: {type: python, function: "neckopt.examples.analytic:two_bar_truss"}
responses:
  weight: {scalar: weight}
  stress1: {scalar: stress1}
  stress2: {scalar: stress2}
composites:
  stress: "max(stress1, stress2)"
objective:
  terms:
    - {type: response, response: weight}
constraints:
  - {response: stress, upper: 1.0}
strategy: {type: srsm, iterations: 8, surface: quadratic}
