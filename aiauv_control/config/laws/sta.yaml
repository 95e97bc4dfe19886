# Law `sta` (aiauv_control/law_sta.py): the conventional super-twisting algorithm (Levant 1993)
# on law A's sliding variable, i.e. the GSTA of Eqs. (20)-(21) with beta = 0, a baseline. Its own
# parameters, parameters of the gsta_controller node when `law` is `sta`. Gains: one value per
# state component (x, y, z, attitude x, y, z, joint_1..joint_n-1; the joint rows are not
# applied) or ONE for all. Tuned (2026-12-24) by scripts/tune.sh: the fair procedure of config/tuning/fair.yaml,
# the best of its 20 runs (run sta-r2-07, J = 9.16; the hand-tuned start's J = 14.6); the values are
# the start's (in brackets) times the run's factors, to 4 digits.
# Each key's comment is its ROS parameter description.
/**/gsta_controller:
  ros__parameters:
    # k1 = Levant's lambda [N or N m per sigma^(1/2)]: u = -k1 [sigma]^(1/2) + z. The start, 10
    # for all, matched law A's Table II C-shape gains (k1 (|sigma|^(1/2) + 24 |sigma|)) at
    # |sigma| ~ 0.1; tuned: position 10.24, attitude 8.711 (the joint rows, not applied, 10).
    k1: [10.24, 10.24, 10.24, 8.711, 8.711, 8.711, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0,
         10.0]
    # k2 = 2 alpha [N or N m per s]: z_dot = -(k2/2) sgn(sigma). alpha must exceed the bound on
    # the perturbation's rate in u units (Levant's condition alpha > C). The start, 2 (alpha =
    # 1 N/s), covers the slow drag and buoyancy changes of the C-shape reference; tuned:
    # position 0.7454 (less chatter), attitude 3.627 (joint rows 2).
    k2: [0.7454, 0.7454, 0.7454, 3.627, 3.627, 3.627, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
    # Anti-windup by conditional integration (gsta.py docstring), as law A.
    antiwindup: true
    # Allocation-error component [N or N m] above which a base DOF counts as saturated (law A's).
    windup_threshold: 0.01
    # Scalar part of the error quaternion below which 2 G^T replaces the inverse of G/2 (law A's).
    attitude_eta_min: 0.1
