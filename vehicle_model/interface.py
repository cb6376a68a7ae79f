"""Names, meanings and units of the vehicle FMU's inputs and outputs (the one list of them).

The FMU shell (:mod:`vehicle_model.fmu`) registers these variables, the FMU build
marks the state outputs as having no direct feedthrough, and the bus system
(``cosim.bus``) records and connects them by these names.
"""

#: (name, description) of the inputs
INPUTS = (("joint_torque_nm", "joint reaction torque [N m], resisting (enters theta eq. as -M)"),
          ("steer_rad", "steering angle of axle 1 [rad]"),
          ("gust_force_n", "lateral force on the trailer at its centre of mass [N], +y"))

#: (name, description) of the outputs, in the order the bus records them
OUTPUTS = (("theta_rad", "articulation angle [rad]"),
           ("theta_dot_radps", "articulation rate [rad/s]"),
           ("speed_mps", "forward speed u [m/s]"), ("v_mps", "lateral velocity of G_F [m/s]"),
           ("yaw_rate_radps", "yaw rate of the front section [rad/s]"),
           ("trailer_yaw_rate_radps", "yaw rate of the trailer [rad/s]"),
           ("psi_rad", "yaw angle of the front section [rad]"),
           ("x_m", "X of G_F [m]"), ("y_m", "Y of G_F [m]"),
           ("ay_front_mps2", "lateral acceleration of G_F [m/s2]"),
           ("ay_trailer_mps2", "lateral acceleration of G_R along the trailer y axis [m/s2]"),
           ("alpha1_rad", "slip angle axle 1 [rad]"), ("alpha2_rad", "slip angle axle 2 [rad]"),
           ("alpha3_rad", "slip angle axle 3 [rad]"), ("fy1_n", "lateral force axle 1 [N]"),
           ("fy2_n", "lateral force axle 2 [N]"), ("fy3_n", "lateral force axle 3 [N]"),
           ("traction_n", "traction force F_x3 holding the speed [N]"))

#: outputs that are functions of the state only (no direct feedthrough from any input)
STATE_OUTPUTS = ("theta_rad", "theta_dot_radps", "speed_mps", "v_mps", "yaw_rate_radps",
                 "trailer_yaw_rate_radps", "psi_rad", "x_m", "y_m", "alpha1_rad", "alpha2_rad",
                 "alpha3_rad", "fy1_n", "fy2_n", "fy3_n")

TORQUE_INPUT = "joint_torque_nm"
STEER_INPUT = "steer_rad"
GUST_INPUT = "gust_force_n"
THETA_OUTPUT = "theta_rad"
THETA_DOT_OUTPUT = "theta_dot_radps"
SPEED_OUTPUT = "speed_mps"

#: FMU parameter name -> (VehicleParams field, description)
PARAMETERS = {
    "m_F_kg": ("m_F", "front mass [kg]; 0 = from load_case"),
    "m_R_kg": ("m_R", "trailer mass [kg]; 0 = from load_case"),
    "J_F_kgm2": ("J_F", "front yaw inertia [kg m2]; 0 = from load_case"),
    "J_R_kgm2": ("J_R", "trailer yaw inertia [kg m2]; 0 = from load_case"),
    "a_F_m": ("a_F", "G_F to axle 1 [m]"), "b_F_m": ("b_F", "G_F to axle 2 [m]"),
    "d_m": ("d", "G_F to pivot [m]"), "l_R_m": ("l_R", "pivot to trailer axle [m]"),
    "a_R_m": ("a_R", "pivot to G_R [m]"), "C1_n_per_rad": ("C1", "cornering stiffness axle 1 [N/rad]"),
    "C2_n_per_rad": ("C2", "cornering stiffness axle 2 [N/rad]"),
    "C3_n_per_rad": ("C3", "cornering stiffness axle 3 [N/rad]"),
    "S_m2": ("S", "frontal area [m2]"), "Cx": ("Cx", "drag coefficient [-]"),
    "rho_air_kgpm3": ("rho_air", "air density [kg/m3]"),
    "mu": ("mu", "friction coefficient of the magic tyre [-] (peak force mu*F_z per axle)"),
    "tyre_C": ("tyre_C", "Magic Formula shape factor C of the magic tyre [-]"),
    "tyre_E": ("tyre_E", "Magic Formula curvature factor E of the magic tyre [-]"),
}

#: the tyre model parameter (String): its values and description
TYRE_PARAMETER = "tyre"
TYRE_DESCRIPTION = ("linear: F_y = C*alpha (default); magic: Magic Formula with slope C at zero "
                    "slip, peak mu*F_z (static axle load)")
