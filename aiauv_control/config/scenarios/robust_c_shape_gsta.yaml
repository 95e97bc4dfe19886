# Robustness: C-shape, law gsta, plant added mass and drag +20 % over the controller's model.
# As the Sec. V cases (c_shape_gsta.yaml, through _sec_v.yaml): ideal thrusters and exact pose
# measurements, so the only difference from the nominal case is the plant's +20 % added mass
# and drag.
scenario:
  extends: _sec_v.yaml
  name: robust_c_shape_gsta
  description: "C-shape, law gsta, true plant with +20 % added mass and drag (the controller keeps the nominal model)"
  # The "true" plant differs from the nominal vehicle file that the controller (and a HOSMO)
  # uses: +20 % added mass and drag on every link (VehicleSpec.scaled / plant.yaml scales).
  plant_perturbation: {added_mass_scale: 1.2, drag_scale: 1.2}
