# The study of lsdyna-like.yaml on a Slurm cluster: each iteration's runs go out as one job array
# (submitit), at most `licences` at once, each job asking Slurm for a solver licence token; the
# driver (`neckopt run`) stays where it was started and submits them (docs/slurm.md: where to run
# it, studies/command/driver.sbatch).  The output folder must be on a file system the compute
# nodes share; the solver is found there too (fake_dyna.py beside this file; for LS-DYNA the
# program on the nodes' PATH).  Without Slurm (no sbatch) submitit runs the same jobs on this
# machine.  `neckopt run FILE --dry-run` prints the first design and the job script, submitting
# nothing.  The designs and results are those of lsdyna-like.yaml: the backend changes no number.
name: lsdyna-like-slurm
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
execution:
  backend: slurm
  licences: 4                              # at most 4 runs at once: the array's throttle (%4)
  timeout: 3600                            # s per run; a run past it is killed and counted as timed out
  retries: 1                               # a failed or timed-out run (a lost node) is run once more
  slurm:
    partition: batch                       # your site's names from here on
    time_min: 60                           # wall time of each run's job, minutes
    mem_gb: 2
    cpus_per_task: 1                       # LS-DYNA: ncpu=N in the command and N here
    extra: {licenses: "dyna:1"}            # #SBATCH --licenses: a run starts only with a token free
benchmark:
  truth: {kspr: 20000.0, cdamp: 60.0}      # what target.csv was made with (a twin study)
