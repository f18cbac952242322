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
    kappa_phi: 9.974981312759668
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 11.186099321489136
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: size_aware
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 7.5963711489713335
        size_aware: 9.013338181465498
        metric: 7.698517113591624
  right:
    type: static
    samples: 30
    mu_rh: [1.4169776105613252, -0.01581192222222221]
    sigma_rh: [[0.018828521389226697, -0.0016252607682159601], [-0.0016252607682159601, 0.0025303584623300756]]
    mu_phi: 0.0792263101160775
    kappa_phi: 5.979615864270067
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 6.627127672771328
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: size_aware
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 6.877829208526879
        size_aware: 7.585172084467451
        metric: 6.884082651077075
  in_front:
    type: static
    samples: 27
    mu_rh: [1.4649314275887713, -0.002950365881032102]
    sigma_rh: [[0.013739917298456472, -0.001512748688981647], [-0.001512748688981647, 0.00437523617174774]]
    mu_phi: -1.5605891187673455
    kappa_phi: 13.932881302202942
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 15.624549981020708
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: size_aware
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 5.932522227418389
        size_aware: 7.73553823449842
        metric: 7.635043873575933
  behind:
    type: static
    samples: 27
    mu_rh: [1.4422770212176361, 0.003371055623389062]
    sigma_rh: [[0.010472725750444202, 0.00032960957888174904], [0.00032960957888174904, 0.0030156763769949757]]
    mu_phi: 1.5834744289059524
    kappa_phi: 12.889876028718172
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 14.45490763120364
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: size_aware
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 6.6425055299042235
        size_aware: 8.319252982579593
        metric: 7.802627926113742
  on_top:
    type: static
    samples: 39
    mu_rh: [0.16175196010069193, 0.984657712649174]
    sigma_rh: [[0.00967172964456395, 0.0005078856009133083], [0.0005078856009133083, 0.0022867098750859595]]
    mu_phi: -1.1145235485557183
    kappa_phi: 0.0
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 0.14988679974148314
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: reference
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 11.14643474135909
        size_aware: 11.09497424837632
        metric: 8.859357525819204
  close_to:
    type: static
    samples: 9
    mu_rh: [1.1874394211259682, 0.009901111111111117]
    sigma_rh: [[0.002260179089888889, -5.312619252905328e-05], [-5.312619252905328e-05, 0.0004015172691425118]]
    mu_phi: 1.5307538228932396
    kappa_phi: 0.15694753028945413
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 0.5563653365688441
      kappa_bias_correction: best-fisher-1981
      covariance_floored: true
      kappa_capped: false
    frame: size_aware
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 7.3880040069430954
        size_aware: 8.30830702708495
        metric: 7.516580791414845
  far_from:
    type: static
    samples: 18
    mu_rh: [0.663356339744931, 7.777777777774454e-05]
    sigma_rh: [[0.005534940442475349, -3.0288736483509085e-05], [-3.0288736483509085e-05, 1.096979961728384e-05]]
    mu_phi: -1.5987143162627522
    kappa_phi: 0.5310385007274013
    regularisation:
      min_std: 0.002
      kappa_max: 100.0
      kappa_mle: 0.6916783561268096
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: metric
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 2.7480641883825574
        size_aware: 3.0184058890319267
        metric: 3.5919515064898784
  between:
    type: static
    samples: 30
    mu_rh: [0.028570697236765297, 0.000710933333333356]
    sigma_rh: [[0.00023218607102925906, 1.5476750806795386e-05], [1.5476750806795386e-05, 1.1974732528889e-05]]
    mu_phi: 0.5825120484123847
    kappa_phi: 0.0
    regularisation:
      min_std: 0.002
      kappa_max: 100.0
      kappa_mle: 0.21969514111797792
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: metric
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 8.488955864270805
        size_aware: 8.497629724330935
        metric: 8.772631819132226
  among:
    type: static
    samples: 24
    mu_rh: [0.04275513350643508, 0.00034591666666668647]
    sigma_rh: [[0.0008955560065171288, 3.466091736444091e-05], [3.466091736444091e-05, 1.3231312326388985e-05]]
    mu_phi: 0.7768724321307879
    kappa_phi: 0.24753168892575586
    regularisation:
      min_std: 0.002
      kappa_max: 100.0
      kappa_mle: 0.43785391744391716
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: metric
    frame_selection:
      method: leave-one-out
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        reference: 7.222399252128214
        size_aware: 7.398000256896836
        metric: 7.5533158673734695
  closer_to:
    type: dynamic
    samples: 57
    mu_rh: [0.6516391803827265, -0.007873214554912423]
    sigma_rh: [[0.005266908301396955, -0.0005170413423887853], [-0.0005170413423887853, 0.0037049564671559087]]
    mu_phi: -0.005674816060565747
    kappa_phi: 21.194951376601278
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 22.357670955467533
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: dynamic
    frame_selection:
      method: only frame
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        dynamic: 8.006480111985312
  further_from:
    type: dynamic
    samples: 30
    mu_rh: [1.4790627560006537, 0.004700770033670001]
    sigma_rh: [[0.030157676756267626, -0.0008200160244405351], [-0.0008200160244405351, 0.0047708159346724986]]
    mu_phi: -0.03236902764204075
    kappa_phi: 14.733617889707764
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 16.329070136487797
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: dynamic
    frame_selection:
      method: only frame
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        dynamic: 5.203708316812216
  other_side:
    type: dynamic
    samples: 45
    mu_rh: [0.9632537193906718, 0.001754161808561753]
    sigma_rh: [[0.019759368043573023, 0.00035450552758364796], [0.00035450552758364796, 0.0045035416037708925]]
    mu_phi: -3.1242172573375058
    kappa_phi: 13.866858193851861
    regularisation:
      min_std: 0.02
      kappa_max: 100.0
      kappa_mle: 14.841301905680341
      kappa_bias_correction: best-fisher-1981
      covariance_floored: false
      kappa_capped: false
    frame: dynamic
    frame_selection:
      method: only frame
      score: leave-one-out log-likelihood per demonstration, log m^-3
      scores:
        dynamic: 6.441937096609843
