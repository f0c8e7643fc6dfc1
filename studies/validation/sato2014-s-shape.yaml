# Calibrating the active female model (APF + parallel damping + co-contraction per muscle group)
# on the 5.8 km/h sled case (Sato 2014 pulse, rigid seat, no head restraint) until it shows
# Sato 2014's female S-shape: at the peak retraction of the C0–C1 joint the head is flexed
# relative to the T1–C0–C1 line while that line is extended (headneck-simulator.md §7 check 8).
# Objective: the S-shape margin, min(head flexion relative to the link, link extension relative
# to T1) at that instant, maximised; constraints: the other literature-typical ranges of check 8.
# Bounds: head-neck-model-data.md §8.2 (KP, KD, TND, co-contraction) and the thesis' discussion
# of Paper E (PDE 5–10 × 0.004 kN·ms/mm²); activation time constants and Vmax stay at their
# defaults.  The result is the shipped preset `apf_pde` (src/neckopt/headneck/settings.py).  The
# Sato curves are not public, so this calibrates on a definition and ranges, not on data.
name: sato2014-s-shape
seed: 2014
parameters:
  KP:  {lower: 0.0,   upper: 20.0,  start: 2.0,   unit: 1/rad}
  KD:  {lower: 0.0,   upper: 2.0,   start: 0.2,   unit: s/rad}
  TND: {lower: 0.010, upper: 0.060, start: 0.025, unit: s}
  PDE: {lower: 2.0e4, upper: 4.0e4, start: 3.0e4, unit: Pa s}
  CCO_scm:                  {lower: 0.0, upper: 0.10, start: 0.02}
  CCO_deep_anterior:        {lower: 0.0, upper: 0.10, start: 0.02}
  CCO_scalenes:             {lower: 0.0, upper: 0.10, start: 0.02}
  CCO_infrahyoid:           {lower: 0.0, upper: 0.10, start: 0.02}
  CCO_splenius:             {lower: 0.0, upper: 0.10, start: 0.02}
  CCO_semispinalis_capitis: {lower: 0.0, upper: 0.10, start: 0.02}
  CCO_deep_posterior:       {lower: 0.0, upper: 0.10, start: 0.02}
  CCO_trapezius:            {lower: 0.0, upper: 0.10, start: 0.02}
  CCO_levator_scapulae:     {lower: 0.0, upper: 0.10, start: 0.02}
  CCO_suboccipitals:        {lower: 0.0, upper: 0.10, start: 0.02}
evaluator:
  type: headneck
  model: female50
  duration: 0.3
  pulse: {type: sled, delta_v: 1.61, peak: 42.0}
  controller: {type: apf, kp: "{KP}", kd: "{KD}", delay: "{TND}"}
  muscles:
    damping: "{PDE}"
    cocontraction:
      scm: "{CCO_scm}"
      deep_anterior: "{CCO_deep_anterior}"
      scalenes: "{CCO_scalenes}"
      infrahyoid: "{CCO_infrahyoid}"
      splenius: "{CCO_splenius}"
      semispinalis_capitis: "{CCO_semispinalis_capitis}"
      deep_posterior: "{CCO_deep_posterior}"
      trapezius: "{CCO_trapezius}"
      levator_scapulae: "{CCO_levator_scapulae}"
      suboccipitals: "{CCO_suboccipitals}"
  channels: [head_rot_rel_link]
responses:
  s_shape_margin: {scalar: s_shape_margin}
  head_rot_max:   {scalar: head_rot_max}
  retraction_max: {scalar: retraction_max}
  retraction_time: {scalar: retraction_time}
objective:
  terms:
    - {type: response, response: s_shape_margin, goal: max}
constraints:                                    # the rest of check 8
  - {response: head_rot_max, lower: 0.174533, upper: 0.785398}   # 10–45° of head extension rel. T1
  - {response: retraction_max, lower: 0.020, upper: 0.080}       # 20–80 mm head CG rel. T1
  - {response: retraction_time, lower: 0.080, upper: 0.160}      # peaking at 80–160 ms
strategy:
  type: direct
  sampler: cmaes
  batch: 32
  budget: 2048
execution: {jobs: 1}
