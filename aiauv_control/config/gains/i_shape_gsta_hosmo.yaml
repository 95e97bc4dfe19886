# Table II gains, column "I-shape" with law B (GSTA + HOSMO): lower gains than law A because the
# HOSMO law was more aggressive and oscillated in the tank (Sec. V-C). ROS 2 parameter file
# layered over gsta_controller.yaml and hosmo.yaml; one value broadcast to all components.
/**/gsta_controller:
  ros__parameters:
    # k1 of Eq. (20), Table II.
    k1: [1.0]
    # k2 of Eq. (20), Table II.
    k2: [0.0006]
    # beta_GSTA of Eq. (21), Table II.
    beta: [3.0]
/**/hosmo:
  ros__parameters:
    # HOSMO gain set and constant L of Eq. (28). Paper (Table II, simulation): the printed
    # gains 6 L^(1/3), 11 L^(1/2), 6 L with L = 0.1. Kept: the printed gain set. Changed: L to
    # 3e-4, the choice of scripts/study_law_b.sh --review (its rule: the fewest settings changed
    # - gain set, L, degrees, and the joint servo's reading, here the position servo - among
    # settings with thrust RMS < 10 N and < 0.5 swings/s and every actuated DOF tracked no worse
    # than law A, over Sec. V, a 0.1 m/s current and added mass and drag +-30 %, in the C- and
    # the I-shape; then continued at 900 s on the three Table II cases: 0.72-1.45 N thrust RMS,
    # no tick at the limit). At L = 0.1 the observer and law B, which cancels x3_hat + z2
    # (Eq. 34), chatter at the tick rate with the position-controlled joints (3.8 N RMS over 900 s, the
    # worst thruster through +-5 N at every tick), and with the torque-PD servo form a 1.5-3 Hz
    # limit cycle at the +-50 N limits (not a discretisation effect there: 10 substeps or
    # 'taylor' leave its thrust RMS within 1 %, block observer_step). x3_hat explains the
    # disturbance for 3e-3 >= L >= 3e-4 outside the lab, not at 1e-4 or L >= 0.01, nor in the
    # lab (block L); in the lab variant (noisy poses) law B with this gain set exceeds 0.5
    # swings/s at every L of the grid.
    gains: paper
    L: [0.0003]
