/* Model data of a hydraulic joint design (joint_hydraulic.c): the compiled circuit,
 * the BDF2 solver state and the joint's input history. Plain data (FMU states copy it). */
#define NS (2 + N_ACC + HAS_PROP)                 /* states: p_X, p_Y, gas volumes, G */
#define NN (2 + N_ACC)                            /* nodes: X, Y, accumulators */
#define DIM1(n) ((n) > 0 ? (n) : 1)

typedef struct {
    double l_l, l_r, h_l, h_r, v_x, v_y, d_x, d_y;
} Kinematics;

typedef struct {
    /* circuit (joint_model.circuit.Circuit) */
    double temperature_k, rho, visc_scale, p_charge, d0, hose_fraction, bleed_per_line;
    double acc[DIM1(N_ACC)][4];                    /* v_pre, p_pre, p_charge, n */
    double lam_g0[DIM1(N_LAM)], lam_sched[DIM1(N_LAM)][3];
    double relief[DIM1(N_RELIEF)][3], check[DIM1(N_CHECK)][3];   /* crack, full [Pa], area */
    double shuttle[3];                             /* conductance, override, full [Pa] */
    double prop[8];                                /* c_lo, c_hi, v1, v2, g_max, th1, th2, tau */
    double beta[5], friction[4], stop[3], k_mech, flow_power_w;
    double kin_theta;                              /* kinematics cache: Newton evaluates */
    Kinematics kin;                                /* the rhs many times at one θ */
    int has_kin;
    /* BDF2 solver (joint_model.integrator.Bdf2) */
    double x[NS], x_prev[NS], h_prev, jac[NS][NS], w[NS][NS], gh;
    int has_prev, has_jac, has_w;
    /* joint (joint_model.joint.HydraulicJoint) */
    double energy, theta_int, s_prev, dt_prev, last_power, max_substep;
    int has_theta_int, has_s_prev, input_order;
} ModelData;
