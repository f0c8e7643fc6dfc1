# A design study with your own Python function (model.py beside this file): the lightest
# cantilever section whose tip deflection stays under 5 mm.  The function gets a design's
# parameters as a dict and returns {"scalars": {...}, "histories": {name: (t, y)}}.  A python
# evaluator runs the study's code, as a Makefile does: run studies you trust.
# Check: neckopt check FILE (reads model.py, runs nothing); then: neckopt run FILE.
# Every key: docs/keywords.md.
name: python-starter
seed: 1                                    # every random choice derives from it
parameters:
  b: {lower: 0.01, upper: 0.05, unit: m}   # width
  h: {lower: 0.02, upper: 0.10, unit: m}   # height
evaluator:
  type: python
  function: "model:simulate"               # module:function; the study file's folder is searched first
responses:
  mass:       {scalar: mass, unit: kg}
  deflection: {scalar: deflection, unit: m}
objective:
  terms:
    - {type: response, response: mass, goal: min}
constraints:
  - {response: deflection, upper: 0.005}   # m
strategy: {type: srsm, iterations: 10, design: d_optimal, surface: quadratic, optimizer: hybrid_sa}
execution: {jobs: 1}
