/* What every joint model shares: the input checks and the published outputs
 * (the standard joint interface of cosim/bus/interface.py). */
#ifndef BUSCOSIM_JOINT_COMMON_H
#define BUSCOSIM_JOINT_COMMON_H

#include <math.h>
#include <stdio.h>

static int joint_check_inputs(double theta, double s, double speed, double dt, char *msg) {
    const char *names[3] = {"theta_rad", "theta_dot_radps", "speed_mps"};
    double values[3] = {theta, s, speed};
    for (int k = 0; k < 3; k++)
        if (!isfinite(values[k])) {
            snprintf(msg, MSG_LEN, "input %s = %g is not finite", names[k], values[k]);
            return 1;
        }
    if (!(dt > 0)) {
        snprintf(msg, MSG_LEN, "step size %g s must be > 0", dt);
        return 1;
    }
    return 0;
}

static int joint_publish(Values *v, double torque, double px, double py, double power,
                         double energy, double t_end, char *msg) {
    double out[4] = {torque, px, py, power};
    for (int k = 0; k < 4; k++)
        if (!isfinite(out[k])) {
            snprintf(msg, MSG_LEN, "non-finite output at t = %.6g s: (%g, %g, %g, %g)", t_end,
                     torque, px, py, power);
            return 1;
        }
    v->r[VR_torque_nm] = torque;
    v->r[VR_p_x_pa] = px;
    v->r[VR_p_y_pa] = py;
    v->r[VR_power_dissipated_w] = power;
    v->r[VR_energy_dissipated_j] = energy;
    return 0;
}

#endif
