# A calibration through an external solver, LS-OPT's way: neckopt copies the deck main.k into
# each run's folder with its *PARAMETER values rewritten, runs the solver there, reads nodout and
# fits the curves to the target.  The solver here is fake_dyna.py, a stand-in that reads the
# same deck and writes an LS-DYNA-style nodout, so the study runs anywhere; for LS-DYNA write
#   command: [ls-dyna, i=main.k, ncpu=1, memory=200m]
# (the program as your site names it).  target.csv holds the stand-in's curves at kspr = 20000
# N/m and cdamp = 60 N s/m; replace it by your measured curves (a time column and one per curve).
# Check: neckopt check FILE; one run at the start point: neckopt check --trial FILE;
# then: neckopt run FILE.  Every key: docs/keywords.md.
name: lsdyna-like
seed: 1                                    # every random choice derives from it
parameters:                                # the *PARAMETER names of the deck (case-insensitive)
  kspr:  {lower: 5000.0, upper: 50000.0, unit: N/m}
  cdamp: {lower: 10.0, upper: 200.0, unit: N s/m}
evaluator:
  type: command
  files: [main.k]                          # templates: *PARAMETER cards rewritten, <<NAME>> tags filled
  command: [fake_dyna.py, i=main.k]        # an argument list, run in runs/<run>/, never through a shell
  success: {preset: lsdyna}                # needs "N o r m a l    t e r m i n a t i o n" in stdout
  extract:                                 # read from the run folder after the solver ends
    disp: {reader: lsdyna_nodout, file: nodout, node: 1, component: x_disp}
    acc:  {reader: lsdyna_nodout, file: nodout, node: 1, component: x_accl}
  bounds: {disp: [-1.0, 1.0]}              # m: a value outside fails the run (a blown-up model)
  timeout: 600                             # s: a run that hangs is killed and counted as timed out
responses:
  disp: {history: disp, unit: m}
  acc:  {history: acc, unit: m/s²}
  acc_peak: {from: acc, op: max, unit: m/s²}
targets:
  test: {file: target.csv, time: time}     # columns: time, disp, acc
objective:
  terms:                                   # LS-OPT's curve MSE, computed from predicted curves
    - {type: curve_mse, response: disp, target: test.disp}
    - {type: curve_mse, response: acc,  target: test.acc}
strategy: {type: srsm, iterations: 10, design: d_optimal, surface: linear, optimizer: hybrid_sa}
execution: {jobs: 2}                       # runs at once; licences: N caps the solver licences in use
benchmark:
  truth: {kspr: 20000.0, cdamp: 60.0}      # what target.csv was made with (a twin study)
