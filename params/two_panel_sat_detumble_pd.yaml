# Your own spacecraft in the loop: the two-panel satellite of params/models/two_panel_sat.yaml,
# tumbling at 2 deg/s about all three axes, detumbled by PD with a 20 N m actuator per axis, then
# held at the attitude it stopped at. README "Your own spacecraft" walks through this file;
# docs/parameters.md lists every key.
ffr_plant_node:
  ros__parameters:
    model: models/two_panel_sat.yaml      # a model file, relative to this file
    plant: flexible
    initial_rates_deg_s: [2.0, 2.0, 2.0]
    dt: 0.001
    rho_inf: 0.9
    duration_s: 150.0
    settle_rate_tol_deg_s: 0.01
    settle_angle_tol_deg: 0.1
    settle_hold_s: 60.0
    mode: lockstep
    fault_policy: stop
    domain_id: 0
guidance_node:
  ros__parameters:
    profile: detumbling                   # brake the rates, then hold the attitude reached
    angle_reference: hold
    phase_rate_threshold_deg_s: 0.2
controller_node:
  ros__parameters:
    strategy: rate_then_full_state
    law: pd
    # Gains placed on the model's own inertia about the hub (gain_preset: model; ffr-sim inspect
    # prints the inertia): K_p = J w_n^2, K_d = 2 zeta w_n J, K_r = J w_r per body axis, with the
    # loops a decade below the first panel mode (0.30 Hz, 1.9 rad/s): w_n = w_r = 0.19 rad/s,
    # zeta = 0.9 (docs/control.md). summary.json records the gains used (controller_gains).
    gain_preset: model
    bandwidth_rad_s: 0.19
    rate_bandwidth_rad_s: 0.19
    damping_ratio: 0.9
    switch_threshold_deg_s: 0.2
    return_threshold_deg_s: 0.4
    torque_limit_nm: 20.0
    control_rate_hz: 100.0
