/* Nonlinear 4-dof single-track model of the pusher articulated bus with held speed:
 * the C port of vehicle_model.physics (evaluate, RK4) and vehicle_model.fmu, written
 * with the same operations in the same order so that both agree to round-off.
 * The joint torque resists: it enters the theta equation as -joint_torque_nm. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"

typedef struct { double steer, torque, gust; } Inputs;

/* physics.magic_force_n: Magic Formula with slope `stiffness` at zero slip, peak mu*Fz */
static double magic_force(double alpha, double stiffness, double load, const VehicleParams *p) {
    double peak = p->mu * load;
    double b = stiffness / (p->tyre_C * peak);
    double x = b * alpha;
    return peak * sin(p->tyre_C * atan(x - p->tyre_E * (x - atan(x))));
}

/* physics.VehicleParams.axle_loads_n: static vertical loads of the axles [N] */
static void axle_loads(VehicleParams *p) {
    double b_R = p->l_R - p->a_R;
    double pivot = p->m_R * GRAVITY_MPS2 * b_R / p->l_R;
    double fz3 = p->m_R * GRAVITY_MPS2 * p->a_R / p->l_R;
    double fz1 = (p->m_F * GRAVITY_MPS2 * p->b_F + pivot * (p->b_F - p->d)) / (p->a_F + p->b_F);
    p->Fz[0] = fz1;
    p->Fz[1] = p->m_F * GRAVITY_MPS2 + pivot - fz1;
    p->Fz[2] = fz3;
}

static Axles axle_forces(const double *x, double steer, double sth, double cth,
                         const VehicleParams *p) {
    Axles a;
    double u = x[4], v = x[5], r = x[6], s = x[7];
    a.alpha1 = steer - atan2(v + p->a_F * r, u);
    a.alpha2 = -atan2(v - p->b_F * r, u);
    double u3 = u * cth - v * sth + p->d * r * sth;
    double v3 = u * sth + v * cth - p->d * r * cth - p->l_R * (r - s);
    a.alpha3 = -atan2(v3, u3);
    if (p->magic) {
        a.Fy1 = magic_force(a.alpha1, p->C1, p->Fz[0], p);
        a.Fy2 = magic_force(a.alpha2, p->C2, p->Fz[1], p);
        a.Fy3 = magic_force(a.alpha3, p->C3, p->Fz[2], p);
        return a;
    }
    a.Fy1 = p->C1 * a.alpha1;
    a.Fy2 = p->C2 * a.alpha2;
    a.Fy3 = p->C3 * a.alpha3;
    return a;
}

/* What the derivative takes from the state and the steering angle alone (not from the
 * joint torque or the gust): their sines and cosines and the axle forces. Computed once
 * per state: a step's first stage is the state published after the step before, at the
 * same steering angle (pose_at), so its 2 sincos and 3 atan2 are not computed again. The
 * same functions of the same numbers: the values are the same to the bit. */
static Pose pose_of(const double *x, double steer, double sd, double cd,
                    const VehicleParams *p) {
    Pose q;
    q.sth = sin(x[3]); q.cth = cos(x[3]);
    q.spsi = sin(x[2]); q.cpsi = cos(x[2]);
    q.sd = sd; q.cd = cd;
    q.ax = axle_forces(x, steer, q.sth, q.cth, p);
    return q;
}

/* the pose of the state x at the steering angle steer: the one kept if it is of the same
 * numbers (bit for bit), else computed and kept */
static const Pose *pose_at(ModelData *m, const double *x, double steer) {
    int same_steer = m->has_pose && memcmp(&m->pose_steer, &steer, sizeof steer) == 0;
    if (same_steer && memcmp(m->pose_x, x, sizeof m->pose_x) == 0) return &m->pose;
    double sd = same_steer ? m->pose.sd : sin(steer), cd = same_steer ? m->pose.cd : cos(steer);
    m->pose = pose_of(x, steer, sd, cd, &m->p);
    memcpy(m->pose_x, x, sizeof m->pose_x);
    m->pose_steer = steer;
    m->has_pose = 1;
    return &m->pose;
}

/* held speed: u' = 0, unknowns (F_x3, v', r', s') by Cramer's rule (see physics._solve_held) */
static double solve_held(double mat[4][4], const double *rhs, double cth, double sth, double d,
                         double *sol) {
    double q = mat[0][3], r0 = rhs[0];
    double t1 = sth / cth, t2 = d * sth / cth;
    double a00 = mat[1][1], a01 = mat[1][2] - t1 * q, a02 = mat[1][3] + t1 * q;
    double a10 = mat[2][1], a11 = mat[2][2] + t2 * q, a12 = mat[2][3] - t2 * q;
    double a20 = mat[3][1], a21 = mat[3][2], a22 = mat[3][3];
    double b0 = rhs[1] + t1 * r0, b1 = rhs[2] - t2 * r0, b2 = rhs[3];
    double c0 = a11 * a22 - a12 * a21;
    double c1 = a12 * a20 - a10 * a22;
    double c2 = a10 * a21 - a11 * a20;
    double det = a00 * c0 + a01 * c1 + a02 * c2;
    double dv = (b0 * c0 + a01 * (a12 * b2 - b1 * a22) + a02 * (b1 * a21 - a11 * b2)) / det;
    double dr = (a00 * (b1 * a22 - a12 * b2) + b0 * c1 + a02 * (a10 * b2 - b1 * a20)) / det;
    double ds = (a00 * (a11 * b2 - b1 * a21) + a01 * (b1 * a20 - a10 * b2) + b0 * c2) / det;
    sol[0] = 0.0; sol[1] = dv; sol[2] = dr; sol[3] = ds;
    return -(r0 + q * (dr - ds)) / cth;
}

static int solve4(double a[4][4], const double *b, double *x) {
    double m[4][5];
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 4; j++) m[i][j] = a[i][j];
        m[i][4] = b[i];
    }
    for (int col = 0; col < 4; col++) {
        int piv = col;
        double best = fabs(m[col][col]);
        for (int i = col + 1; i < 4; i++)
            if (fabs(m[i][col]) > best) { piv = i; best = fabs(m[i][col]); }
        if (best == 0.0) return 1;
        if (piv != col)
            for (int j = 0; j < 5; j++) { double t = m[col][j]; m[col][j] = m[piv][j]; m[piv][j] = t; }
        double inv = 1.0 / m[col][col];
        for (int i = col + 1; i < 4; i++) {
            double f = m[i][col] * inv;
            if (f != 0.0)
                for (int j = col + 1; j < 5; j++) m[i][j] -= f * m[col][j];
        }
    }
    x[3] = m[3][4] / m[3][3];
    x[2] = (m[2][4] - m[2][3] * x[3]) / m[2][2];
    x[1] = (m[1][4] - m[1][2] * x[2] - m[1][3] * x[3]) / m[1][1];
    x[0] = (m[0][4] - m[0][1] * x[1] - m[0][2] * x[2] - m[0][3] * x[3]) / m[0][0];
    return 0;
}

/* state derivative; also the axle forces and the traction (physics.evaluate) */
static void evaluate(const double *x, const Pose *q, Inputs in, const VehicleParams *p, int held,
                     double traction_in, double *deriv, double *traction_out) {
    double u = x[4], v = x[5], r = x[6], s = x[7];
    Axles ax = q->ax;
    double sth = q->sth, cth = q->cth, sd = q->sd, cd = q->cd;
    double mR = p->m_R, aR = p->a_R, d = p->d, m = p->m_F + mR;
    double drag = 0.5 * p->rho_air * p->S * p->Cx * u * fabs(u);
    double Fg = in.gust, Fy1 = ax.Fy1, Fy2 = ax.Fy2, Fy3 = ax.Fy3;
    double Qu = Fy3 * sth - Fy1 * sd - drag + Fg * sth;
    double Qv = Fy1 * cd + Fy2 + Fy3 * cth + Fg * cth;
    double Qpsi = p->a_F * Fy1 * cd - p->b_F * Fy2 - Fy3 * (d * cth + p->l_R) - Fg * (d * cth + aR);
    double Qth = p->l_R * Fy3 + aR * Fg - in.torque;
    double J1 = p->J_F + p->J_R + mR * (d * d + aR * aR + 2 * d * aR * cth);
    double J2 = p->J_R + mR * (aR * aR + d * aR * cth);
    double J3 = p->J_R + mR * aR * aR;
    double w2 = pow(r - s, 2);
    double mat[4][4] = {
        {m, 0.0, -mR * aR * sth, mR * aR * sth},
        {0.0, m, -mR * (d + aR * cth), mR * aR * cth},
        {-mR * aR * sth, -mR * (d + aR * cth), J1, -J2},
        {mR * aR * sth, mR * aR * cth, -J2, J3},
    };
    double rhs[4] = {
        Qu + m * v * r - mR * d * r * r - mR * aR * w2 * cth,
        Qv - m * u * r + mR * aR * w2 * sth,
        Qpsi + mR * (d + aR * cth) * u * r - mR * aR * sth * v * r
            + mR * aR * d * (2 * r * s - s * s) * sth,
        Qth - mR * aR * cth * u * r + mR * aR * sth * v * r - mR * aR * d * r * r * sth,
    };
    double sol[4], traction, du;
    if (held) {
        traction = solve_held(mat, rhs, cth, sth, d, sol);
        du = 0.0;
    } else {
        double col[4] = {cth, -sth, d * sth, 0.0};
        traction = traction_in;
        for (int i = 0; i < 4; i++) rhs[i] += col[i] * traction;
        if (solve4(mat, rhs, sol)) sol[0] = sol[1] = sol[2] = sol[3] = NAN;
        du = sol[0];
    }
    double cpsi = q->cpsi, spsi = q->spsi;
    deriv[0] = u * cpsi - v * spsi;
    deriv[1] = u * spsi + v * cpsi;
    deriv[2] = r;
    deriv[3] = s;
    deriv[4] = du;
    deriv[5] = sol[1];
    deriv[6] = sol[2];
    deriv[7] = sol[3];
    if (traction_out) *traction_out = traction;
}

/* one RK4 step of h from x (in place); q1: the pose of x (the stages' poses are computed) */
static void rk4(double *x, const Pose *q1, Inputs in, const VehicleParams *p, double h,
                int held) {
    double k1[8], k2[8], k3[8], k4[8], y[8];
    Pose q;
    evaluate(x, q1, in, p, held, 0.0, k1, NULL);
    for (int i = 0; i < 8; i++) y[i] = x[i] + 0.5 * h * k1[i];
    q = pose_of(y, in.steer, q1->sd, q1->cd, p);
    evaluate(y, &q, in, p, held, 0.0, k2, NULL);
    for (int i = 0; i < 8; i++) y[i] = x[i] + 0.5 * h * k2[i];
    q = pose_of(y, in.steer, q1->sd, q1->cd, p);
    evaluate(y, &q, in, p, held, 0.0, k3, NULL);
    for (int i = 0; i < 8; i++) y[i] = x[i] + h * k3[i];
    q = pose_of(y, in.steer, q1->sd, q1->cd, p);
    evaluate(y, &q, in, p, held, 0.0, k4, NULL);
    for (int i = 0; i < 8; i++) x[i] = x[i] + h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}

static double trailer_ay(const double *x, const Pose *q, const double *dx,
                         const VehicleParams *p) {
    double u = x[4], v = x[5], r = x[6], s = x[7];
    double du = dx[4], dv = dx[5], dr = dx[6], ds = dx[7];
    double w = r - s, dw = dr - ds, sth = q->sth, cth = q->cth;
    double vx = u - p->a_R * sth * w;
    double vy = v - r * p->d - p->a_R * cth * w;
    double dvx = du - p->a_R * (cth * s * w + sth * dw);
    double dvy = dv - dr * p->d - p->a_R * (-sth * s * w + cth * dw);
    double axx = dvx - r * vy, ayy = dvy + r * vx;
    return axx * sth + ayy * cth;
}

static Inputs inputs(const Values *v) {
    Inputs in = {v->r[VR_steer_rad], v->r[VR_joint_torque_nm], v->r[VR_gust_force_n]};
    return in;
}

static void publish(Values *v) {
    const double *x = v->m.x;
    double d[8], traction;
    Inputs in = inputs(v);
    const Pose *q = pose_at(&v->m, x, in.steer);
    const Axles ax = q->ax;
    evaluate(x, q, in, &v->m.p, v->i[VR_held_speed] != 0, 0.0, d, &traction);
    v->r[VR_x_m] = x[0]; v->r[VR_y_m] = x[1]; v->r[VR_psi_rad] = x[2];
    v->r[VR_theta_rad] = x[3]; v->r[VR_speed_mps] = x[4]; v->r[VR_v_mps] = x[5];
    v->r[VR_yaw_rate_radps] = x[6]; v->r[VR_theta_dot_radps] = x[7];
    v->r[VR_trailer_yaw_rate_radps] = x[6] - x[7];
    v->r[VR_ay_front_mps2] = d[5] + x[4] * x[6];
    v->r[VR_ay_trailer_mps2] = trailer_ay(x, q, d, &v->m.p);
    v->r[VR_alpha1_rad] = ax.alpha1; v->r[VR_alpha2_rad] = ax.alpha2;
    v->r[VR_alpha3_rad] = ax.alpha3;
    v->r[VR_fy1_n] = ax.Fy1; v->r[VR_fy2_n] = ax.Fy2; v->r[VR_fy3_n] = ax.Fy3;
    v->r[VR_traction_n] = traction;
}

static int tyre_params(Values *v, char *msg) {
    VehicleParams *p = &v->m.p;
    const char *tyre = v->s[VR_tyre];
    if (strcmp(tyre, "linear") != 0 && strcmp(tyre, "magic") != 0) {
        snprintf(msg, MSG_LEN, "invalid parameters: tyre = '%s': use one of ['linear', 'magic']",
                 tyre);
        return 1;
    }
    p->magic = strcmp(tyre, "magic") == 0;
    p->mu = v->r[VR_mu]; p->tyre_C = v->r[VR_tyre_C]; p->tyre_E = v->r[VR_tyre_E];
    axle_loads(p);
    if (!p->magic) return 0;
    if (!(p->mu > 0) || !(p->tyre_C > 0) || !(p->tyre_E <= 1)) {
        snprintf(msg, MSG_LEN, "invalid parameters: magic tyre: need mu > 0, tyre_C > 0, "
                 "tyre_E <= 1 (mu = %g, tyre_C = %g, tyre_E = %g)", p->mu, p->tyre_C, p->tyre_E);
        return 1;
    }
    if (!(p->Fz[0] > 0 && p->Fz[1] > 0 && p->Fz[2] > 0)) {
        snprintf(msg, MSG_LEN, "invalid parameters: magic tyre: an axle carries no load "
                 "(%g, %g, %g N); check a_F, b_F, d, a_R, l_R", p->Fz[0], p->Fz[1], p->Fz[2]);
        return 1;
    }
    return 0;
}

static int build_params(Values *v, char *msg) {
    VehicleParams *p = &v->m.p;
    int lc = -1;
    for (int k = 0; k < N_LOAD_CASES; k++)
        if (strcmp(v->s[VR_load_case], LOAD_CASE_NAMES[k]) == 0) lc = k;
    if (lc < 0) {
        snprintf(msg, MSG_LEN, "invalid parameters: unknown load case '%s'; valid: %s",
                 v->s[VR_load_case], LOAD_CASE_LIST);
        return 1;
    }
    /* masses and inertias come from the load case unless given (0 = from load_case) */
    double *given[4] = {&v->r[VR_m_F_kg], &v->r[VR_m_R_kg], &v->r[VR_J_F_kgm2], &v->r[VR_J_R_kgm2]};
    double *field[4] = {&p->m_F, &p->m_R, &p->J_F, &p->J_R};
    for (int k = 0; k < 4; k++) *field[k] = *given[k] == 0.0 ? LOAD_CASE_MASSES[lc][k] : *given[k];
    p->a_F = v->r[VR_a_F_m]; p->b_F = v->r[VR_b_F_m]; p->d = v->r[VR_d_m];
    p->l_R = v->r[VR_l_R_m]; p->a_R = v->r[VR_a_R_m]; p->C1 = v->r[VR_C1_n_per_rad];
    p->C2 = v->r[VR_C2_n_per_rad]; p->C3 = v->r[VR_C3_n_per_rad]; p->S = v->r[VR_S_m2];
    p->Cx = v->r[VR_Cx]; p->rho_air = v->r[VR_rho_air_kgpm3];
    const char *pos[13] = {"m_F", "m_R", "J_F", "J_R", "a_F", "b_F", "d", "l_R", "C1", "C2",
                           "C3", "S", "rho_air"};
    double pv[13] = {p->m_F, p->m_R, p->J_F, p->J_R, p->a_F, p->b_F, p->d, p->l_R, p->C1, p->C2,
                     p->C3, p->S, p->rho_air};
    for (int k = 0; k < 13; k++)
        if (!(pv[k] > 0)) {
            snprintf(msg, MSG_LEN, "invalid parameters: %s = %g must be > 0", pos[k], pv[k]);
            return 1;
        }
    if (!(p->a_R >= 0) || !(p->Cx >= 0) || p->a_R > p->l_R * (1 + 1e-12)) {
        snprintf(msg, MSG_LEN, "invalid parameters: need 0 <= a_R <= l_R and Cx >= 0 "
                 "(a_R = %g, l_R = %g, Cx = %g)", p->a_R, p->l_R, p->Cx);
        return 1;
    }
    return tyre_params(v, msg);
}

int model_initialize(Values *v, char *msg) {
    if (build_params(v, msg)) return 1;
    if (!(v->r[VR_speed0_mps] > MIN_SPEED_MPS)) {
        snprintf(msg, MSG_LEN, "invalid parameters: speed0_mps = %g m/s must be > %g m/s (the "
                 "slip angles divide by the forward speed)", v->r[VR_speed0_mps], MIN_SPEED_MPS);
        return 1;
    }
    if (!(v->r[VR_max_substep_s] > 0)) {
        snprintf(msg, MSG_LEN, "invalid parameters: max_substep_s = %g must be > 0",
                 v->r[VR_max_substep_s]);
        return 1;
    }
    if (!(0 < v->r[VR_theta_limit_deg] && v->r[VR_theta_limit_deg] <= 180)) {
        snprintf(msg, MSG_LEN, "invalid parameters: theta_limit_deg = %g must be in (0, 180]",
                 v->r[VR_theta_limit_deg]);
        return 1;
    }
    double x0[8] = {0.0, 0.0, 0.0, v->r[VR_theta0_rad], v->r[VR_speed0_mps], 0.0, 0.0, 0.0};
    memcpy(v->m.x, x0, sizeof x0);
    v->m.has_pose = 0;
    publish(v);
    return 0;
}

int model_step(Values *v, double t, double h_comm, char *msg) {
    Inputs in = inputs(v);
    (void)t;
    if (!isfinite(in.steer) || !isfinite(in.torque) || !isfinite(in.gust)) {
        snprintf(msg, MSG_LEN, "non-finite input (%g, %g, %g)", in.steer, in.torque, in.gust);
        return 1;
    }
    double ratio = ceil(h_comm / v->r[VR_max_substep_s] - 1e-9);
    int n = ratio > 1 ? (int)ratio : 1;
    double h = h_comm / n, x[8];
    memcpy(x, v->m.x, sizeof x);
    for (int k = 0; k < n; k++)
        rk4(x, pose_at(&v->m, x, in.steer), in, &v->m.p, h, v->i[VR_held_speed] != 0);
    for (int k = 0; k < 8; k++)
        if (!isfinite(x[k])) {
            snprintf(msg, MSG_LEN, "state became non-finite");
            return 1;
        }
    if (fabs(x[3]) > v->r[VR_theta_limit_deg] * (BUSCOSIM_PI / 180.0)) {
        snprintf(msg, MSG_LEN, "jackknifed: |theta| = %.1f deg beyond theta_limit_deg = %g",
                 fabs(x[3]) * (180.0 / BUSCOSIM_PI), v->r[VR_theta_limit_deg]);
        return 2;                 /* a result, not a failure: the master ends the run */
    }
    if (!(x[4] > MIN_SPEED_MPS)) {
        snprintf(msg, MSG_LEN, "speed %.3g m/s fell below %g m/s", x[4], MIN_SPEED_MPS);
        return 1;
    }
    memcpy(v->m.x, x, sizeof x);
    publish(v);
    return 0;
}
