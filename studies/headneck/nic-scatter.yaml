# How the NIC of the female model at 5.8 km/h (delta-v 1.61 m/s, peak 42 m/s², the thesis' sled
# case) scatters when muscle strength, co-contraction and the pulse's peak scatter, passive and
# active (APF KP 1 /rad, KD 0.08 s/rad, TND 25 ms, PDE 3e4 Pa s: the twin studies' truth), and
# the probability that NIC exceeds 15 m²/s² (Boström et al. 1996's proposed limit; the model
# stays far below it at this speed, so FORM finds no design point there) and, passive, 10 m²/s².
# The scatter is an estimate (E), not measured: PIS lognormal with a 20 % coefficient of
# variation around VIVA+'s 0.5 MPa; co-contraction 2 ± 1 % (truncated to 0–6 %); the peak 10 %.
# A quadratic metamodel per case from a D-optimal design over the box that holds all but 0.1 %
# of each distribution, then 10⁵ samples, FORM and importance sampling on it.
name: headneck-nic-scatter
seed: 24
parameters:
  pis:  {noise: true, unit: Pa, distribution: {type: lognormal, mean: 5.0e+5, std: 1.0e+5}}
  cco:  {noise: true, unit: "-", distribution: {type: truncated_normal, mu: 0.02, sigma: 0.01, lower: 0.0, upper: 0.06}}
  peak: {noise: true, unit: m/s², distribution: {type: normal, mean: 42.0, std: 4.2}}
evaluator:
  type: headneck
  model: female50
  duration: 0.2
  pulse: {type: sled, delta_v: 1.61, peak: "{peak}"}
  controller: {type: apf, kp: 1.0, kd: 0.08, delay: 0.025}
  muscles: {damping: 30000.0, cocontraction: "{cco}", pis: "{pis}"}
  channels: [nic]
responses:
  nic: {history: nic}                                            # m²/s²
  nic_max: {from: nic, op: max, t_max: 0.1, unit: m²/s²}         # the first 100 ms, as the thesis reports it
cases:
  passive: {description: "passive: no controller, no damping, no co-contraction",
            evaluator: {controller: {kp: 0.0, kd: 0.0}, muscles: {damping: 0.0, cocontraction: 0.0}}}
  active: {description: "active: APF, PDE and co-contraction"}
objective:
  terms:
    - {type: response, response: active.nic_max}
constraints:
  - {response: passive.nic_max, upper: 15.0, name: passive_nic}
  - {response: active.nic_max, upper: 15.0, name: active_nic}
  - {response: passive.nic_max, upper: 10.0, name: passive_nic_10}
strategy: {type: monte_carlo, mode: metamodel, surface: quadratic, samples: 100000}
