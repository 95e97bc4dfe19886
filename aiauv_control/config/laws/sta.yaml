# Law `sta` (aiauv_control/law_sta.py): the conventional super-twisting algorithm (Levant 1993)
# on law A's sliding variable, i.e. the GSTA of Eqs. (20)-(21) with beta = 0, a baseline. Its own
# parameters, parameters of the gsta_controller node when `law` is `sta`. Gains: one value per
# state component (x, y, z, attitude x, y, z, joint_1..joint_n-1; the joint rows are not
# applied) or ONE for all. Hand-tuned initial values (the C-shape case tracks under 50 N a
# thruster); not the fair tuning. Each key's comment is its ROS parameter description.
/**/gsta_controller:
  ros__parameters:
    # k1 = Levant's lambda [N or N m per sigma^(1/2)]: u = -k1 [sigma]^(1/2) + z. Sized so that
    # u matches law A's Table II C-shape gains (k1 (|sigma|^(1/2) + 24 |sigma|)) at |sigma| ~ 0.1:
    # without the linear term the root term carries the whole feedback.
    k1: [10.0]
    # k2 = 2 alpha [N or N m per s]: z_dot = -(k2/2) sgn(sigma). alpha must exceed the bound on
    # the perturbation's rate in u units (Levant's condition alpha > C); 1 N/s covers the slow
    # drag and buoyancy changes of the C-shape reference, larger values only chatter more.
    k2: [2.0]
    # Anti-windup by conditional integration (gsta.py docstring), as law A.
    antiwindup: true
    # Allocation-error component [N or N m] above which a base DOF counts as saturated (law A's).
    windup_threshold: 0.01
    # Scalar part of the error quaternion below which 2 G^T replaces the inverse of G/2 (law A's).
    attitude_eta_min: 0.1
