# Connected phase: detumbling of the docked stack from 3.5 deg/s about all axes (the paper's initial
# condition) at +/-50 N m, rigid hub (inertia completes Eq. 20), with our flexible-aware detumbling
# law (strategy momentum_braking, docs/control.md): braking at the corner of the torque box with the
# momentum steered through y onto a diagonal of the x-z face, the torque shaped with the panel's
# period (1 / 0.0669 Hz at first, then the ring period measured on the hub rate): a reversal ramped over one period and the end in two half steps half a period apart; a
# rate loop placed for panel damping, its gain raised on an axis the momentum crosses. The lower
# bound on the time is 161.3 s (the x-z face's momentum, which the y torque cannot brake, at
# sqrt(2) 50 N m; |H0| / (sqrt(3) 50 N m) = 133.5 s is the box's), in summary.json as
# detumble_bound_s; settled at 173.6 s (1.076 times it, 1.30 times the box's) with the panel
# still. See docs/scenarios.md.
ffr_plant_node:
  ros__parameters:
    model: stack
    plant: flexible
    hub_model: rigid
    inertia: consistent
    panel_elements: 1
    envisat_elements: 5
    initial_rates_deg_s: [3.5, 3.5, 3.5]
    dt: 0.001
    rho_inf: 0.9
    duration_s: 300.0
    torque_safety_limit_nm: 1000.0
    divergence_rate_limit_deg_s: 60.0
    settle_rate_tol_deg_s: 0.01
    settle_angle_tol_deg: 0.1
    settle_hold_s: 60.0
    mode: lockstep
    lockstep_timeout_s: 5.0
    fault_policy: stop
    domain_id: 0
guidance_node:
  ros__parameters:
    profile: detumbling
    angle_reference: none
controller_node:
  ros__parameters:
    strategy: momentum_braking
    gain_preset: stack
    panel_frequency_hz: 0.0669
    panel_clamped_frequency_hz: 0.0611
    momentum_steering: true
    torque_limit_nm: 50.0
    control_rate_hz: 100.0
