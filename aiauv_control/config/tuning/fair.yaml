# Fair tuning of the baseline laws (scripts/tune.sh; aiauv_control/tools/studies/tune.py): every
# law gets the same procedure, the same number of runs of the same case and duration, and one
# cost. The result is shipped in each law's own parameter file (config/laws/<law>.yaml).
#
# Held out: the lab variant, the other two shapes and the robustness sweep are never run here;
# they are the comparison's test set (scripts/compare.sh), so a law cannot be tuned to them.
tuning:
  name: fair
  description: "Baseline laws on the nominal Sec. V C-shape started off, 4 factors each, 20 runs of 320 s"
  # The tuning case: the nominal Sec. V C-shape with measured velocities (ground truth), as the
  # paper's law A, started 0.35 m / 11 deg off its reference and judged from t = 0 (the file
  # says why: with the exact model, the nominal start cannot rank a computed torque's gains).
  scenario: tune_c_shape.yaml
  # Simulated time of a run [s]: the station keeping, the 100 s move (x, y, yaw) and the 300 s
  # move (z, pitch), 20 s of it: every actuated DOF moves once at a run's cost of a third of
  # the 900 s case.
  duration: 320.0
  # Seed of the Latin hypercubes (each law and round draws its own from [seed, law, round]).
  seed: 23
  # Search box: each factor multiplies its gains' centre values, log-uniform in
  # [1/spread, spread]: 4 covers a factor 16 in stiffness, 4 in natural frequency.
  spread: 4.0
  # Runs per round. Round 1: the centre (all factors 1), then a Latin hypercube of the rest over
  # the whole box. Round 2: a Latin hypercube in a box around round 1's best, `shrink` times
  # the box's width in log (so 0.25: factors within 4^(+-0.25) = x1.41 of the best). 12 + 8 = 20
  # runs a law: 11 strata per factor in round 1, and a refinement.
  rounds: [12, 8]
  shrink: 0.25
  # The cost J (lower is better; a run that fails, diverges or is lost scores infinity), the sum
  # of four terms, each a measure after the case's transient divided by its scale:
  #   RMS of the base position error's norm / position_rms_m
  # + RMS of the attitude error's angle / attitude_rms_deg
  # + thrust energy per thruster and second (int sum f^2 dt / (T m), i.e. the RMS thrust
  #   squared) / energy_N2
  # + mean total variation of the thrusts per second (the chattering measure) / variation_N_per_s
  # The scales make 1 cm, 1 deg, 1 N RMS thrust and 1 N/s of variation cost the same: each is
  # of the order of law A's nominal C-shape figure (5 mm, 0.5 deg, 0.7 N, 0.1 N/s at 900 s),
  # so no term vanishes.
  cost:
    position_rms_m: 0.01
    attitude_rms_deg: 1.0
    energy_N2: 1.0
    variation_N_per_s: 1.0
  # A run whose base leaves the reference by more than this [m] is stopped and failed (the sweeps'
  # default): it cannot be the best, and a lost run costs no more time than it must.
  divergence_threshold_m: 2.0
  # Dask retries of a run whose worker died (a crash of the run itself is a result, not retried).
  retries: 1
  # Per law: `centre`, the gains the search starts from (every key a run sets; the hand-tuned
  # values of the law's parameter file before this tuning, 2026-12-23), and `factors`, each a
  # name -> {key: [indices into the key's vector]} it scales. Every law has 4 factors.
  laws:
    pd:
      centre:
        kp: [1.0, 1.0, 1.0, 4.0, 4.0, 4.0]
        kd: [2.0, 2.0, 2.0, 4.0, 4.0, 4.0]
        ki: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
      factors:
        position_kp: {kp: [0, 1, 2]}
        attitude_kp: {kp: [3, 4, 5]}
        position_kd: {kd: [0, 1, 2]}
        attitude_kd: {kd: [3, 4, 5]}
    sta:
      # One value per state component (x, y, z, attitude x, y, z, 8 joints; joint rows unused).
      centre:
        k1: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0]
        k2: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
      factors:
        position_k1: {k1: [0, 1, 2]}
        attitude_k1: {k1: [3, 4, 5]}
        position_k2: {k2: [0, 1, 2]}
        attitude_k2: {k2: [3, 4, 5]}
    adaptive_sta:
      centre:
        alpha0: [10.0]
        alpha_min: [5.0]
        omega1: [2.0]
        mu: [0.005]
        lambda: [0.5]
      factors:
        alpha: {alpha0: [0], alpha_min: [0]}
        omega1: {omega1: [0]}
        mu: {mu: [0]}
        lambda: {lambda: [0]}
    ismc:
      centre:
        kinematic_gain: [0.5, 0.5, 0.5, 1.0, 1.0, 1.0]
        kp: [2.0, 2.0, 2.0, 4.0, 4.0, 4.0]
        rho: [10.0, 10.0, 10.0, 5.0, 5.0, 5.0]
      factors:
        position_kinematic_gain: {kinematic_gain: [0, 1, 2]}
        attitude_kinematic_gain: {kinematic_gain: [3, 4, 5]}
        kp: {kp: [0, 1, 2, 3, 4, 5]}
        rho: {rho: [0, 1, 2, 3, 4, 5]}
