/* Model data of the vehicle (vehicle.c): parameters in SI and the state. */
typedef struct {
    double m_F, m_R, J_F, J_R, a_F, b_F, d, l_R, a_R, C1, C2, C3, S, Cx, rho_air;
    int magic;                /* tyre: 0 linear, 1 magic */
    double mu, tyre_C, tyre_E, Fz[3];
} VehicleParams;

typedef struct {
    VehicleParams p;
    double x[8];              /* X, Y, psi, theta, u, v, r, s */
} ModelData;
