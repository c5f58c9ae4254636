# SPINNER, the self-rotating tri-rotor of "A Self-Rotating Tri-Rotor UAV for Field of View
# Expansion and Autonomous Flight" (ICRA 2026); see docs/design.md, "The vehicle".
#
# Body frame B: origin at the vehicle's centre of mass, x towards rotor 0, z along the thrust.
# SI units unless the key says otherwise. Every key is required and validated
# (physics/spinner_params.h); this file is compiled into spinner_physics as the defaults.
# "paper" = Table II / Eqs. 1-5; "assumed" = not in the paper, chosen and documented here.
spinner:
  airframe:
    mass_kg: 1.15                       # paper: take-off mass, rotors included
    inertia_g_m2: [5.59, 5.77, 6.05]    # paper: diag(J) about the CoM, rotors included
    drag_kg_s: [0.48, 0.50, 0.65]       # paper: D of Eq. 2, applied as -R D R^T (v - v_wind)
  environment:
    gravity_m_s2: 9.81
    air_density_kg_m3: 1.225
  rotors:
    # Hubs (x, y) of rotors 0, 1, 2 in B. paper: r_y0 = 0.125, r_x1 = r_x2 = 0.108,
    # r_y1 = r_y2 = 0.063 in M_t (Eq. 5), i.e. rotor 0 at (0.125, 0), rotors 1, 2 at (-0.063, +/-0.108).
    xy_m: [0.125, 0.0, -0.063, 0.108, -0.063, -0.108]
    hub_height_m: 0.03                  # assumed: rotor plane above the CoM
    spin: [1, -1, -1]                   # +1 turns about +z_B; gives tau_z = k_y(-u0 + u1 + u2) (Eq. 1)
    thrust_coeff_n_per_rpm2: 1.41e-8    # paper: k_t, u_i = k_t w_i^2 (w in rev/min)
    torque_coeff_m: 0.015               # paper: k_y
    radius_m: 0.0648                    # Gemfan 51477 (Table I): 5.1 in diameter
    mass_kg: 0.015                      # assumed: propeller (~4 g) + motor bell (~11 g)
    axial_inertia_kg_m2: 7.0e-6         # assumed: propeller ~5.6e-6 + bell ~1.4e-6
    gyroscopics: true                   # false: the rotors' spin inertia is made negligible
  motors:
    time_constant_s: 0.03               # first-order ESC speed response
    min_rpm: 0.0
    max_rpm: 28000.0                    # ~11 N per rotor, thrust-to-weight ~2.9
  rotor_aero:                           # physics/rotor_aero.h (blade element + momentum)
    drag: true                          # H-force from the hubs' in-plane airspeed
    inflow_correction: true             # thrust change with edgewise flow (Glauert inflow)
    solidity: 0.177                     # 3 blades, ~12 mm chord at 0.75 R
    lift_slope_per_rad: 5.7
    profile_drag_coeff: 0.02
  plates:                               # physics/anti_torque_plate.h
    enabled: true
    width_m: 0.030                      # paper: 20 / 30 / 40 mm tested, 30 mm standard
    length_m: 0.077                     # paper
    depth_m: 0.06                       # assumed: plate centre below the rotor plane
    crossflow_drag_coeff: 0.710         # fitted by spinner-plates (C_D)
    swirl_ratio: 3.92                   # fitted by spinner-plates (k_s = v_t / v_i)
  ground:                               # physics/ground_contact.h (flat ground z_W = 0)
    enabled: true
    gear_height_m: 0.09                 # assumed: feet (under the hubs) below the CoM
    stiffness_n_m: 3000.0
    dissipation_s_m: 10.0
    friction_coeff: 0.6
    slip_speed_m_s: 0.05
