# A smaller articulated AUV (5 links, 4 joints, 3 thrusters) used by the tests to show that
# nothing in the code assumes Eelume's 9 links and 7 thrusters. Same layout as eelume.yaml.
/**:
  ros__parameters:
    vehicle:
      name: small_5link
      # Fresh water [kg/m^3].
      water_density: 1000.0
      # [m/s^2]
      gravity: 9.81
      links:
        names: [link_1, link_2, link_3, link_4, link_5]
        # [m]: base, joint module, thruster module, joint module, head.
        length: [0.5, 0.1, 0.7, 0.1, 0.4]
        # [m^3]: ~0.09 m radius, as Eelume.
        volume: [0.0127, 0.0025, 0.0178, 0.0025, 0.0102]
        # CG below CB [m]: passive roll restoring.
        cg_below_cb: [0.01, 0.01, 0.01, 0.01, 0.01]
      joints:
        names: [joint_1, joint_2, joint_3, joint_4]
        # Alternating yaw/pitch joints, as Eelume.
        axis: [z, y, z, y]
        # [rad]
        lower_limit: [-1.5708, -1.5708, -1.5708, -1.5708]
        upper_limit: [1.5708, 1.5708, 1.5708, 1.5708]
      thrusters:
        names: [thruster_1, thruster_2, thruster_3]
        # All on the middle module: surge, sway, heave.
        link: [3, 3, 3]
        direction: [x, y, z]
        # [m] in the link frame.
        position_x: [0.35, 0.2, 0.5]
        position_y: [0.13, 0.0, 0.0]
        position_z: [0.0, 0.0, 0.0]
        # [N]
        max_thrust: 50.0
      hydrodynamics:
        # Same coefficients and reasons as eelume.yaml.
        added_mass_lateral_coefficient: 1.0
        added_mass_axial_ratio: 0.05
        drag_cross_flow_coefficient: 1.1
        drag_axial_coefficient: 0.01
        linear_drag_speed: 0.05
