/* Kelvin–Voigt joint M = c s + k θ, optionally with a series stiffness on the damper
 * (Maxwell branch): the C port of joint_model.joint.LinearJoint, same arithmetic. */
#include <math.h>
#include <stdio.h>

#include "model.h"
#include "joint_common.h"

static double k_series(const Values *v) { return v->r[VR_k_series_nm_per_rad]; }

static void outputs(const Values *v, double theta, double s, double *m, double *power) {
    double c = v->r[VR_c_nms_per_rad], k = v->r[VR_k_nm_per_rad], m_d;
    if (!(k_series(v) > 0)) {
        m_d = c * s;
        *power = c * s * s;
    } else {
        m_d = v->m.m_damper;
        *power = c > 0 ? m_d * m_d / c : 0.0;
    }
    *m = k * theta + m_d;
}

static double damper_at(const Values *v, double m0, double s0, double a, double tau) {
    double c = v->r[VR_c_nms_per_rad], tm = c / k_series(v);
    return c * (s0 + a * tau) - c * a * tm + (m0 - c * s0 + c * a * tm) * exp(-tau / tm);
}

int model_initialize(Values *v, char *msg) {
    const char *names[2] = {"c_nms_per_rad", "k_nm_per_rad"};
    double values[2] = {v->r[VR_c_nms_per_rad], v->r[VR_k_nm_per_rad]};
    double m, power;
    for (int k = 0; k < 2; k++)
        if (!(isfinite(values[k]) && values[k] >= 0)) {
            snprintf(msg, MSG_LEN, "invalid parameters: %s = %g must be finite and >= 0",
                     names[k], values[k]);
            return 1;
        }
    if (k_series(v) < 0 || !isfinite(k_series(v))) {
        snprintf(msg, MSG_LEN, "invalid parameters: k_series_nm_per_rad = %g must be >= 0 "
                 "(0 = none)", k_series(v));
        return 1;
    }
    if (v->i[VR_input_order] != 1 && v->i[VR_input_order] != 2) {
        snprintf(msg, MSG_LEN, "invalid parameters: input_order = %d must be 1 or 2",
                 v->i[VR_input_order]);
        return 1;
    }
    v->m.m_damper = v->m.energy = v->m.dt_prev = 0.0;
    v->m.has_s_prev = 0;
    /* the FMU publishes the outputs at the inputs given (direct feedthrough) */
    outputs(v, v->r[VR_theta_rad], v->r[VR_theta_dot_radps], &m, &power);
    return joint_publish(v, m, 0.0, 0.0, power, 0.0, 0.0, msg);
}

int model_step(Values *v, double t, double dt, char *msg) {
    double theta = v->r[VR_theta_rad], s = v->r[VR_theta_dot_radps];
    double c = v->r[VR_c_nms_per_rad], a = 0.0, m, power;
    if (joint_check_inputs(theta, s, v->r[VR_speed_mps], dt, msg)) return 1;
    if (v->i[VR_input_order] == 2 && v->m.has_s_prev) a = (s - v->m.s_prev) / v->m.dt_prev;
    double s_end = s + a * dt;
    double theta_end = theta + s * dt + 0.5 * a * dt * dt;
    if (!(k_series(v) > 0)) {
        v->m.energy += c * (s * s * dt + s * a * dt * dt + a * a * pow(dt, 3) / 3);
    } else if (c > 0) {
        double m0 = v->m.m_damper;
        double mid = damper_at(v, m0, s, a, dt / 2);
        v->m.m_damper = damper_at(v, m0, s, a, dt);
        v->m.energy += dt / 6 * (pow(m0, 2) + 4 * pow(mid, 2) + pow(v->m.m_damper, 2)) / c;
    } else {
        v->m.m_damper = 0.0;
    }
    v->m.s_prev = s;
    v->m.dt_prev = dt;
    v->m.has_s_prev = 1;
    outputs(v, theta_end, s_end, &m, &power);
    return joint_publish(v, m, 0.0, 0.0, power, v->m.energy, t + dt, msg);
}
