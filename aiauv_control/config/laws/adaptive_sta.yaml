# Law `adaptive_sta` (aiauv_control/law_sta.py): super-twisting with the adaptive gains of
# Shtessel, Taleb & Plestan (Automatica 48(5), 2012) on law A's sliding variable, a baseline.
# Its own parameters, parameters of the gsta_controller node when `law` is `adaptive_sta`. The
# vector keys take one value per state component (x, y, z, attitude x, y, z, joint_1..
# joint_n-1; joint rows not applied) or ONE for all. Tuned (2026-12-24) by scripts/tune.sh: the fair procedure of config/tuning/fair.yaml,
# the best of its 20 runs (run adaptive_sta-r2-02, J = 6.25; the hand-tuned start's J = 7.02); the values are
# the start's (in brackets) times the run's factors, to 4 digits.
# alpha and beta of each tick are published on control/law_state. Each key's comment is its ROS
# parameter description.
/**/gsta_controller:
  ros__parameters:
    # Initial alpha (= k1 of the STA) [N or N m per sigma^(1/2)]: the adaptation moves it from
    # there. Tuned 4.419 [10.0, the STA's start], scaled with alpha_min by one factor.
    alpha0: [4.419]
    # alpha_m, the floor of alpha [same unit]: below it alpha grows at eta. Half of alpha0: the
    # station keeping before the C-shape's first move slides, so alpha falls to the floor there
    # and must still hold the vehicle when the reference starts (with 1.0: 8 cm error).
    # Tuned 2.209 [5.0].
    alpha_min: [2.209]
    # omega1 of alpha_dot = omega1 sqrt(gamma1/2) sgn(|sigma| - mu) [N per sigma^(1/2) per s, with
    # gamma1 = 2]: ~2 per s, i.e. alpha doubles in ~2 s while the sliding mode is lost.
    # Tuned 2.051 [2.0].
    omega1: [2.051]
    # gamma1 of the same law [-]: 2 makes sqrt(gamma1/2) = 1 (omega1 alone sets the rate).
    gamma1: [2.0]
    # mu, the half-width of the real sliding mode |sigma| <= mu [units of sigma: m + m/s on the
    # position rows, quaternion part on the attitude rows]: a few times the sampling-limited
    # accuracy of the STA at 100 Hz; alpha decreases inside it, grows outside. Tuned 0.001313
    # [0.005]: a tighter band, so alpha is raised sooner.
    mu: [0.001313]
    # epsilon of beta = 2 epsilon alpha + lambda + 4 epsilon^2 [-; the formula is taken with the
    # numbers in N, s and sigma's units, as the paper's]: 0.05 makes beta ~ 0.1 alpha + lambda,
    # the STA's (k2/2)/k1 = 0.1 of sta.yaml's start (fair.yaml).
    epsilon: [0.05]
    # lambda of the same formula [N or N m per s]: a floor on beta. Tuned 0.1315 [0.5].
    lambda: [0.1315]
    # eta, growth rate of alpha at or below alpha_m [units of alpha per s]: small, positive.
    eta: [0.1]
    # Anti-windup by conditional integration (gsta.py docstring), as law A; a held row also
    # holds its alpha.
    antiwindup: true
    # Allocation-error component [N or N m] above which a base DOF counts as saturated (law A's).
    windup_threshold: 0.01
    # Scalar part of the error quaternion below which 2 G^T replaces the inverse of G/2 (law A's).
    attitude_eta_min: 0.1
