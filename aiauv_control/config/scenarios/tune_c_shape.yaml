# The fair tuning's case (config/tuning/fair.yaml, scripts/tune.sh): the nominal Sec. V C-shape
# (c_shape_gsta.yaml: its reference, no model error, no lag, exact pose, measured velocities)
# started off its reference, and judged from t = 0.
# Why the offset: in the nominal case the computed-torque laws (pd, ismc) have the plant's own
# model, so their feedforward alone tracks the smooth reference: 12 pd gain sets spread over a
# factor 16 in stiffness gave 0.001-0.011 mm RMS and the same 0.225 N thrust RMS (2026-12-24), so
# the nominal case cannot rank feedback gains. An initial error gives every law's feedback a
# job (reaching, then tracking) whose speed costs thrust, inside the nominal conditions: the
# lab, the other shapes and the model errors of the robustness sweep stay held out.
scenario:
  extends: c_shape_gsta.yaml
  name: tune_c_shape
  description: "Tuning case: the Sec. V C-shape started 0.35 m / 11 deg off its reference"
  # [m], [deg]: 0.2 m in x and y and 0.2 m deeper, pitch 5 deg and yaw 10 deg off the
  # reference's start (0, 0, -0.6 m; level): the size of the lab's hand-placed starts.
  initial_state:
    position: [0.2, 0.2, -0.8]
    rpy_deg: [0.0, 5.0, 10.0]
  # The reaching is part of what is tuned: no transient is skipped.
  metrics: {transient_s: 0.0}
