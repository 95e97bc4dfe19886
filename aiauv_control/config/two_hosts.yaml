# scripts/two_hosts.sh (aiauv_control/tools/run/two_hosts.py): the real-time pipeline split
# across two network namespaces of this machine, a "lab computer" and a "vehicle computer",
# joined by one veth pair (docs/lab_guide.md, "Two computers"). Read by the launcher only.
two_hosts:
  # The lab case of hil.sh: C-shape, law A, EKF on the lab camera's poses, thruster delay.
  scenario: lab_c_shape_gsta_ekf.yaml
  # The case's reference changes, replaced: the lab case holds its first setpoint until
  # t = 100 s, where a link cut costs nothing (with zero thrust the vehicle at rest drifts
  # about 3 mm in 8 s). One move at 20 s (0.5 m ahead, 15 deg to starboard) gives a cut
  # something to lose: the reference moves on in the lab while the vehicle, without thrust,
  # stays. [] = the case's own changes.
  reference_changes:
    - {t: 20.0, x: 0.5, yaw_deg: -15.0}
  # The nodes of the lab computer: the motion capture and the mission (the trajectory), as
  # in a tank where the camera PC sits on shore, and a recorder of their own. Every other node
  # of the run (the plant, i.e. the vehicle itself, the estimator, the controller, the
  # allocator, the supervisor and the recorder) is on the vehicle computer, so that a cut link
  # leaves the vehicle with its estimator and its supervisor.
  lab_nodes: [lab_recorder, trajectory, mocap]
  # The veth pair: a private /30 no network of this machine uses; nothing is routed beyond it
  # (no default route in either namespace), so no packet can leave for another address.
  lab_address: 10.231.0.1
  vehicle_address: 10.231.0.2
  prefix_length: 30
  lab_link: aiauv-lab0
  vehicle_link: aiauv-veh0
  # Fast DDS discovery server (--discovery server): on the lab computer, this UDP port.
  discovery_server_port: 11811
  # [s] wall time the whole split run may take to pass the plant's ready barrier (every
  # expected publisher/subscriber pair matched) before it is called failed: a start-up on a
  # loaded 2-core machine takes 10-20 s; the barrier itself gives up after its own timeout.
  startup_timeout: 90.0
  # Recovery after a cut: the base back within these of its reference (the lab case's hil.sh
  # verdict) and staying there to the end of the run.
  position_tolerance: 0.05     # [m]
  attitude_tolerance_deg: 3.0  # [deg]
