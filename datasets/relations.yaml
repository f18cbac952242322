# sceneman relation models: cylindrical distributions fitted by `sceneman fit`
schema_version: 2
kind: sceneman.relations
provenance:
  dataset: datasets/demos.jsonl
  sha256: d2f8c88974f63d769bdbf032f6e33ab4ad0d2fe82e07af7bb1f5863fd5429c14
  demonstrations: 363
  sceneman: 0.1.0
relations:
  left:
    type: static
    samples: 27
    mu_rh: [1.4084455970002954, 0.005139443044934316]
    sigma_rh: [[0.010859038339088216, 0.00034934389230224214], [0.00034934389230224214, 0.0005468821318308726]]
    mu_phi: 3.05553521604822
    kappa_phi: 9.974981312760084
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 11.186099321489603
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: size_aware
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 7.596371148971335
        size_aware: 9.013338181465516
        metric: 7.698517113591635
  right:
    type: static
    samples: 30
    mu_rh: [1.4169776105613252, -0.01581192222222221]
    sigma_rh: [[0.018828521389226697, -0.0016252607682159601], [-0.0016252607682159601, 0.0025303584623300756]]
    mu_phi: 0.07922631011607766
    kappa_phi: 5.979615864270076
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 6.627127672771338
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: size_aware
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 6.877829208526879
        size_aware: 7.585172084467454
        metric: 6.884082651077077
  in_front:
    type: static
    samples: 27
    mu_rh: [1.4649314275887713, -0.002950365881032102]
    sigma_rh: [[0.013739917298456472, -0.001512748688981647], [-0.001512748688981647, 0.00437523617174774]]
    mu_phi: -1.560589118767345
    kappa_phi: 13.932881302202949
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 15.624549981020717
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: size_aware
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 5.932522227418392
        size_aware: 7.735538234498427
        metric: 7.63504387357593
  behind:
    type: static
    samples: 27
    mu_rh: [1.4422770212176361, 0.003371055623389062]
    sigma_rh: [[0.010472725750444202, 0.00032960957888174904], [0.00032960957888174904, 0.0030156763769949757]]
    mu_phi: 1.5834744289059524
    kappa_phi: 12.889876028718165
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 14.454907631203632
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: size_aware
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 6.642505529904225
        size_aware: 8.319252982579584
        metric: 7.802627926113744
  on_top:
    type: static
    samples: 39
    mu_rh: [0.16175196010069193, 0.984657712649174]
    sigma_rh: [[0.00967172964456395, 0.0005078856009133083], [0.0005078856009133083, 0.0022867098750859595]]
    mu_phi: -1.114523548555717
    kappa_phi: 0.0
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 0.149886799741483
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: reference
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 11.146434741359109
        size_aware: 11.094974248376333
        metric: 8.859357525819204
  close_to:
    type: static
    samples: 9
    mu_rh: [1.1874394211259682, 0.009901111111111117]
    sigma_rh: [[0.002260179089888889, -5.312619252905328e-05], [-5.312619252905328e-05, 0.0004015172691425118]]
    mu_phi: 1.5307538228932391
    kappa_phi: 0.15694753028945485
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 0.5563653365688446
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
    frame: size_aware
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 7.388004006943177
        size_aware: 8.308307027084876
        metric: 7.516580791414928
  far_from:
    type: static
    samples: 18
    mu_rh: [0.663356339744931, 7.777777777774454e-05]
    sigma_rh: [[0.005534940442475349, -3.0288736483509085e-05], [-3.0288736483509085e-05, 1.096979961728384e-05]]
    mu_phi: -1.598714316262752
    kappa_phi: 0.5310385007273959
    regularisation:
      min_std: 0.002
      kappa_max: 100.0
      kappa_mle: 0.6916783561268052
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: metric
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 2.7480641883825023
        size_aware: 3.0184058890319623
        metric: 3.5919515064899112
  between:
    type: static
    samples: 30
    mu_rh: [0.028570697236765297, 0.000710933333333356]
    sigma_rh: [[0.00023218607102925906, 1.5476750806795386e-05], [1.5476750806795386e-05, 1.1974732528889e-05]]
    mu_phi: 0.5825120484123842
    kappa_phi: 0.0
    regularisation:
      min_std: 0.002
      kappa_max: 100.0
      kappa_mle: 0.21969514111797805
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: metric
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 8.488955864270805
        size_aware: 8.49762972433094
        metric: 8.772631819132231
  among:
    type: static
    samples: 24
    mu_rh: [0.04275513350643508, 0.00034591666666668647]
    sigma_rh: [[0.0008955560065171288, 3.466091736444091e-05], [3.466091736444091e-05, 1.3231312326388985e-05]]
    mu_phi: 0.7768724321307879
    kappa_phi: 0.24753168892575592
    regularisation:
      min_std: 0.002
      kappa_max: 100.0
      kappa_mle: 0.4378539174439172
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: metric
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 7.222399252128214
        size_aware: 7.398000256896785
        metric: 7.553315867373418
  closer_to:
    type: dynamic
    samples: 57
    mu_rh: [0.6516391803827265, -0.007873214554912423]
    sigma_rh: [[0.005266908301396955, -0.0005170413423887853], [-0.0005170413423887853, 0.0037049564671559087]]
    mu_phi: -0.005674816060566423
    kappa_phi: 21.194951376601175
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 22.357670955467427
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: dynamic
    frame_selection:
      method: only frame
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        dynamic: 8.006480111985313
  further_from:
    type: dynamic
    samples: 30
    mu_rh: [1.4790627560006537, 0.004700770033670001]
    sigma_rh: [[0.030157676756267626, -0.0008200160244405351], [-0.0008200160244405351, 0.0047708159346724986]]
    mu_phi: -0.03236902764203939
    kappa_phi: 14.733617889707613
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 16.32907013648763
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: dynamic
    frame_selection:
      method: only frame
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        dynamic: 5.2037083168122145
  other_side:
    type: dynamic
    samples: 45
    mu_rh: [0.9632537193906718, 0.001754161808561753]
    sigma_rh: [[0.019759368043573023, 0.00035450552758364796], [0.00035450552758364796, 0.0045035416037708925]]
    mu_phi: -3.124217257337506
    kappa_phi: 13.866858193851803
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 14.841301905680279
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: dynamic
    frame_selection:
      method: only frame
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        dynamic: 6.441937096609843
