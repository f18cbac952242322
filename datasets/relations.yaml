# sceneman relation models: cylindrical distributions fitted by `sceneman fit`
schema_version: 1
kind: sceneman.relations
provenance:
  dataset: datasets/demos.jsonl
  sha256: c5837c8f53dbe0b4c32e42cba4ff830fb389b2d48ff0b90e00841b9089057744
  demonstrations: 121
  sceneman: 0.1.0
relations:
  left:
    type: static
    samples: 9
    mu_rh: [3.1610346494649395, 6.167905692361982e-17]
    sigma_rh: [[0.8152518513487231, 8.414040235597154e-17], [8.414040235597154e-17, 0.0004]]
    mu_phi: -3.092707328183998
    kappa_phi: 14.913858597334041
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 21.49692899381352
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
  right:
    type: static
    samples: 10
    mu_rh: [3.621594994011711, 0.0]
    sigma_rh: [[0.19484186570008247, 0.0], [0.0, 0.0004]]
    mu_phi: -0.09687603352301899
    kappa_phi: 23.72347810872945
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 32.86791891607235
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
  in_front:
    type: static
    samples: 9
    mu_rh: [4.222529988447557, -1.121437398611272e-15]
    sigma_rh: [[2.274164942161788, 6.658851175906686e-16], [6.658851175906686e-16, 0.0004]]
    mu_phi: -1.6310751995825115
    kappa_phi: 29.336260133597307
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 42.285468708192994
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
  behind:
    type: static
    samples: 9
    mu_rh: [4.090621759069684, 1.2335811384723965e-16]
    sigma_rh: [[1.354079683058025, -6.951785138471744e-17], [-6.951785138471744e-17, 0.0004]]
    mu_phi: 1.5962465648066697
    kappa_phi: 85.48852469871014
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 123.22369380400015
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
  on_top:
    type: static
    samples: 13
    mu_rh: [0.10797143579064539, 1.0000000000000002]
    sigma_rh: [[0.006161034566311781, 4.237126247241327e-18], [4.237126247241327e-18, 0.0004]]
    mu_phi: -2.938220912655204
    kappa_phi: 0.5896443756060461
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 0.7855015905367376
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
  close_to:
    type: static
    samples: 3
    mu_rh: [3.0424147824286423, 0.0]
    sigma_rh: [[0.035396382668992615, 0.0], [0.0, 0.0004]]
    mu_phi: -3.043851401285103
    kappa_phi: 0.0
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 0.3748807551438573
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
  far_from:
    type: static
    samples: 6
    mu_rh: [9.87142204997487, 0.0]
    sigma_rh: [[9.740086159649742, 0.0], [0.0, 0.0004]]
    mu_phi: 1.1904898060623248
    kappa_phi: 0.6436060114821908
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 0.9827799401626657
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
  between:
    type: static
    samples: 10
    mu_rh: [0.2494435004745302, 0.0]
    sigma_rh: [[0.010836403863963213, 0.0], [0.0, 0.0004]]
    mu_phi: -0.3765580703315105
    kappa_phi: 0.0
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 0.11686484967135151
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
  among:
    type: static
    samples: 8
    mu_rh: [0.32554073966382846, 3.7848512203130303e-16]
    sigma_rh: [[0.03904512039957836, -3.8091394450292966e-17], [-3.8091394450292966e-17, 0.0004]]
    mu_phi: -3.0758803426215255
    kappa_phi: 0.0008177066119331999
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 0.5004090204669644
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
  closer_to:
    type: dynamic
    samples: 19
    mu_rh: [0.6033406409137599, 0.0]
    sigma_rh: [[0.006937030875279619, 0.0], [0.0, 0.0004]]
    mu_phi: 0.08948338477697958
    kappa_phi: 28.88892891030041
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 34.07031087878022
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
  further_from:
    type: dynamic
    samples: 10
    mu_rh: [1.4941263011649686, 0.0]
    sigma_rh: [[0.02471966482246451, 0.0], [0.0, 0.0004]]
    mu_phi: -0.04772768102763614
    kappa_phi: 24.34296221799267
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 33.726189081169544
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
  other_side:
    type: dynamic
    samples: 15
    mu_rh: [0.9510486680337724, 0.0]
    sigma_rh: [[0.025336114403911328, 0.0], [0.0, 0.0004]]
    mu_phi: -3.1289153314671188
    kappa_phi: 7.78593483141072
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 9.618920946968784
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
