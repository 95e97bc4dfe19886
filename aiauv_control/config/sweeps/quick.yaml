# Quick look: the C-shape under law A and law B, +-30 % added mass and drag, a current up to
# 0.1 m/s in any direction; 10 draws x 2 cases = 20 samples of 300 s.
# Measured here: 25 min with 2 workers on the shared 2-core machine at a load average of 4-14
# (0.79 runs per minute; CPU per sample 20 s law A, 37 s law B: ~5 min on 2 idle cores).
sweep:
  name: quick
  description: "C-shape, laws A and B, +-30 % hydrodynamics, current <= 0.1 m/s, 300 s"
  cases:
    - c_shape_gsta.yaml
    - c_shape_gsta_hosmo.yaml
  samples: 10
  sampling: lhs
  seed: 11
  duration: 300.0
  divergence_threshold_m: 2.0
  record_worst: 0
  parameters:
    added_mass_scale: {uniform: [0.7, 1.3]}
    drag_scale: {uniform: [0.7, 1.3]}
    current_speed: {uniform: [0.0, 0.1]}
    current_direction_deg: {uniform: [-180.0, 180.0]}
