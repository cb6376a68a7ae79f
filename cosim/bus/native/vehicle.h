/* Model data of the vehicle (vehicle.c): parameters in SI and the state. */
typedef struct {
    double m_F, m_R, J_F, J_R, a_F, b_F, d, l_R, a_R, C1, C2, C3, S, Cx, rho_air;
    int magic;                /* tyre: 0 linear, 1 magic */
    double mu, tyre_C, tyre_E, Fz[3];
} VehicleParams;

typedef struct { double alpha1, alpha2, alpha3, Fy1, Fy2, Fy3; } Axles;

/* the functions of the state and the steering angle in the derivative (vehicle.c pose_of) */
typedef struct {
    double sth, cth, spsi, cpsi, sd, cd;   /* sin, cos of theta, psi and the steering angle */
    Axles ax;
} Pose;

typedef struct {
    VehicleParams p;
    double x[8];              /* X, Y, psi, theta, u, v, r, s */
    Pose pose;                /* the pose of pose_x at pose_steer, if has_pose */
    double pose_x[8], pose_steer;
    int has_pose;
} ModelData;
