# ZDT1 (Zitzler, Deb & Thiele 2000) in 4 variables: two objectives whose Pareto front is
# f2 = 1 - sqrt(f1); its hypervolume up to (1.1, 1.1) is 0.8767.  Strategy moo: RBF surfaces
# of both objectives, NSGA-II on them, each iteration one batch of space-filling points and
# points spread over the predicted front.  Results: pareto.csv, the hypervolume in iterations.csv.
name: zdt1-moo
seed: 1
parameters:
  x1: {lower: 0.0, upper: 1.0}
  x2: {lower: 0.0, upper: 1.0}
  x3: {lower: 0.0, upper: 1.0}
  x4: {lower: 0.0, upper: 1.0}
evaluator: {type: python, function: "neckopt.examples.moo:zdt1"}
responses: {f1: {scalar: f1}, f2: {scalar: f2}}
objectives:
  - {name: f1_obj, terms: [{type: response, response: f1}]}
  - {name: f2_obj, terms: [{type: response, response: f2}]}
strategy: {type: moo, iterations: 8, points: 10, surface: rbf, reference_point: [1.1, 1.1]}
