# Installation tolerances on the seed case (the Table 1 pantograph on the s50-1 line): what a few
# millimetres of dropper-length error and a realistic contact-wire waviness do to sigma, Fm +/- 3 sigma,
# the uplift and the EN 50119 verdict at 305 and 350 km/h. Every sample is a different line, drawn from
# its own seed (recorded in runs.csv and samples.csv as line_seed):
# - dropper lengths: installed minus design length, normal with sd 5 mm (EN 50119's installation
#   tolerance on dropper lengths is in this order; a stated assumption, not a quoted figure);
# - waviness: 1.5 mm rms over wavelengths of 1 - 10 m (short-wave unevenness of a contact wire in
#   service; a stated assumption: the rms of measured height records of the contact wire between
#   droppers is of the order of a millimetre or two).
# How each enters the model: dropper errors change each dropper's unstretched length (the static state
# moves); the waviness's long waves (above two dropper intervals) are held by the droppers' lengths,
# the rest is an offset of the wire's running surface in the contact gap. Neither changes a matrix: the
# lines share the factorisation in a batch.
name: tolerances
base_config: ../configs/s50-1-305.yaml
seed: 20261215
factors:
  - {name: M1, path: "pantograph.masses_kg[0]", percent: 10}
responses:
  - {name: sigma, statistic: std_contact_force_N, speeds_km_h: [305, 350], aggregate: each}
  - {name: Fmax3s, statistic: stat_max_contact_force_N, speeds_km_h: [305, 350], aggregate: each}
  - {name: Fmin3s, statistic: stat_min_contact_force_N, speeds_km_h: [305, 350], aggregate: each}
  - {name: uplift, statistic: max_support_uplift_mm, speeds_km_h: [305, 350], aggregate: each}
steps:
  - type: uncertainty
    name: lines
    design: {original: true}
    line:
      dropper_length_sd_mm: 5.0
      waviness: {rms_mm: 1.5, wavelength_min_m: 1.0, wavelength_max_m: 10.0}
    samples: 300
    method: monte-carlo
    responses: [sigma, Fmax3s, Fmin3s, uplift]
smoke:
  set:
    catenary.n_spans: 6
    run.window_spans: [4, 4]
    run.start_position_m: 50.0
    run.element_length_m: 1.0
    run.time_step_s: 0.002
  steps:
    lines: {samples: 8}
