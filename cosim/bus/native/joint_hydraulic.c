/* Hydraulic articulation joint: the C port of joint_model (components, geometry, circuit,
 * BDF2 with simplified Newton, HydraulicJoint.step), written with the same operations in
 * the same order so that it reproduces the Python model to round-off. The design's
 * structure comes from config.h, its values from the FMU parameters. M resists: M ~ c s + k θ. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "joint_common.h"

#define P_ATM 101325.0
#define BAR 1e5
#define REF_TEMPERATURE_K 313.15
#define RAD(x) ((x) * (BUSCOSIM_PI / 180.0))

/* ------------------------------------------------------------------ components */
static double smoothstep(double x) {
    if (x <= 0.0) return 0.0;
    if (x >= 1.0) return 1.0;
    return x * x * (3.0 - 2.0 * x);
}

static double oil_density(double t_k) { return 870.0 / (1.0 + 7.7e-4 * (t_k - 273.15)); }

static double oil_viscosity(double t_k) {      /* dynamic [Pa s], Walther law */
    double nu_cst = pow(10.0, pow(10.0, 9.32 - 3.65 * log10(t_k))) - 0.7;
    return oil_density(t_k) * (nu_cst * 1e-6);
}

static double orifice(double dp, double area, double rho) {
    if (area <= 0.0) return 0.0;
    return 0.7 * area * sqrt(2.0 / rho) * dp / pow(dp * dp + pow(0.5e5, 2), 0.25);
}

static double relief_flow(double dp, const double *r, double rho, int two_way) {
    double lam = smoothstep(((two_way ? fabs(dp) : dp) - r[0]) / (r[1] - r[0]));
    return lam > 0.0 ? orifice(dp, lam * r[2], rho) : 0.0;
}

static double check_flow(double dp, const double *c, double rho) {
    double lam = smoothstep((dp - c[0]) / (c[1] - c[0]));
    return lam > 0.0 ? orifice(dp, lam * c[2], rho) : 0.0;
}

static double acc_pressure(double v_gas, const double *a) {
    double v_pre = a[0], p_ch = a[2];
    double v_gc = v_pre * a[1] / p_ch;
    double vg = v_gas > 1e-3 * v_pre ? v_gas : 1e-3 * v_pre;
    double p = p_ch * pow(v_gc / vg, a[3]);
    if (v_gas > v_pre) p -= 1e12 * (v_gas - v_pre);
    else if (v_gas < 0.05 * v_pre) p += 1e12 * (0.05 * v_pre - v_gas);
    return p;
}

static double seal_friction(double s, double h_l, double h_r, double px, double py,
                            const double *f) {
    double f_c = f[0] + f[1] * (px + py - 2.0 * P_ATM), m = 0.0, hs[2] = {h_l, h_r};
    for (int k = 0; k < 2; k++) {
        double ldot = hs[k] * s;
        double force = (f_c != 0.0 ? f_c * tanh(ldot / f[3]) : 0.0) + f[2] * ldot;
        m += force * hs[k];
    }
    return m;
}

static double end_stop(double theta, double s, const double *st, double *elastic) {
    double pen = fabs(theta) - st[0];
    *elastic = 0.0;
    if (pen <= 0.0) return 0.0;
    double sg = theta > 0 ? 1.0 : -1.0, spring = st[1] * pen, damp = st[2] * s * sg;
    damp = (spring < damp ? spring : damp);          /* min(spring, damp) */
    damp = (damp > -spring ? damp : -spring);        /* max(-spring, .)  */
    *elastic = sg * spring;
    return sg * (spring + damp);
}

/* ------------------------------------------------------------------ geometry */
static void length_and_arm(const double *r, double sigma, double c, double s, double *len,
                           double *arm) {
    double xa = r[VR_geometry_x_a_m], ya = r[VR_geometry_y_a_m];
    double xb = r[VR_geometry_x_b_m], yb = r[VR_geometry_y_b_m];
    double bx = xb * c - sigma * yb * s, by = xb * s + sigma * yb * c;
    double dx = xa - bx, dy = sigma * ya - by;
    *len = hypot(dx, dy);
    double dbx = -xb * s - sigma * yb * c, dby = xb * c - sigma * yb * s;
    *arm = -(dx * dbx + dy * dby) / *len;
}

static Kinematics kinematics(const double *r, double theta) {
    Kinematics k;
    double c = cos(theta), s = sin(theta), bore = r[VR_geometry_bore_m];
    length_and_arm(r, 1.0, c, s, &k.l_l, &k.h_l);
    length_and_arm(r, -1.0, c, s, &k.l_r, &k.h_r);
    double ac = BUSCOSIM_PI / 4 * pow(bore, 2);
    double ar = BUSCOSIM_PI / 4 * (pow(bore, 2) - pow(r[VR_geometry_rod_m], 2));
    double lmin = r[VR_geometry_l_min_m], lmax = lmin + r[VR_geometry_stroke_m];
    double dead = r[VR_geometry_dead_volume_m3], hose = r[VR_geometry_hose_volume_m3];
    double cap_l = ac * (0.0 > k.l_l - lmin ? 0.0 : k.l_l - lmin) + dead;
    double cap_r = ac * (0.0 > k.l_r - lmin ? 0.0 : k.l_r - lmin) + dead;
    double rod_l = ar * (0.0 > lmax - k.l_l ? 0.0 : lmax - k.l_l) + dead;
    double rod_r = ar * (0.0 > lmax - k.l_r ? 0.0 : lmax - k.l_r) + dead;
    k.v_x = cap_l + rod_r + hose;
    k.v_y = rod_l + cap_r + hose;
    k.d_x = ac * k.h_l - ar * k.h_r;
    k.d_y = -ar * k.h_l + ac * k.h_r;
    return k;
}

static Kinematics kinematics_cached(ModelData *m, const double *r, double theta) {
    if (!m->has_kin || theta != m->kin_theta) {
        m->kin = kinematics(r, theta);
        m->kin_theta = theta;
        m->has_kin = 1;
    }
    return m->kin;
}

/* ------------------------------------------------------------------ circuit */
static double gain(const double *sched, double theta) {
    if (sched[0] == 1.0) return 1.0;
    return 1.0 + (sched[0] - 1.0) * smoothstep((fabs(theta) - sched[1]) / (sched[2] - sched[1]));
}

static double valve_command(const ModelData *m, double theta, double speed) {
    const double *pv = m->prop;
    double v_kmh = speed * 3.6, sched[3] = {pv[4], pv[5], pv[6]};
    double c_cmd = (pv[0] + (pv[1] - pv[0]) * smoothstep((v_kmh - pv[2]) / (pv[3] - pv[2])))
        * gain(sched, theta);
    double g = pow(m->d0, 2) / c_cmd - m->bleed_per_line / 2;
    return 1e-13 > g ? 1e-13 : g;
}

static void node_pressures(const ModelData *m, const double *x, double *p) {
    p[0] = x[0];
    p[1] = x[1];
    for (int i = 0; i < N_ACC; i++) p[2 + i] = acc_pressure(x[2 + i], m->acc[i]);
}

static void compile_circuit(ModelData *m, const double *r) {
    double t_k = r[VR_temperature_c] + 273.15, sc = r[VR_friction_scale], bleed = 0.0;
    m->temperature_k = t_k;
    m->rho = oil_density(t_k);
    m->visc_scale = oil_viscosity(REF_TEMPERATURE_K) / oil_viscosity(t_k);
    m->p_charge = P_ATM + r[VR_charge_pressure_bar] * BAR;
    Kinematics k0 = kinematics(r, 0.0);
    m->d0 = k0.d_x;
    m->hose_fraction = r[VR_geometry_hose_volume_m3] / k0.v_x;
    for (int i = 0; i < N_ACC; i++) {
        int b = ACC_VR[i];
        double charge = ACC_VR_CHARGE[i] >= 0 ? r[ACC_VR_CHARGE[i]] : r[VR_charge_pressure_bar];
        m->acc[i][0] = r[b] * 1e-3;
        m->acc[i][1] = P_ATM + r[b + 1] * BAR;
        m->acc[i][2] = P_ATM + charge * BAR;
        m->acc[i][3] = r[b + 2];
    }
    for (int i = 0; i < N_LAM; i++)
        if (LAM_BLEED[i]) bleed += r[LAM_VR[i]];
    m->bleed_per_line = bleed * m->visc_scale;
    for (int i = 0; i < N_LAM; i++) {
        int b = LAM_VR[i];
        double g0 = LAM_DAMPING[i] ? pow(m->d0, 2) / r[b] - bleed / 2 : r[b];
        m->lam_g0[i] = g0 * m->visc_scale;
        m->lam_sched[i][0] = r[b + 1];
        m->lam_sched[i][1] = RAD(r[b + 2]);
        m->lam_sched[i][2] = RAD(r[b + 3]);
    }
    for (int i = 0; i < N_RELIEF; i++) {
        int b = RELIEF_VR[i];
        m->relief[i][0] = r[b] * BAR; m->relief[i][1] = r[b + 1] * BAR;
        m->relief[i][2] = r[b + 2] * 1e-6;
    }
    for (int i = 0; i < N_CHECK; i++) {
        int b = CHECK_VR[i];
        m->check[i][0] = r[b] * BAR; m->check[i][1] = r[b + 1] * BAR;
        m->check[i][2] = r[b + 2] * 1e-6;
    }
    if (HAS_SHUTTLE) {
        m->shuttle[0] = r[SHUTTLE_VR];
        m->shuttle[1] = r[SHUTTLE_VR + 1] * BAR;
        m->shuttle[2] = r[SHUTTLE_VR + 2] * BAR;
    }
    if (HAS_PROP) {
        for (int j = 0; j < 5; j++) m->prop[j] = r[PROP_VR + j];
        m->prop[5] = RAD(r[PROP_VR + 5]);
        m->prop[6] = RAD(r[PROP_VR + 6]);
        m->prop[7] = r[PROP_VR + 7];
    }
    m->friction[0] = sc * r[VR_friction_preload_n];
    m->friction[1] = sc * r[VR_friction_pressure_coeff_n_per_pa];
    m->friction[2] = sc * r[VR_friction_viscous_ns_per_m];
    m->friction[3] = r[VR_friction_coulomb_velocity_mps];
    m->stop[0] = r[VR_geometry_theta_stop_rad];
    m->stop[1] = r[VR_end_stop_stiffness_nm_per_rad];
    m->stop[2] = r[VR_end_stop_damping_nms_per_rad];
    m->k_mech = r[VR_k_mech_nm_per_rad];
    double air = r[VR_fluid_air_fraction], n_air = r[VR_fluid_air_polytropic_index];
    m->beta[0] = 8.4e9 * exp(-0.0058 * t_k);
    m->beta[1] = air / (1.0 - air);
    m->beta[2] = 1.0 / n_air;
    m->beta[3] = n_air;
    m->beta[4] = m->hose_fraction / r[VR_fluid_hose_bulk_modulus_pa];
}

static void trim_state(ModelData *m, const double *r, double speed, double theta0, double *x) {
    x[0] = x[1] = m->p_charge;
    for (int i = 0; i < N_ACC; i++) x[2 + i] = m->acc[i][0] * m->acc[i][1] / m->acc[i][2];
    if (HAS_PROP) x[NS - 1] = valve_command(m, 0.0, speed);
    if (theta0 != 0.0) {
        Kinematics k0 = kinematics(r, 0.0), k1 = kinematics(r, theta0);
        double dv[2] = {k1.v_x - k0.v_x, k1.v_y - k0.v_y};
        int priv[2] = {PRIV_ACC_X, PRIV_ACC_Y};
        for (int line = 0; line < 2; line++) {
            if (priv[line] < 0) continue;
            x[2 + priv[line]] -= dv[line];
            x[line] = acc_pressure(x[2 + priv[line]], m->acc[priv[line]]);
        }
    }
}

typedef struct { double torque, px, py, power; } Out;

static Out outputs_at(ModelData *m, const double *r, const double *p, double theta,
                      double s, double diss) {
    Kinematics k = kinematics_cached(m, r, theta);
    Out o;
    double elastic;
    double m_h = -(p[0] - P_ATM) * k.d_x - (p[1] - P_ATM) * k.d_y;
    double m_f = seal_friction(s, k.h_l, k.h_r, p[0], p[1], m->friction);
    double m_s = end_stop(theta, s, m->stop, &elastic);
    o.torque = m_h + m_f + m_s + m->k_mech * theta;
    o.px = p[0];
    o.py = p[1];
    o.power = diss + m_f * s + (m_s - elastic) * s;
    return o;
}

/* dx/dt (Circuit.rhs); sets flow_power_w like the Python model does */
static void rhs(ModelData *m, const double *r, const double *x, double theta, double s,
                double speed, double *dx) {
    Kinematics kin = kinematics_cached(m, r, theta);
    double p[NN], q[NN], diss = 0.0;
    node_pressures(m, x, p);
    for (int i = 0; i < NN; i++) q[i] = 0.0;
    for (int i = 0; i < N_LAM; i++) {
        int a = LAM_A[i], b = LAM_B[i];
        double dp = p[a] - p[b], flow = m->lam_g0[i] / gain(m->lam_sched[i], theta) * dp;
        q[a] -= flow; q[b] += flow; diss += flow * dp;
    }
    for (int i = 0; i < N_RELIEF; i++) {
        int a = RELIEF_A[i], b = RELIEF_B[i];
        double dp = p[a] - p[b], flow = relief_flow(dp, m->relief[i], m->rho, RELIEF_TWO_WAY[i]);
        q[a] -= flow; q[b] += flow; diss += flow * dp;
    }
    for (int i = 0; i < N_CHECK; i++) {
        int a = CHECK_A[i], b = CHECK_B[i];
        double dp = p[a] - p[b], flow = check_flow(dp, m->check[i], m->rho);
        q[a] -= flow; q[b] += flow; diss += flow * dp;
    }
    if (HAS_SHUTTLE) {
        int z = SHUTTLE_Z > 0 ? SHUTTLE_Z : 0;
        double span = m->shuttle[2] - m->shuttle[1];
        double w_x = smoothstep((p[1] - p[0] - m->shuttle[1]) / span);
        double w_y = smoothstep((p[0] - p[1] - m->shuttle[1]) / span);
        double qx = w_x * m->shuttle[0] * (p[z] - p[0]), qy = w_y * m->shuttle[0] * (p[z] - p[1]);
        q[z] -= qx + qy; q[0] += qx; q[1] += qy;
        diss += qx * (p[z] - p[0]) + qy * (p[z] - p[1]);
    }
    if (HAS_PROP) {
        int a = PROP_A > 0 ? PROP_A : 0, b = PROP_B > 0 ? PROP_B : 0;
        double dp = p[a] - p[b], flow = x[NS - 1] * dp;
        q[a] -= flow; q[b] += flow; diss += flow * dp;
        dx[NS - 1] = (valve_command(m, theta, speed) - x[NS - 1]) / m->prop[7];
    }
    const double vol[2] = {kin.v_x, kin.v_y}, disp[2] = {kin.d_x, kin.d_y}, *bc = m->beta;
    for (int line = 0; line < 2; line++) {
        double pl = p[line] > 2e3 ? p[line] : 2e3;
        double beta_l = bc[0] + 11.9 * (pl - P_ATM);
        /* pow(x, 1.0) is x exactly: the isothermal air of every shipped design skips pow */
        double eps = bc[1] * (bc[2] == 1.0 ? P_ATM / pl : pow(P_ATM / pl, bc[2]));
        double beta = 1.0 / ((1.0 + eps * beta_l / (bc[3] * pl)) / (beta_l * (1.0 + eps)) + bc[4]);
        dx[line] = beta / vol[line] * (q[line] - disp[line] * s);
    }
    for (int i = 0; i < N_ACC; i++) dx[2 + i] = -q[2 + i];
    m->flow_power_w = diss;
}

static Out outputs_full(ModelData *m, const double *r, const double *x, double theta, double s,
                        double speed) {
    double dx[NS], p[NN];
    rhs(m, r, x, theta, s, speed, dx);
    node_pressures(m, x, p);
    return outputs_at(m, r, p, theta, s, m->flow_power_w);
}

/* ------------------------------------------------------------------ BDF2 + simplified Newton */
typedef struct {               /* the rhs with inputs at one time τ of the step's input path */
    ModelData *m;
    const double *r;
    double theta, s, speed;
} Rhs;

static const double ATOL_P = 0.01, ATOL_V = 1e-11, ATOL_G = 1e-17, RTOL = 1e-10;
#define MAX_SPLIT_LEVELS 6

static double atol_of(int i) { return i < 2 ? ATOL_P : (i < 2 + N_ACC ? ATOL_V : ATOL_G); }
static double typical_of(int i) { return i < 2 ? 1e5 : (i < 2 + N_ACC ? 1e-4 : 1e-10); }

static void f_eval(const Rhs *f, const double *x, double *dx) {
    rhs(f->m, f->r, x, f->theta, f->s, f->speed, dx);
}

static void jacobian(ModelData *m, const Rhs *f, const double *x) {
    double f0[NS], fp[NS], xp[NS];
    f_eval(f, x, f0);
    for (int j = 0; j < NS; j++) {
        double ax = fabs(x[j]), t = typical_of(j);
        double d = 1e-7 * (t > ax ? t : ax);
        memcpy(xp, x, sizeof xp);
        xp[j] += d;
        f_eval(f, xp, fp);
        for (int i = 0; i < NS; i++) m->jac[i][j] = (fp[i] - f0[i]) / d;
    }
}

/* W = (I - gh J)^-1 by Gauss-Jordan elimination with partial pivoting; 1 if singular */
static int invert(ModelData *m, double gh) {
    double a[NS][2 * NS];
    for (int i = 0; i < NS; i++)
        for (int j = 0; j < NS; j++) {
            a[i][j] = (i == j ? 1.0 : 0.0) - gh * m->jac[i][j];
            a[i][NS + j] = i == j ? 1.0 : 0.0;
        }
    for (int col = 0; col < NS; col++) {
        int piv = col;
        for (int i = col + 1; i < NS; i++) if (fabs(a[i][col]) > fabs(a[piv][col])) piv = i;
        if (a[piv][col] == 0.0 || !isfinite(a[piv][col])) return 1;
        if (piv != col)
            for (int j = 0; j < 2 * NS; j++) { double t = a[col][j]; a[col][j] = a[piv][j]; a[piv][j] = t; }
        double inv = 1.0 / a[col][col];
        for (int j = 0; j < 2 * NS; j++) a[col][j] *= inv;
        for (int i = 0; i < NS; i++) {
            if (i == col || a[i][col] == 0.0) continue;
            double fct = a[i][col];
            for (int j = 0; j < 2 * NS; j++) a[i][j] -= fct * a[col][j];
        }
    }
    for (int i = 0; i < NS; i++)
        for (int j = 0; j < NS; j++) m->w[i][j] = a[i][NS + j];
    return 0;
}

/* Newton iterations from x (in place); 1 if converged */
static int iterate(ModelData *m, const Rhs *f, const double *base, double gh, double *x) {
    double prev = INFINITY, fx[NS], r[NS];
    for (int it = 0; it < 10; it++) {
        f_eval(f, x, fx);
        for (int i = 0; i < NS; i++) r[i] = x[i] - base[i] - gh * fx[i];
        double norm = 0.0;
        for (int i = 0; i < NS; i++) {
            double dxi = 0.0;
            for (int j = 0; j < NS; j++) dxi -= m->w[i][j] * r[j];
            double xi = x[i] + dxi;
            x[i] = xi;
            double e = (dxi > 0 ? dxi : -dxi) / (atol_of(i) + RTOL * (xi > 0 ? xi : -xi));
            if (e > norm) norm = e;
        }
        if (norm != norm || norm == INFINITY) return 0;
        if (!(x[0] > 0) || !(x[1] > 0)) return 0;
        if (norm <= 1.0) return 1;
        if (it > 0 && norm > 0.5 * prev) return 0;    /* too slow: refresh the Jacobian */
        prev = norm;
    }
    return 0;
}

static int newton(ModelData *m, const Rhs *f, const double *base, double gh, const double *x0,
                  double *out) {
    for (int attempt = 0; attempt < 2; attempt++) {
        if (!m->has_jac || attempt == 1) {
            jacobian(m, f, x0);
            m->has_jac = 1;
            m->has_w = 0;
        }
        if (!m->has_w || m->gh != gh) {
            if (invert(m, gh)) return 0;
            m->gh = gh;
            m->has_w = 1;
        }
        memcpy(out, x0, sizeof(double) * NS);
        if (iterate(m, f, base, gh, out)) return 1;
    }
    return 0;
}

typedef struct {                /* the input path of one communication step */
    double theta, s, a, mismatch, dt, speed;
} Path;

static Rhs rhs_at(ModelData *m, const double *r, const Path *p, double tau) {
    Rhs f = {m, r, p->theta + p->s * tau + 0.5 * p->a * tau * tau - p->mismatch * (p->dt - tau),
             p->s + p->a * tau + p->mismatch, p->speed};
    return f;
}

static int split(ModelData *m, const double *r, const Path *p, double tau0, double h, int level,
                 char *msg) {
    if (level > MAX_SPLIT_LEVELS) {
        snprintf(msg, MSG_LEN, "Newton failed at tau = %.6g s with h = %.3g s after %d step "
                 "splittings", tau0, h, MAX_SPLIT_LEVELS);
        return 1;
    }
    double half = h / 2, x_new[NS];
    for (int k = 0; k < 2; k++) {
        double tau = tau0 + k * half;
        Rhs f = rhs_at(m, r, p, tau + half);
        if (!newton(m, &f, m->x, half, m->x, x_new)) {
            if (split(m, r, p, tau, half, level + 1, msg)) return 1;
        } else {
            memcpy(m->x, x_new, sizeof x_new);
        }
    }
    m->has_prev = 0;
    m->h_prev = 0.0;
    return 0;
}

static int advance(ModelData *m, const double *r, const Path *p, double tau0, double h,
                   char *msg) {
    Rhs f = rhs_at(m, r, p, tau0 + h);
    double gamma = 1.0, base[NS], guess[NS], x_new[NS];
    int bdf2 = m->has_prev && m->h_prev > 0;
    if (!bdf2) {
        memcpy(base, m->x, sizeof base);
        memcpy(guess, m->x, sizeof guess);
    } else {
        double w = h / m->h_prev;
        gamma = (1 + w) / (1 + 2 * w);
        double c1 = pow(1 + w, 2) / (1 + 2 * w), c2 = w * w / (1 + 2 * w);
        for (int i = 0; i < NS; i++) {
            base[i] = c1 * m->x[i] - c2 * m->x_prev[i];
            guess[i] = m->x[i] + w * (m->x[i] - m->x_prev[i]);
        }
    }
    int ok = newton(m, &f, base, gamma * h, guess, x_new);
    if (!ok && bdf2) ok = newton(m, &f, base, gamma * h, m->x, x_new);
    if (!ok) return split(m, r, p, tau0, h, 1, msg);
    memcpy(m->x_prev, m->x, sizeof m->x_prev);
    memcpy(m->x, x_new, sizeof x_new);
    m->has_prev = 1;
    m->h_prev = h;
    return 0;
}

/* ------------------------------------------------------------------ FMU model interface */
int model_initialize(Values *v, char *msg) {
    ModelData *m = &v->m;
    double *r = v->r;
    if (!(r[VR_max_substep_s] > 0)) {
        snprintf(msg, MSG_LEN, "invalid parameters: max_substep_s = %g must be > 0",
                 r[VR_max_substep_s]);
        return 1;
    }
    if (v->i[VR_input_order] != 1 && v->i[VR_input_order] != 2) {
        snprintf(msg, MSG_LEN, "invalid parameters: input_order = %d must be 1 or 2",
                 v->i[VR_input_order]);
        return 1;
    }
    memset(m, 0, sizeof *m);
    compile_circuit(m, r);
    m->max_substep = r[VR_max_substep_s];
    m->input_order = v->i[VR_input_order];
    trim_state(m, r, r[VR_speed_mps], r[VR_theta_rad], m->x);
    Out o = outputs_full(m, r, m->x, r[VR_theta_rad], r[VR_theta_dot_radps], r[VR_speed_mps]);
    return joint_publish(v, o.torque, o.px, o.py, o.power, 0.0, 0.0, msg);
}

int model_step(Values *v, double t, double dt, char *msg) {
    ModelData *m = &v->m;
    const double *r = v->r;
    double theta = r[VR_theta_rad], s = r[VR_theta_dot_radps], speed = r[VR_speed_mps];
    if (joint_check_inputs(theta, s, speed, dt, msg)) return 1;
    double ratio = ceil(dt / m->max_substep - 1e-9);
    int n = ratio > 1 ? (int)ratio : 1;
    double h = dt / n, th_start = m->has_theta_int ? m->theta_int : theta, a = 0.0;
    if (m->input_order == 2 && m->has_s_prev) a = (s - m->s_prev) / m->dt_prev;
    Path p = {theta, s, a, (theta - th_start) / dt, dt, speed};
    double p_start;
    if (m->has_theta_int) {
        p_start = m->last_power;
    } else {
        Rhs f0 = rhs_at(m, r, &p, 0.0);
        p_start = outputs_full(m, r, m->x, th_start, f0.s, speed).power;
    }
    Out o = {0.0, 0.0, 0.0, 0.0};
    for (int i = 0; i < n; i++) {
        if (advance(m, r, &p, i * h, h, msg)) return 1;
        Rhs fe = rhs_at(m, r, &p, (i + 1) * h);
        double pn[NN];
        node_pressures(m, m->x, pn);
        o = outputs_at(m, r, pn, fe.theta, fe.s, m->flow_power_w);
        m->energy += 0.5 * h * (p_start + o.power);
        p_start = o.power;
    }
    m->theta_int = rhs_at(m, r, &p, dt).theta;
    m->has_theta_int = 1;
    m->s_prev = s;
    m->dt_prev = dt;
    m->has_s_prev = 1;
    m->last_power = o.power;
    return joint_publish(v, o.torque, o.px, o.py, o.power, m->energy, t + dt, msg);
}

#ifdef BUSCOSIM_MODEL_EXCHANGE
/* ------------------------------------------------------------------ Model Exchange
 * The same circuit for an integrator outside the FMU: the states are the circuit's (p_X,
 * p_Y, gas volumes, valve conductance) and the dissipated energy (its derivative the
 * dissipated power); the inputs θ, θ̇ and the speed hold as set. */
void model_me_start(Values *v) {
    for (int i = 0; i < NS; i++) v->r[VR_STATE0 + i] = v->m.x[i];
    v->r[VR_STATE0 + NS] = 0.0;
}

void model_set_states(Values *v, const double *x) {
    for (int i = 0; i < N_STATES; i++) v->r[VR_STATE0 + i] = x[i];
}

void model_nominals(double *x) {
    for (int i = 0; i < NS; i++) x[i] = typical_of(i);
    x[NS] = 1.0;
}

int model_derivatives(Values *v, double *dx, char *msg) {
    ModelData *m = &v->m;
    double *r = v->r, theta = r[VR_theta_rad], s = r[VR_theta_dot_radps], pn[NN];
    if (joint_check_inputs(theta, s, r[VR_speed_mps], 1.0, msg)) return 1;
    const double *x = &r[VR_STATE0];
    rhs(m, r, x, theta, s, r[VR_speed_mps], dx);
    node_pressures(m, x, pn);
    dx[NS] = outputs_at(m, r, pn, theta, s, m->flow_power_w).power;
    for (int i = 0; i < N_STATES; i++) {
        if (!isfinite(dx[i])) {
            snprintf(msg, MSG_LEN, "non-finite derivative of state %d", i);
            return 1;
        }
        r[VR_DER0 + i] = dx[i];
    }
    return 0;
}

int model_me_outputs(Values *v, char *msg) {
    double *r = v->r, theta = r[VR_theta_rad], s = r[VR_theta_dot_radps];
    if (joint_check_inputs(theta, s, r[VR_speed_mps], 1.0, msg)) return 1;
    Out o = outputs_full(&v->m, r, &r[VR_STATE0], theta, s, r[VR_speed_mps]);
    return joint_publish(v, o.torque, o.px, o.py, o.power, r[VR_STATE0 + NS], 0.0, msg);
}
#endif
