# Beyond the paper, on the seed case (the Table 1 pantograph on the s50-1 line at 305 km/h):
# - screening as in the paper (Plackett-Burman, six factors at +/- 10 %), for comparison;
# - Morris over the same six factors at +/- 20 % (main effects and interactions over a wider space);
# - Sobol' indices over the paper's five CCD factors at +/- 10 % (N = 512 base points, first order and
#   total: 512 x 7 = 3,584 FE runs, about 7 minutes on 2 cores with the batched engine);
# - NSGA-II minimising sigma at 305 and at 380 km/h together, subject to EN 50119 at both speeds
#   (Fm + 3 sigma <= 350 N, Fm - 3 sigma >= 0), over the five CCD factors at +/- 20 % (at +/- 10 %
#   no design meets EN 50119 at 380 km/h on this line);
# - the uncertainty of the paper's Table 7 optimum under 3 % (1 sd) production scatter of its five
#   parameters: the spread of sigma and the probability of failing EN 50119.
# In full: about 14 minutes on 2 cores. `panto study design-space --smoke`: the whole chain on a
# short line, a coarse mesh and tiny samples, in about a minute.
name: design-space
base_config: ../configs/s50-1-305.yaml
seed: 20131015
factors:
  - {name: M1, path: "pantograph.masses_kg[0]", percent: 10}
  - {name: M2, path: "pantograph.masses_kg[1]", percent: 10}
  - {name: M3, path: "pantograph.masses_kg[2]", percent: 10}
  - {name: K1, path: "pantograph.stiffnesses_N_m[0]", percent: 10}
  - {name: K2, path: "pantograph.stiffnesses_N_m[1]", percent: 10}
  - {name: C3, path: "pantograph.dampings_Ns_m[2]", percent: 10}
  # the same parameters over +/- 20 %
  - {name: M1w, path: "pantograph.masses_kg[0]", percent: 20}
  - {name: M2w, path: "pantograph.masses_kg[1]", percent: 20}
  - {name: M3w, path: "pantograph.masses_kg[2]", percent: 20}
  - {name: K1w, path: "pantograph.stiffnesses_N_m[0]", percent: 20}
  - {name: K2w, path: "pantograph.stiffnesses_N_m[1]", percent: 20}
  - {name: C3w, path: "pantograph.dampings_Ns_m[2]", percent: 20}
responses:
  - {name: sigma, statistic: std_contact_force_N, speed_km_h: 305}
  - {name: sigma380, statistic: std_contact_force_N, speed_km_h: 380}
  - {name: Fmax3s, statistic: stat_max_contact_force_N, speeds_km_h: [305, 380], aggregate: max}
  - {name: Fmin3s, statistic: stat_min_contact_force_N, speeds_km_h: [305, 380], aggregate: min}
  - {name: loss380, statistic: loss_of_contact_percent, speed_km_h: 380}
steps:
  - {type: plackett-burman, name: screening, factors: [M1, M2, M3, K1, K2, C3], runs: 12, responses: [sigma]}
  - {type: morris, name: morris, factors: [M1w, M2w, M3w, K1w, K2w, C3w], responses: [sigma],
     trajectories: 20, levels: 4}
  - {type: sobol, name: sobol, factors: [M1, M2, M3, K1, C3], responses: [sigma], n: 512}
  - type: nsga2
    name: front
    factors: [M1w, M2w, M3w, K1w, C3w]
    objectives: [{response: sigma}, {response: sigma380}]
    constraints: [{response: Fmax3s, max: 350.0}, {response: Fmin3s, min: 0.0}]
    population: 40
    generations: 25
  - type: uncertainty
    name: table7
    design: {set: {M1: 5.4, M2: 10.8, M3: 9.0, K1: 13574.0, C3: 71.4}}
    tolerances:
      - {factor: M1, normal: {sd_percent: 3.0}}
      - {factor: M2, normal: {sd_percent: 3.0}}
      - {factor: M3, normal: {sd_percent: 3.0}}
      - {factor: K1, normal: {sd_percent: 3.0}}
      - {factor: C3, normal: {sd_percent: 3.0}}
    samples: 200
    method: latin-hypercube
    responses: [sigma, sigma380, Fmax3s, Fmin3s, loss380]
smoke:
  set:
    catenary.n_spans: 6
    run.window_spans: [4, 4]
    run.start_position_m: 50.0
    run.element_length_m: 1.0
    run.time_step_s: 0.002
  steps:
    screening: {}
    morris: {trajectories: 2}
    sobol: {n: 4}
    front: {population: 8, generations: 2}
    table7: {samples: 8}
