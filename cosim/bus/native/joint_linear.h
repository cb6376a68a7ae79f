/* Model data of the linear joint (joint_linear.c). */
typedef struct {
    double m_damper, energy, s_prev, dt_prev;
    int has_s_prev;
} ModelData;
