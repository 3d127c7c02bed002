# Chaser synchronisation with the tumbling Envisat (3.5 deg/s about all axes, Eq. 17 target),
# INDI (Eqs. 29-36), rate control first, then full state. The default scenario.
# See docs/scenarios.md.
ffr_plant_node:
  ros__parameters:
    model: chaser
    plant: flexible
    hub_model: rigid
    inertia: consistent
    panel_elements: 1
    initial_rates_deg_s: [0.0, 0.0, 0.0]
    dt: 0.001
    rho_inf: 0.9
    duration_s: 120.0
    torque_safety_limit_nm: 1000.0
    divergence_rate_limit_deg_s: 60.0
    # success: the true attitude within 0.1 deg and 0.01 deg/s of the target's and the panel at rest,
    # held 60 s; the paper's pseudo-angle criterion is judged and reported, not asked
    settle_attitude: true
    settle_attitude_tol_deg: 0.1
    settle_attitude_rate_tol_deg_s: 0.01
    settle_appendages: true
    settle_tip_deflection_m: 0.01
    settle_elastic_energy_j: 0.001
    settle_pseudo_angles: false
    settle_rate_tol_deg_s: 0.01
    settle_angle_tol_deg: 0.1
    settle_hold_s: 60.0
    mode: lockstep
    lockstep_timeout_s: 5.0
    fault_policy: stop
    domain_id: 0
guidance_node:
  ros__parameters:
    profile: synchronisation
    target_rates_deg_s: [3.5, 3.5, 3.5]
controller_node:
  ros__parameters:
    strategy: rate_then_full_state
    law: indi
    gain_preset: chaser
    attitude_error: quaternion   # the true attitude (pseudo_angles: the paper's form)
    mode_switch: one_way         # the paper's switch (with_return: back to rate control above the return threshold)
    torque_limit_nm: 50.0
    control_rate_hz: 100.0
