/* ballbot.model._core — the compiled fast path of the standalone model and its closed loops.
 *
 * The same equations as model/spatial.py, controllers.py, references.py and simulation.py
 * (the straightforward reference implementation), arranged for speed:
 *
 *  - M U = N of thesis (3.35)/(3.44)/(3.52) is not assembled as the 25/26-unknown system. The
 *    momentum, force and acceleration unknowns are eliminated by substitution (they enter
 *    linearly with identity or 1/m blocks), leaving the 6 angular accelerations (ω̇_b, ω̇_r)
 *    plus the compensator torques (τ_rz, τ_bz) and, for inverse dynamics, the input torques:
 *    a 6–10 unknown system solved by Gaussian elimination with partial pivoting. The
 *    substitution is exact algebra, so the solution equals the big system's to round-off.
 *  - scipy's RK45 (Dormand–Prince 5(4), select_initial_step, the step-size controller, the
 *    dense output and brentq for the fall time) is reproduced operation by operation, so a
 *    closed-loop run takes the same steps as scipy's and its samples agree to round-off.
 *  - The MuJoCo closed loop runs the controller and calls mj_step (through a function pointer
 *    the Python side takes from MuJoCo's own shared library) without returning to Python.
 *
 * No Python object but buffers crosses this boundary: every configuration arrives as a flat
 * float64 "spec" array packed by model/fast.py, whose layout constants mirror the ones here.
 * tests/test_fast.py checks every entry point against the Python implementation.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define CORE_ABI 4 /* bumped with any change of a spec layout (fast.py checks it) */

/* ---------------------------------------------------------------------------------------- */
/* small vector algebra                                                                      */

static inline void cross(const double *a, const double *b, double *o) {
    double t0 = a[1] * b[2] - a[2] * b[1];
    double t1 = a[2] * b[0] - a[0] * b[2];
    double t2 = a[0] * b[1] - a[1] * b[0];
    o[0] = t0;
    o[1] = t1;
    o[2] = t2;
}

static inline double dot3(const double *a, const double *b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void normalize4(const double *q, double *o) {
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    o[0] = q[0] / n;
    o[1] = q[1] / n;
    o[2] = q[2] / n;
    o[3] = q[3] / n;
}

/* R(q), row-major: R v = q ∘ v ∘ q* (quaternion.to_matrix) */
static void to_matrix(const double *q, double *R) {
    double w = q[0], x = q[1], y = q[2], z = q[3];
    R[0] = 1 - 2 * (y * y + z * z);
    R[1] = 2 * (x * y - w * z);
    R[2] = 2 * (x * z + w * y);
    R[3] = 2 * (x * y + w * z);
    R[4] = 1 - 2 * (x * x + z * z);
    R[5] = 2 * (y * z - w * x);
    R[6] = 2 * (x * z - w * y);
    R[7] = 2 * (y * z + w * x);
    R[8] = 1 - 2 * (x * x + y * y);
}

static inline void matvec3(const double *A, const double *v, double *o) {
    double t0 = A[0] * v[0] + A[1] * v[1] + A[2] * v[2];
    double t1 = A[3] * v[0] + A[4] * v[1] + A[5] * v[2];
    double t2 = A[6] * v[0] + A[7] * v[1] + A[8] * v[2];
    o[0] = t0;
    o[1] = t1;
    o[2] = t2;
}

static inline void matTvec3(const double *A, const double *v, double *o) {
    double t0 = A[0] * v[0] + A[3] * v[1] + A[6] * v[2];
    double t1 = A[1] * v[0] + A[4] * v[1] + A[7] * v[2];
    double t2 = A[2] * v[0] + A[5] * v[1] + A[8] * v[2];
    o[0] = t0;
    o[1] = t1;
    o[2] = t2;
}

/* R A Rᵀ for a full 3×3 A */
static void rotate_full(const double *R, const double *A, double *out) {
    double T[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            T[3 * i + j] = R[3 * i] * A[j] + R[3 * i + 1] * A[3 + j] + R[3 * i + 2] * A[6 + j];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out[3 * i + j] =
                T[3 * i] * R[3 * j] + T[3 * i + 1] * R[3 * j + 1] + T[3 * i + 2] * R[3 * j + 2];
}

/* q̇ = ½ [0, w] ∘ q (quaternion.rate) */
static void quat_rate(const double *q, const double *w, double *o) {
    o[0] = 0.5 * (-w[0] * q[1] - w[1] * q[2] - w[2] * q[3]);
    o[1] = 0.5 * (w[0] * q[0] + w[1] * q[3] - w[2] * q[2]);
    o[2] = 0.5 * (w[1] * q[0] + w[2] * q[1] - w[0] * q[3]);
    o[3] = 0.5 * (w[2] * q[0] + w[0] * q[2] - w[1] * q[1]);
}

static void quat_product(const double *p, const double *q, double *o) {
    o[0] = p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3];
    o[1] = p[1] * q[0] + p[0] * q[1] + p[2] * q[3] - p[3] * q[2];
    o[2] = p[2] * q[0] + p[0] * q[2] + p[3] * q[1] - p[1] * q[3];
    o[3] = p[3] * q[0] + p[0] * q[3] + p[1] * q[2] - p[2] * q[1];
}

/* Python's float %: the result takes the sign of the divisor */
static inline double py_mod(double a, double b) {
    double r = fmod(a, b);
    if (r != 0.0 && ((r < 0.0) != (b < 0.0))) r += b;
    return r;
}

/* Gaussian elimination with partial pivoting; A (n×n, row-major) and b are overwritten, the
 * solution is left in b. Returns -1 for a singular or non-finite system. */
static int lu_solve(double *A, double *b, int n) {
    for (int k = 0; k < n; k++) {
        int p = k;
        double best = fabs(A[k * n + k]);
        for (int i = k + 1; i < n; i++) {
            double v = fabs(A[i * n + k]);
            if (v > best) {
                best = v;
                p = i;
            }
        }
        if (!(best > 0.0) || !isfinite(best)) return -1;
        if (p != k) {
            for (int j = 0; j < n; j++) {
                double t = A[k * n + j];
                A[k * n + j] = A[p * n + j];
                A[p * n + j] = t;
            }
            double t = b[k];
            b[k] = b[p];
            b[p] = t;
        }
        double piv = A[k * n + k];
        for (int i = k + 1; i < n; i++) {
            double f = A[i * n + k] / piv;
            if (f == 0.0) continue;
            for (int j = k + 1; j < n; j++) A[i * n + j] -= f * A[k * n + j];
            b[i] -= f * b[k];
        }
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (int j = i + 1; j < n; j++) s -= A[i * n + j] * b[j];
        b[i] = s / A[i * n + i];
        if (!isfinite(b[i])) return -1;
    }
    return 0;
}

/* ---------------------------------------------------------------------------------------- */
/* the model (spatial.py)                                                                    */

/* The model spec's Model, the kinematics' Kin, and the generated kinematics, solves, energy,
 * residuals and projection pieces (tools/codegen.py, from model/equations.py). */
#include "_generated.h"

typedef struct {
    double Pdot_b[3], Ldot_b[3], wdot_b[3], Pdot_r[3], Ldot_r[3], wdot_r[3], F_b[3], F_r[3];
    double tau_rz, tau_bz, tau_b[3];
} Sol;

/* SpatialModel.kinematics (model/equations.py) */
static void kinematics(const Model *m, const double *x, Kin *k) { gen_kinematics(m, x, k); }

/* Solve the model at kinematics k (model/equations.py's rows, reduced by tools/codegen.py).
 * Forward dynamics when target == NULL (input tau_b in B, z ignored for the IMD); inverse
 * dynamics (thesis (4.2)–(4.5)) otherwise: the n_in input torques become unknowns and
 * L̇_b,i = target_i is imposed. Returns -1 when singular or non-finite.
 *
 * U's layout (model/equations.py's unknowns): Ṗ_b, L̇_b, ω̇_b, Ṗ_r, L̇_r, ω̇_r, F_b, F_r (3
 * each), then τ_rz (ball yaw, IMD), τ_bz (IMD), τ_b (inverse, n_in). */
static int model_solve(const Model *m, const Kin *k, const double *tau_b, const double *target,
                       Sol *s) {
    double U[GEN_U_MAX];
    double tau3[3] = {0.0, 0.0, 0.0};
    int inverse = target != NULL, rc;
    if (!inverse) {
        tau3[0] = tau_b[0];
        tau3[1] = tau_b[1];
        tau3[2] = m->imd ? 0.0 : tau_b[2];
    }
    if (m->imd)
        rc = inverse ? gen_solve_imd_inverse(m, k, target, U) : gen_solve_imd(m, k, tau3, U);
    else if (m->ball_yaw)
        rc = inverse ? gen_solve_ball_yaw_inverse(m, k, target, U)
                     : gen_solve_ball_yaw(m, k, tau3, U);
    else
        rc = inverse ? gen_solve_free_inverse(m, k, target, U) : gen_solve_free(m, k, tau3, U);
    if (rc != 0) return -1;
    for (int i = 0; i < 3; i++) {
        s->Pdot_b[i] = U[GEN_U_Pdot_b + i];
        s->Ldot_b[i] = U[GEN_U_Ldot_b + i];
        s->wdot_b[i] = U[GEN_U_wdot_b + i];
        s->Pdot_r[i] = U[GEN_U_Pdot_r + i];
        s->Ldot_r[i] = U[GEN_U_Ldot_r + i];
        s->wdot_r[i] = U[GEN_U_wdot_r + i];
        s->F_b[i] = U[GEN_U_F_b + i];
        s->F_r[i] = U[GEN_U_F_r + i];
    }
    int c = GEN_U_BASE; /* then tau_rz, tau_bz, tau_b as the structure has them */
    s->tau_rz = m->ball_yaw ? U[c++] : 0.0;
    s->tau_bz = m->imd ? U[c++] : 0.0;
    if (inverse) {
        s->tau_b[0] = U[c];
        s->tau_b[1] = U[c + 1];
        s->tau_b[2] = m->n_in == 3 ? U[c + 2] : 0.0;
    } else {
        memcpy(s->tau_b, tau3, sizeof tau3);
    }
    return 0;
}

static void derivative_from(const Kin *k, const Sol *s, double *dx) {
    memcpy(dx + 0, k->v_b, 3 * sizeof(double));
    memcpy(dx + 3, s->Pdot_b, 3 * sizeof(double));
    quat_rate(k->q_b, k->w_b, dx + 6);
    memcpy(dx + 10, s->Ldot_b, 3 * sizeof(double));
    memcpy(dx + 13, k->v_r, 3 * sizeof(double));
    memcpy(dx + 16, s->Pdot_r, 3 * sizeof(double));
    quat_rate(k->q_r, k->w_r, dx + 19);
    memcpy(dx + 23, s->Ldot_r, 3 * sizeof(double));
}

/* SpatialModel.project: positions onto the joint and the ground keeping the horizontal COM,
 * velocities M-orthogonally onto {J v = 0}. Returns -1 when singular. */
static int model_project(const Model *m, const double *x_in, double *x) {
    if (x != x_in) memcpy(x, x_in, 26 * sizeof(double));
    normalize4(x + 6, x + 6);
    normalize4(x + 19, x + 19);
    Kin k;
    kinematics(m, x, &k);
    double M = m->m_b + m->m_r;
    double p_r[3];
    for (int i = 0; i < 3; i++) {
        double com = (m->m_b * x[i] + m->m_r * x[13 + i]) / M;
        p_r[i] = com - (m->m_b / M) * k.d[i];
    }
    p_r[2] = m->r;
    for (int i = 0; i < 3; i++) {
        x[13 + i] = p_r[i];
        x[i] = p_r[i] + k.d[i];
    }
    /* v = [v_b, ω_b, v_r, ω_r]; J: the velocity constraints (model/equations.py) */
    double v[12];
    memcpy(v, k.v_b, 3 * sizeof(double));
    memcpy(v + 3, k.w_b, 3 * sizeof(double));
    memcpy(v + 6, k.v_r, 3 * sizeof(double));
    memcpy(v + 9, k.w_r, 3 * sizeof(double));
    /* J, M⁻¹ Jᵀ, J M⁻¹ Jᵀ (generated) */
    double J[GEN_N_CONSTRAINTS_MAX * 12], MJt[12 * GEN_N_CONSTRAINTS_MAX];
    double A[GEN_N_CONSTRAINTS_MAX * GEN_N_CONSTRAINTS_MAX], lam[GEN_N_CONSTRAINTS_MAX];
    int nr = m->imd        ? GEN_N_CONSTRAINTS_imd
             : m->ball_yaw ? GEN_N_CONSTRAINTS_ball_yaw
                           : GEN_N_CONSTRAINTS_free;
    if (m->imd)
        gen_projection_imd(m, &k, J, MJt, A);
    else if (m->ball_yaw)
        gen_projection_ball_yaw(m, &k, J, MJt, A);
    else
        gen_projection_free(m, &k, J, MJt, A);
    for (int a = 0; a < nr; a++) {
        double s = 0.0;
        for (int j = 0; j < 12; j++) s += J[a * 12 + j] * v[j];
        lam[a] = s;
    }
    if (lu_solve(A, lam, nr) != 0) return -1;
    for (int j = 0; j < 12; j++) {
        double s = 0.0;
        for (int c = 0; c < nr; c++) s += MJt[j * nr + c] * lam[c];
        v[j] -= s;
    }
    double P[12];
    gen_momenta(m, &k, v, P);
    memcpy(x + 3, P, 3 * sizeof(double));
    memcpy(x + 10, P + 3, 3 * sizeof(double));
    memcpy(x + 16, P + 6, 3 * sizeof(double));
    memcpy(x + 23, P + 9, 3 * sizeof(double));
    return 0;
}

/* SpatialModel.consistent_state(q_b, w_b, w_r, ball_xy, q_r = identity) */
static int consistent_state(const Model *m, const double *q_b_in, const double *w_b,
                            const double *w_r, double bx, double by, double *x) {
    double q_b[4], d[3], v[12], t[3], P[12];
    Kin k; /* gen_momenta reads its rotation only */
    const double r_w[3] = {0.0, 0.0, -m->r};
    normalize4(q_b_in, q_b);
    to_matrix(q_b, k.R);
    for (int i = 0; i < 3; i++) d[i] = k.R[3 * i + 2] * m->l;
    const double p_r[3] = {bx, by, m->r};
    cross(r_w, w_r, v + 6); /* v_r, rolling (3.32) */
    cross(w_b, d, t);
    for (int i = 0; i < 3; i++) {
        v[i] = v[6 + i] + t[i]; /* v_b, the joint (3.21) */
        v[3 + i] = w_b[i];
        v[9 + i] = w_r[i];
    }
    gen_momenta(m, &k, v, P);
    for (int i = 0; i < 3; i++) {
        x[i] = p_r[i] + d[i];
        x[3 + i] = P[i];
        x[10 + i] = P[3 + i];
        x[13 + i] = p_r[i];
        x[16 + i] = P[6 + i];
        x[23 + i] = P[9 + i];
    }
    memcpy(x + 6, q_b, 4 * sizeof(double));
    x[19] = 1.0;
    x[20] = x[21] = x[22] = 0.0;
    return model_project(m, x, x);
}

/* SpatialModel.energy (model/equations.py) */
static double model_energy(const Model *m, const double *x, const Kin *k) {
    return gen_energy(m, x, k);
}

/* SpatialModel.residuals, in RESIDUAL_NAMES order (model/equations.py) */
static void model_residuals(const Model *m, const double *x, const Kin *k, double *out) {
    if (m->imd)
        gen_residuals_imd(m, x, k, out);
    else if (m->ball_yaw)
        gen_residuals_ball_yaw(m, x, k, out);
    else
        gen_residuals_free(m, x, k, out);
}

/* ---------------------------------------------------------------------------------------- */
/* references (references.py)                                                                */

/* reference spec: kind (0 circle, 1 line, 2 upright) amplitude period t_setup heading */
#define REF_SIZE 5

typedef struct {
    int kind;
    double A, T, t_setup, heading;
} Ref;

typedef struct {
    double theta[2], theta_dot[2], theta_ddot[2], psi;
} RefSample;

static void ref_parse(const double *p, Ref *r) {
    r->kind = (int)p[0];
    r->A = p[1];
    r->T = p[2];
    r->t_setup = p[3];
    r->heading = p[4];
}

static void ref_eval(const Ref *r, double t, RefSample *o) {
    memset(o, 0, sizeof *o);
    if (r->kind == 0) { /* CircleReference */
        double w = 2.0 * M_PI / r->T, a, a_dot;
        if (r->t_setup > 0.0 && t < r->t_setup) {
            a = r->A * t / r->t_setup;
            a_dot = r->A / r->t_setup;
        } else {
            a = r->A;
            a_dot = 0.0;
        }
        double s = sin(w * t), c = cos(w * t);
        o->theta[0] = a * s;
        o->theta[1] = a * c;
        o->theta_dot[0] = a_dot * s + a * w * c;
        o->theta_dot[1] = a_dot * c - a * w * s;
        o->theta_ddot[0] = 2 * a_dot * w * c - a * w * w * s;
        o->theta_ddot[1] = -2 * a_dot * w * s - a * w * w * c;
    } else if (r->kind == 1) { /* LineReference */
        double T = r->T;
        if (t < 0.0 || t >= T) return;
        double w = 2.0 * M_PI / T;
        double sign = t < 0.5 * T ? 1.0 : -1.0;
        double sn = sin(w * t);
        double s = sign * r->A * (sn * sn);
        double s_dot = sign * r->A * w * sin(2 * w * t);
        double s_ddot = sign * r->A * 2 * w * w * cos(2 * w * t);
        double n0 = -sin(r->heading), n1 = cos(r->heading);
        o->theta[0] = s * n0;
        o->theta[1] = s * n1;
        o->theta_dot[0] = s_dot * n0;
        o->theta_dot[1] = s_dot * n1;
        o->theta_ddot[0] = s_ddot * n0;
        o->theta_ddot[1] = s_ddot * n1;
    }
}

/* ---------------------------------------------------------------------------------------- */
/* controllers (controllers.py)                                                              */

/* controller spec: kind (0 pd, 1 id25, 2 id3d, 3 linear feedback) kp kd kp_yaw kd_yaw
 * actuated_yaw tilt_rate (0 world, 1 swing) feedforward id25_damping (0 ground, 1 thesis)
 * id25_D_v torque_limit (0: none), then the internal model's MODEL_SIZE entries, then the linear
 * feedback's K (3 x 10, row-major), N (3 x 6) and station (2) */
#define CTRL_HEAD 11
#define N_CHART 10 /* linear.COORDINATES */
#define N_REFTERMS 6 /* controllers.REFERENCE_TERMS */
#define LIN_SIZE (3 * N_CHART + 3 * N_REFTERMS + 2)
#define CTRL_SIZE (CTRL_HEAD + MODEL_SIZE + LIN_SIZE)

typedef struct {
    int kind, actuated_yaw, swing, feedforward, damping_thesis;
    double kp, kd, kp_yaw, kd_yaw, D_v, torque_limit;
    Model im;
    double K[3 * N_CHART], N[3 * N_REFTERMS], station[2];
} Ctrl;

static void ctrl_parse(const double *p, Ctrl *c) {
    c->kind = (int)p[0];
    c->kp = p[1];
    c->kd = p[2];
    c->kp_yaw = p[3];
    c->kd_yaw = p[4];
    c->actuated_yaw = p[5] != 0.0;
    c->swing = p[6] != 0.0;
    c->feedforward = p[7] != 0.0;
    c->damping_thesis = p[8] != 0.0;
    c->D_v = p[9];
    c->torque_limit = p[10];
    model_parse(p + CTRL_HEAD, &c->im);
    const double *lin = p + CTRL_HEAD + MODEL_SIZE;
    memcpy(c->K, lin, sizeof c->K);
    memcpy(c->N, lin + 3 * N_CHART, sizeof c->N);
    memcpy(c->station, lin + 3 * N_CHART + 3 * N_REFTERMS, sizeof c->station);
}

/* body z in W, R(q) e_z, of a unit quaternion */
static void body_z(const double *q, double *zb) {
    double w = q[0], x = q[1], y = q[2], z = q[3];
    zb[0] = 2 * (x * z + w * y);
    zb[1] = 2 * (y * z - w * x);
    zb[2] = 1 - 2 * (x * x + y * y);
}

/* quaternion.swing_twist */
static void swing_twist(const double *q_in, double *theta, double *psi) {
    double q[4], zb[3];
    normalize4(q_in, q);
    double p = 2.0 * atan2(q[3], q[0]);
    *psi = py_mod(p + M_PI, 2.0 * M_PI) - M_PI;
    body_z(q, zb);
    double h = hypot(zb[0], zb[1]);
    double tilt = atan2(h, zb[2]);
    if (h < 1e-300) {
        theta[0] = theta[1] = 0.0;
        return;
    }
    double scale = tilt / h;
    theta[0] = -zb[1] * scale;
    theta[1] = zb[0] * scale;
}

/* quaternion.swing_rate */
static void swing_rate(const double *q_in, const double *wv, double *out) {
    double q[4], zb[3], zd[3];
    normalize4(q_in, q);
    body_z(q, zb);
    cross(wv, zb, zd);
    double h = hypot(zb[0], zb[1]);
    if (h < 1e-8) {
        out[0] = -zd[1];
        out[1] = zd[0];
        return;
    }
    double alpha = atan2(h, zb[2]);
    double h_dot = (zb[0] * zd[0] + zb[1] * zd[1]) / h;
    double alpha_dot = zb[2] * h_dot - h * zd[2];
    double ratio = alpha / h;
    double ratio_dot = (alpha_dot * h - alpha * h_dot) / (h * h);
    out[0] = -zd[1] * ratio - zb[1] * ratio_dot;
    out[1] = zd[0] * ratio + zb[0] * ratio_dot;
}

/* quaternion.twist_rate: ψ̇ = z_b · (ω − J_l(θ) θ̇), J_l the rotation vector's left Jacobian */
static double twist_rate(const double *q_in, const double *wv, const double *theta,
                         const double *theta_dot) {
    double q[4], zb[3];
    normalize4(q_in, q);
    body_z(q, zb);
    double phi[3] = {theta[0], theta[1], 0.0}, rate[3] = {theta_dot[0], theta_dot[1], 0.0};
    double a2 = dot3(phi, phi), c1, c2;
    if (a2 < 1e-8) {
        c1 = 0.5 - a2 / 24.0;
        c2 = 1.0 / 6.0 - a2 / 120.0;
    } else {
        double a = sqrt(a2);
        c1 = (1.0 - cos(a)) / a2;
        c2 = (a - sin(a)) / (a2 * a);
    }
    double k1[3], k2[3], w_swing[3];
    cross(phi, rate, k1);
    cross(phi, k1, k2);
    for (int i = 0; i < 3; i++) w_swing[i] = rate[i] + c1 * k1[i] + c2 * k2[i];
    double d[3] = {wv[0] - w_swing[0], wv[1] - w_swing[1], wv[2] - w_swing[2]};
    return dot3(zb, d);
}

typedef struct {
    double q_b[4], w_b[3], p_r[3], v_r[3];
} Meas;

/* τ_b = R_bᵀ τ_W; the IMD keeps x, y */
static void to_body(const Ctrl *c, const double *q_b, const double *tau_w, double *tau_b) {
    double q[4], R[9];
    normalize4(q_b, q);
    to_matrix(q, R);
    matTvec3(R, tau_w, tau_b);
    if (!c->actuated_yaw) tau_b[2] = 0.0;
}

#define ERR_NONE 0
#define ERR_MODEL 1 /* singular or non-finite constraint system (ModelError) */

/* the control law of each kind, before the motors' saturation */
static int control_law(const Ctrl *c, const Meas *me, const RefSample *ref, double *tau_b) {
    double theta[2], psi, rate[2], e[2], e_dot[2];
    swing_twist(me->q_b, theta, &psi);
    if (c->swing)
        swing_rate(me->q_b, me->w_b, rate);
    else {
        rate[0] = me->w_b[0];
        rate[1] = me->w_b[1];
    }
    for (int i = 0; i < 2; i++) {
        e[i] = ref->theta[i] - theta[i];
        e_dot[i] = ref->theta_dot[i] - rate[i];
    }
    if (c->kind == 3) { /* LinearFeedback: u = N r − K (z − z_ref) in the heading frame */
        double cs = cos(psi), sn = sin(psi), ez[N_CHART], r[N_REFTERMS], u[3];
#define HEADING(v, o)                                                                          \
    do {                                                                                       \
        double v0 = (v)[0], v1 = (v)[1];                                                       \
        (o)[0] = cs * v0 + sn * v1;                                                            \
        (o)[1] = -sn * v0 + cs * v1;                                                           \
    } while (0)
        HEADING(ref->theta, r);
        HEADING(ref->theta_dot, r + 2);
        HEADING(ref->theta_ddot, r + 4);
        double rel[2] = {me->p_r[0] - c->station[0], me->p_r[1] - c->station[1]};
        HEADING(theta, ez);
        ez[0] -= r[0];
        ez[1] -= r[1];
        ez[2] = py_mod(psi - ref->psi + M_PI, 2.0 * M_PI) - M_PI;
        HEADING(rel, ez + 3);
        HEADING(rate, ez + 5);
        ez[5] -= r[2];
        ez[6] -= r[3];
        ez[7] = twist_rate(me->q_b, me->w_b, theta, rate);
        HEADING(me->v_r, ez + 8);
#undef HEADING
        for (int i = 0; i < 3; i++) {
            double acc = 0.0;
            for (int j = 0; j < N_REFTERMS; j++) acc += c->N[i * N_REFTERMS + j] * r[j];
            for (int j = 0; j < N_CHART; j++) acc -= c->K[i * N_CHART + j] * ez[j];
            u[i] = acc;
        }
        double tau_w[3] = {cs * u[0] - sn * u[1], sn * u[0] + cs * u[1], u[2]};
        to_body(c, me->q_b, tau_w, tau_b);
        return ERR_NONE;
    }
    double yaw = 0.0;
    if (c->actuated_yaw)
        yaw = c->kp_yaw * (py_mod(ref->psi - psi + M_PI, 2.0 * M_PI) - M_PI) -
              c->kd_yaw * me->w_b[2];
    if (c->kind == 0) { /* PDController */
        double tau_w[3] = {c->kp * e[0] + c->kd * e_dot[0], c->kp * e[1] + c->kd * e_dot[1], yaw};
        to_body(c, me->q_b, tau_w, tau_b);
        return ERR_NONE;
    }
    if (c->kind == 1) { /* ID25Controller: planar inverse dynamics (2.21) per sagittal plane */
        const Model *p = &c->im;
        double v[2], w_r[2] = {-me->v_r[1] / p->r, me->v_r[0] / p->r};
        double tau_w[3];
        for (int i = 0; i < 2; i++) {
            v[i] = c->kp * e[i] + c->kd * e_dot[i];
            if (c->feedforward) v[i] += ref->theta_ddot[i];
        }
        double a = p->I_r + (p->m_r + p->m_b) * (p->r * p->r);
        double cc = p->m_b * p->r * p->l;
        for (int i = 0; i < 2; i++) {
            double b = p->I_b[i] + p->m_b * (p->l * p->l);
            double phi = theta[i], phi_dot = me->w_b[i], th_dot = w_r[i] - me->w_b[i];
            double cs = cos(phi), sn = sin(phi);
            double damping = c->damping_thesis ? c->D_v * th_dot : c->D_v * (th_dot + phi_dot);
            double r0 = -(a + cc * cs) * v[i] + phi_dot * phi_dot * cc * sn - damping;
            double r1 = -(b + cc * cs) * v[i] + p->m_b * p->g * p->l * sn;
            /* [a, −1; c cosφ, 1] [θ̈, τ] = [r0, r1] */
            double A2[4] = {a, -1.0, cc * cs, 1.0}, b2[2] = {r0, r1};
            if (lu_solve(A2, b2, 2) != 0) return ERR_MODEL;
            tau_w[i] = -b2[1];
        }
        tau_w[2] = yaw;
        to_body(c, me->q_b, tau_w, tau_b);
        return ERR_NONE;
    }
    /* ID3DController (4.2)–(4.5) on the state a robot infers from the measurement */
    const Model *im = &c->im;
    double target[3] = {c->kp * e[0] + c->kd * e_dot[0], c->kp * e[1] + c->kd * e_dot[1], yaw};
    double x[26], w_r[3] = {-me->v_r[1] / im->r, me->v_r[0] / im->r, 0.0};
    if (consistent_state(im, me->q_b, me->w_b, w_r, me->p_r[0], me->p_r[1], x) != 0)
        return ERR_MODEL;
    Kin k;
    kinematics(im, x, &k);
    if (c->feedforward) {
        double th[3] = {ref->theta_ddot[0], ref->theta_ddot[1], 0.0}, ff[3];
        matvec3(k.Iw, th, ff);
        target[0] += ff[0];
        target[1] += ff[1];
    }
    Sol s;
    if (model_solve(im, &k, NULL, target, &s) != 0) return ERR_MODEL;
    memcpy(tau_b, s.tau_b, 3 * sizeof(double));
    return ERR_NONE;
}

/* controller.torque(meas, ref): writes τ_b (3), each component clipped to ±torque_limit
 * (controllers._Saturating) */
static int control(const Ctrl *c, const Meas *me, const RefSample *ref, double *tau_b) {
    int err = control_law(c, me, ref, tau_b);
    if (err == ERR_NONE && c->torque_limit > 0.0)
        for (int i = 0; i < 3; i++) /* a NaN stays NaN (np.clip's), to be reported as such */
            if (!isnan(tau_b[i]))
                tau_b[i] = fmin(fmax(tau_b[i], -c->torque_limit), c->torque_limit);
    return err;
}

#ifdef _WIN32
#include <windows.h>
static double now_s(void) {
    LARGE_INTEGER f, c;
    QueryPerformanceFrequency(&f);
    QueryPerformanceCounter(&c);
    return (double)c.QuadPart / (double)f.QuadPart;
}
#else
static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
#endif

/* Signal polling for loops that run without the interpreter lock. Every POLL_S seconds of wall
 * time the loop takes the lock back for PyErr_CheckSignals, so that Ctrl-C and SIGTERM reach
 * their Python handlers within a second; if a handler raises (KeyboardInterrupt), the loop ends
 * with ST_INTERRUPT and the call returns NULL with that exception set. Outside the main thread
 * PyErr_CheckSignals does nothing, and the cost is one clock read per step. */
#define POLL_S 0.05
typedef struct {
    PyThreadState *save;
    double next;
} Poll;

static Poll poll_release(void) {
    Poll p = {NULL, now_s() + POLL_S};
    p.save = PyEval_SaveThread();
    return p;
}

static void poll_acquire(Poll *p) { PyEval_RestoreThread(p->save); }

/* 1 when a signal handler raised */
static int poll_signals(Poll *p) {
    double t = now_s();
    if (t < p->next) return 0;
    p->next = t + POLL_S;
    PyEval_RestoreThread(p->save);
    int raised = PyErr_CheckSignals() != 0;
    p->save = PyEval_SaveThread();
    return raised;
}

/* ---------------------------------------------------------------------------------------- */
/* the standalone closed loop (simulation.py, scipy's RK45)                                  */

/* sim spec: plant model | controller | reference | rtol atol max_step cos_fall */
#define SIM_SIZE (MODEL_SIZE + CTRL_SIZE + REF_SIZE + 4)

typedef struct {
    Model plant;
    Ctrl ctrl;
    Ref ref;
    double rtol, atol, max_step, cos_fall;
    long nfev;
    double fail_t;
} Sim;

static void sim_parse(const double *p, Sim *s) {
    model_parse(p, &s->plant);
    ctrl_parse(p + MODEL_SIZE, &s->ctrl);
    ref_parse(p + MODEL_SIZE + CTRL_SIZE, &s->ref);
    const double *o = p + MODEL_SIZE + CTRL_SIZE + REF_SIZE;
    s->rtol = o[0];
    s->atol = o[1];
    s->max_step = o[2];
    s->cos_fall = o[3];
    s->nfev = 0;
    s->fail_t = 0.0;
}

/* status codes shared with fast.py */
#define ST_OK 0
#define ST_FELL 1
#define ST_STATE 2   /* non-finite state */
#define ST_CTRL 3    /* controller returned a non-finite torque */
#define ST_DERIV 4   /* non-finite derivative */
#define ST_MODEL 5   /* model evaluation failed (ModelError) */
#define ST_SMALL 6   /* step size below the spacing of floats */
#define ST_WARNING 7 /* MuJoCo raised a warning */
#define ST_EFFORT 8  /* more function evaluations than the segment's budget */
#define ST_INTERRUPT 9 /* a signal handler raised (Ctrl-C, SIGTERM): the exception is set */

static void meas_set(Meas *me, const double *q_b, const double *w_b, const double *p_r,
                     const double *v_r) {
    memcpy(me->q_b, q_b, sizeof me->q_b);
    memcpy(me->w_b, w_b, sizeof me->w_b);
    memcpy(me->p_r, p_r, sizeof me->p_r);
    memcpy(me->v_r, v_r, sizeof me->v_r);
}

/* StandaloneSimulator.control: kinematics k of plant state x, the reference at t and the
 * controller's torque for the measurement. ST_OK, ST_MODEL or ST_CTRL (non-finite torque). */
static int standalone_control(const Sim *S, double t, const double *x, Kin *k, RefSample *ref,
                              double *tau) {
    kinematics(&S->plant, x, k);
    Meas me;
    meas_set(&me, k->q_b, k->w_b, x + 13, k->v_r);
    ref_eval(&S->ref, t, ref);
    if (control(&S->ctrl, &me, ref, tau) != ERR_NONE) return ST_MODEL;
    for (int i = 0; i < 3; i++)
        if (!isfinite(tau[i])) return ST_CTRL;
    return ST_OK;
}

static int closed_loop_rhs(Sim *S, double t, const double *x, double *dx) {
    S->nfev++;
    S->fail_t = t;
    for (int i = 0; i < 26; i++)
        if (!isfinite(x[i])) return ST_STATE;
    Kin k;
    RefSample ref;
    double tau[3];
    int rc = standalone_control(S, t, x, &k, &ref, tau);
    if (rc != ST_OK) return rc;
    Sol s;
    if (model_solve(&S->plant, &k, tau, NULL, &s) != 0) return ST_MODEL;
    derivative_from(&k, &s, dx);
    for (int i = 0; i < 26; i++)
        if (!isfinite(dx[i])) return ST_DERIV;
    return ST_OK;
}

/* Dormand–Prince 5(4): scipy.integrate.RK45's tableau */
static const double RK_C[6] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0};
static const double RK_A[6][5] = {
    {0, 0, 0, 0, 0},
    {1.0 / 5, 0, 0, 0, 0},
    {3.0 / 40, 9.0 / 40, 0, 0, 0},
    {44.0 / 45, -56.0 / 15, 32.0 / 9, 0, 0},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729, 0},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656}};
static const double RK_B[6] = {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784,
                               11.0 / 84};
static const double RK_E[7] = {-71.0 / 57600, 0, 71.0 / 16695, -71.0 / 1920, 17253.0 / 339200,
                               -22.0 / 525, 1.0 / 40};
static const double RK_P[7][4] = {
    {1, -8048581381.0 / 2820520608, 8663915743.0 / 2820520608, -12715105075.0 / 11282082432},
    {0, 0, 0, 0},
    {0, 131558114200.0 / 32700410799, -68118460800.0 / 10900136933,
     87487479700.0 / 32700410799},
    {0, -1754552775.0 / 470086768, 14199869525.0 / 1410260304, -10690763975.0 / 1880347072},
    {0, 127303824393.0 / 49829197408, -318862633887.0 / 49829197408,
     701980252875.0 / 199316789632},
    {0, -282668133.0 / 205662961, 2019193451.0 / 616988883, -1453857185.0 / 822651844},
    {0, 40617522.0 / 29380423, -110615467.0 / 29380423, 69997945.0 / 29380423}};

#define NS 26

static double rms_norm(const double *v) {
    double s = 0.0;
    for (int i = 0; i < NS; i++) s += v[i] * v[i];
    return sqrt(s) / sqrt((double)NS);
}

typedef struct {
    double t_old, h, y_old[NS], Q[NS][4];
} Dense;

static void dense_eval(const Dense *D, double t, double *y) {
    double x = (t - D->t_old) / D->h;
    double p[4];
    p[0] = x;
    p[1] = p[0] * x;
    p[2] = p[1] * x;
    p[3] = p[2] * x;
    for (int i = 0; i < NS; i++) {
        double s = D->Q[i][0] * p[0] + D->Q[i][1] * p[1] + D->Q[i][2] * p[2] + D->Q[i][3] * p[3];
        y[i] = D->h * s + D->y_old[i];
    }
}

static double tilt_margin(const Sim *S, const double *x) {
    const double *q = x + 6;
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double q1 = q[1] / n, q2 = q[2] / n;
    return 1.0 - 2.0 * (q1 * q1 + q2 * q2) - S->cos_fall;
}

static double dense_margin(const Sim *S, const Dense *D, double t) {
    double y[NS];
    dense_eval(D, t, y);
    return tilt_margin(S, y);
}

/* scipy.optimize.brentq (scipy/optimize/Zeros/brentq.c) on the dense output's tilt margin */
static double brentq_margin(const Sim *S, const Dense *D, double xa, double xb, double xtol) {
    const double rtol = 8.881784197001252e-16;
    double xpre = xa, xcur = xb, xblk = 0.0, fpre, fcur, fblk = 0.0, spre = 0.0, scur = 0.0;
    double sbis, delta, stry, dpre, dblk;
    fpre = dense_margin(S, D, xpre);
    fcur = dense_margin(S, D, xcur);
    if (fpre == 0) return xpre;
    if (fcur == 0) return xcur;
    for (int i = 0; i < 100; i++) {
        if (fpre != 0 && fcur != 0 && (signbit(fpre) != signbit(fcur))) {
            xblk = xpre;
            fblk = fpre;
            spre = scur = xcur - xpre;
        }
        if (fabs(fblk) < fabs(fcur)) {
            xpre = xcur;
            xcur = xblk;
            xblk = xpre;
            fpre = fcur;
            fcur = fblk;
            fblk = fpre;
        }
        delta = (xtol + rtol * fabs(xcur)) / 2;
        sbis = (xblk - xcur) / 2;
        if (fcur == 0 || fabs(sbis) < delta) return xcur;
        if (fabs(spre) > delta && fabs(fcur) < fabs(fpre)) {
            if (xpre == xblk) {
                stry = -fcur * (xcur - xpre) / (fcur - fpre);
            } else {
                dpre = (fpre - fcur) / (xpre - xcur);
                dblk = (fblk - fcur) / (xblk - xcur);
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre));
            }
            if (2 * fabs(stry) < fmin(fabs(spre), 3 * fabs(sbis) - delta)) {
                spre = scur;
                scur = stry;
            } else {
                spre = sbis;
                scur = sbis;
            }
        } else {
            spre = sbis;
            scur = sbis;
        }
        xpre = xcur;
        fpre = fcur;
        if (fabs(scur) > delta)
            xcur += scur;
        else
            xcur += (sbis > 0 ? delta : -delta);
        fcur = dense_margin(S, D, xcur);
    }
    return xcur;
}

/* One reset interval [t0, t_bound] as scipy's RK45 steps it (simulation.StandaloneSimulator.run
 * inner loop). Samples at times ts[*filled..] <= t + 1e-12 are written to states (rows of 26)
 * from the dense output after every step. Returns a status; *t_stop is the fall time or the
 * time of the failing evaluation. */
static int rk45_segment(Sim *S, double t0, double t_bound, const double *y0, double *y_end,
                        const double *ts, Py_ssize_t n_ts, Py_ssize_t *filled, double *states,
                        double *t_stop, long budget, Poll *poll) {
    double K[7][NS], y[NS], f[NS], y_new[NS], ytmp[NS], scale[NS], err[NS];
    double t = t0, h_abs;
    int rc;
    const double rtol = S->rtol, atol = S->atol, max_step = S->max_step;
    memcpy(y, y0, sizeof y);
    *t_stop = t0;
    if ((rc = closed_loop_rhs(S, t, y, f)) != ST_OK) {
        *t_stop = S->fail_t;
        return rc;
    }
    { /* select_initial_step (scipy.integrate._ivp.common), error estimator order 4 */
        double interval = fabs(t_bound - t0);
        for (int i = 0; i < NS; i++) scale[i] = atol + fabs(y[i]) * rtol;
        for (int i = 0; i < NS; i++) ytmp[i] = y[i] / scale[i];
        double d0 = rms_norm(ytmp);
        for (int i = 0; i < NS; i++) ytmp[i] = f[i] / scale[i];
        double d1 = rms_norm(ytmp);
        double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
        h0 = fmin(h0, interval);
        double y1[NS], f1[NS];
        for (int i = 0; i < NS; i++) y1[i] = y[i] + h0 * 1.0 * f[i];
        if ((rc = closed_loop_rhs(S, t0 + h0 * 1.0, y1, f1)) != ST_OK) {
            *t_stop = S->fail_t;
            return rc;
        }
        for (int i = 0; i < NS; i++) ytmp[i] = (f1[i] - f[i]) / scale[i];
        double d2 = rms_norm(ytmp) / h0;
        double h1;
        if (d1 <= 1e-15 && d2 <= 1e-15)
            h1 = fmax(1e-6, h0 * 1e-3);
        else
            h1 = pow(0.01 / fmax(d1, d2), 1.0 / (4 + 1));
        h_abs = fmin(fmin(fmin(100 * h0, h1), interval), max_step);
    }
    const double error_exponent = -1.0 / (4 + 1);
    Dense D;
    for (;;) {
        if (t == t_bound) break; /* OdeSolver.step's corner case */
        if (poll && poll_signals(poll)) {
            *t_stop = t;
            memcpy(y_end, y, sizeof y);
            return ST_INTERRUPT;
        }
        /* RungeKutta._step_impl */
        double min_step = 10 * fabs(nextafter(t, INFINITY) - t);
        if (h_abs > max_step)
            h_abs = max_step;
        else if (h_abs < min_step)
            h_abs = min_step;
        int rejected = 0;
        double t_new, h;
        for (;;) {
            if (h_abs < min_step) {
                *t_stop = t;
                return ST_SMALL;
            }
            h = h_abs;
            t_new = t + h;
            if (t_new - t_bound > 0) t_new = t_bound;
            h = t_new - t;
            h_abs = fabs(h);
            /* rk_step */
            memcpy(K[0], f, sizeof f);
            for (int s = 1; s < 6; s++) {
                for (int i = 0; i < NS; i++) {
                    double dy = 0.0;
                    for (int j = 0; j < s; j++) dy += K[j][i] * RK_A[s][j];
                    ytmp[i] = y[i] + dy * h;
                }
                if ((rc = closed_loop_rhs(S, t + RK_C[s] * h, ytmp, K[s])) != ST_OK) {
                    *t_stop = S->fail_t;
                    return rc;
                }
            }
            for (int i = 0; i < NS; i++) {
                double acc = 0.0;
                for (int j = 0; j < 6; j++) acc += K[j][i] * RK_B[j];
                y_new[i] = y[i] + h * acc;
            }
            if ((rc = closed_loop_rhs(S, t + h, y_new, K[6])) != ST_OK) {
                *t_stop = S->fail_t;
                return rc;
            }
            for (int i = 0; i < NS; i++) {
                scale[i] = atol + fmax(fabs(y[i]), fabs(y_new[i])) * rtol;
                double e = 0.0;
                for (int j = 0; j < 7; j++) e += K[j][i] * RK_E[j];
                err[i] = e * h / scale[i];
            }
            double error_norm = rms_norm(err);
            if (error_norm < 1) {
                double factor =
                    error_norm == 0 ? 10.0 : fmin(10.0, 0.9 * pow(error_norm, error_exponent));
                if (rejected) factor = fmin(1.0, factor);
                h_abs *= factor;
                break;
            }
            h_abs *= fmax(0.2, 0.9 * pow(error_norm, error_exponent));
            rejected = 1;
            if (S->nfev > budget || !(h_abs > 0.0)) { /* rejections alone also end within the budget */
                *t_stop = t;
                memcpy(y_end, y, sizeof y);
                return ST_EFFORT;
            }
        }
        /* accepted: the dense output over [t, t_new] (RkDenseOutput, Q = Kᵀ P) */
        D.t_old = t;
        D.h = t_new - t;
        memcpy(D.y_old, y, sizeof y);
        for (int i = 0; i < NS; i++)
            for (int c = 0; c < 4; c++) {
                double q = 0.0;
                for (int j = 0; j < 7; j++) q += K[j][i] * RK_P[j][c];
                D.Q[i][c] = q;
            }
        t = t_new;
        memcpy(y, y_new, sizeof y);
        memcpy(f, K[6], sizeof f);
        int finished = t - t_bound >= 0;
        double t_rec = t;
        int fell = 0;
        if (tilt_margin(S, y) < 0.0) {
            t_rec = brentq_margin(S, &D, D.t_old, t, 1e-9);
            fell = 1;
        }
        while (*filled < n_ts && ts[*filled] <= t_rec + 1e-12) {
            dense_eval(&D, ts[*filled], states + NS * (*filled));
            (*filled)++;
        }
        if (fell) {
            *t_stop = t_rec;
            memcpy(y_end, y, sizeof y);
            return ST_FELL;
        }
        if (finished) break;
        if (S->nfev > budget) { /* the step size collapsed: stop within a bounded effort */
            *t_stop = t;
            memcpy(y_end, y, sizeof y);
            return ST_EFFORT;
        }
    }
    memcpy(y_end, y, sizeof y);
    *t_stop = t;
    return ST_OK;
}

/* ---------------------------------------------------------------------------------------- */
/* MuJoCo state map (mjcf/mapping.py) and the MuJoCo closed loop (mjcf/plant.py)            */

/* map spec: form (0 tree, 1 freebody) ball_qpos robot_qpos ball_dof robot_dof
 * slide_qpos[3] slide_dof[3] slide_axis[9] ball_origin[3] z_shift z_shift_robot motor[3]
 * nu m_b m_r lever_b[3] I_b[9] I_r[9] */
#define MAP_SIZE 52

typedef struct {
    int form, ball_qpos, robot_qpos, ball_dof, robot_dof, slide_qpos[3], slide_dof[3];
    double slide_axis[9], ball_origin[3], z_shift, z_shift_robot;
    int motor[3], nu;
    double m_b, m_r, lever_b[3], I_b[9], I_r[9];
} Map;

static void map_parse(const double *p, Map *m) {
    m->form = (int)p[0];
    m->ball_qpos = (int)p[1];
    m->robot_qpos = (int)p[2];
    m->ball_dof = (int)p[3];
    m->robot_dof = (int)p[4];
    for (int i = 0; i < 3; i++) {
        m->slide_qpos[i] = (int)p[5 + i];
        m->slide_dof[i] = (int)p[8 + i];
        m->ball_origin[i] = p[20 + i];
        m->motor[i] = (int)p[25 + i];
        m->lever_b[i] = p[31 + i];
    }
    memcpy(m->slide_axis, p + 11, 9 * sizeof(double));
    m->z_shift = p[23];
    m->z_shift_robot = p[24];
    m->nu = (int)p[28];
    m->m_b = p[29];
    m->m_r = p[30];
    memcpy(m->I_b, p + 34, 9 * sizeof(double));
    memcpy(m->I_r, p + 43, 9 * sizeof(double));
}

typedef struct {
    double q_b[4], q_r[4], w_b[3], w_r[3], v_r[3], p_r[3];
} MjKin;

/* StateMap / FreeBodyMap .velocities and .ball_position */
static void map_velocities(const Map *M, const double *qpos, const double *qvel, MjKin *k) {
    double R[9];
    if (M->form == 0) {
        double q_rel[4], rel[3], t[3];
        normalize4(qpos + M->ball_qpos, k->q_r);
        normalize4(qpos + M->robot_qpos, q_rel);
        quat_product(k->q_r, q_rel, k->q_b);
        to_matrix(k->q_r, R);
        matvec3(R, qvel + M->ball_dof, k->w_r);
        memcpy(rel, qvel + M->robot_dof, sizeof rel);
        to_matrix(k->q_b, R);
        matvec3(R, rel, t);
        for (int i = 0; i < 3; i++) k->w_b[i] = k->w_r[i] + t[i];
        for (int j = 0; j < 3; j++) {
            double v = 0.0, p = 0.0;
            for (int i = 0; i < 3; i++) {
                v += M->slide_axis[3 * i + j] * qvel[M->slide_dof[i]];
                p += M->slide_axis[3 * i + j] * qpos[M->slide_qpos[i]];
            }
            k->v_r[j] = v;
            k->p_r[j] = M->ball_origin[j] + p;
        }
        k->p_r[2] += M->z_shift;
    } else {
        normalize4(qpos + M->ball_qpos + 3, k->q_r);
        normalize4(qpos + M->robot_qpos + 3, k->q_b);
        to_matrix(k->q_r, R);
        matvec3(R, qvel + M->ball_dof + 3, k->w_r);
        to_matrix(k->q_b, R);
        matvec3(R, qvel + M->robot_dof + 3, k->w_b);
        for (int i = 0; i < 3; i++) {
            k->v_r[i] = qvel[M->ball_dof + i];
            k->p_r[i] = qpos[M->ball_qpos + i];
        }
        k->p_r[2] += M->z_shift;
    }
}

/* .to_thesis */
static void map_to_thesis(const Map *M, const double *qpos, const double *qvel, double *x) {
    MjKin k;
    map_velocities(M, qpos, qvel, &k);
    double Rb[9], Rr[9], Ib[9], Ir[9], Lb[3], Lr[3];
    to_matrix(k.q_b, Rb);
    to_matrix(k.q_r, Rr);
    rotate_full(Rb, M->I_b, Ib);
    rotate_full(Rr, M->I_r, Ir);
    matvec3(Ib, k.w_b, Lb);
    matvec3(Ir, k.w_r, Lr);
    if (M->form == 0) {
        double d[3], t[3];
        matvec3(Rb, M->lever_b, d);
        cross(k.w_b, d, t);
        for (int i = 0; i < 3; i++) {
            x[i] = k.p_r[i] + d[i];
            x[3 + i] = M->m_b * (k.v_r[i] + t[i]);
        }
    } else {
        for (int i = 0; i < 3; i++) {
            x[i] = qpos[M->robot_qpos + i];
            x[3 + i] = M->m_b * qvel[M->robot_dof + i];
        }
        x[2] += M->z_shift_robot;
    }
    memcpy(x + 6, k.q_b, 4 * sizeof(double));
    memcpy(x + 10, Lb, 3 * sizeof(double));
    memcpy(x + 13, k.p_r, 3 * sizeof(double));
    for (int i = 0; i < 3; i++) x[16 + i] = M->m_r * k.v_r[i];
    memcpy(x + 19, k.q_r, 4 * sizeof(double));
    memcpy(x + 23, Lr, 3 * sizeof(double));
}

typedef void (*mj_step_fn)(const void *m, void *d);


/* ---------------------------------------------------------------------------------------- */
/* Python entry points                                                                        */

typedef struct {
    Py_buffer b;
    int held;
} Buf;

static int get_buf(PyObject *o, Buf *B, int writable, Py_ssize_t n_doubles, const char *name) {
    B->held = 0;
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(o, &B->b, flags) != 0) return -1;
    B->held = 1;
    if (B->b.format == NULL || strcmp(B->b.format, "d") != 0 || B->b.itemsize != 8) {
        PyErr_Format(PyExc_TypeError, "%s must be a contiguous float64 array", name);
        return -1;
    }
    if (n_doubles >= 0 && B->b.len < n_doubles * 8) {
        PyErr_Format(PyExc_ValueError, "%s holds %zd values, needs %zd", name, B->b.len / 8,
                     n_doubles);
        return -1;
    }
    return 0;
}

static void release(Buf *bufs, int n) {
    for (int i = 0; i < n; i++)
        if (bufs[i].held) PyBuffer_Release(&bufs[i].b);
}

#define BD(B) ((double *)(B).b.buf)
#define LEN(B) ((B).b.len / 8)

/* ---------------------------------------------------------------------------------------- */
/* spec checks                                                                                */

/* fast.py builds every spec from validated parameters, but a direct call into this module must
 * not be able to crash or hang the process: each entry point checks its specs first and raises
 * ValueError with the reason these return (NULL when the spec is sound). */

static int is_index(double v, double lo, double hi) { /* an integer in [lo, hi) */
    return isfinite(v) && v == floor(v) && v >= lo && v < hi;
}

static const char *model_check(const double *p) {
    for (int i = 0; i < MODEL_SIZE; i++)
        if (!isfinite(p[i])) return "model spec: an entry is not finite";
    if (!(p[0] > 0 && p[1] > 0 && p[2] > 0 && p[3] > 0 && p[5] > 0 && p[6] > 0 && p[7] > 0 &&
          p[8] > 0))
        return "model spec: masses, lengths and inertias must be positive";
    if (p[9] < 0) return "model spec: the damping must be >= 0";
    return NULL;
}

static const char *ctrl_check(const double *p) {
    for (int i = 0; i < CTRL_HEAD; i++)
        if (!isfinite(p[i])) return "controller spec: an entry is not finite";
    if (p[10] < 0) return "controller spec: the torque limit must be >= 0 (0: none)";
    if (!is_index(p[0], 0, 4))
        return "controller spec: kind must be 0 (pd), 1 (id25), 2 (id3d) or 3 (linear)";
    if (p[0] == 3) {
        for (int i = CTRL_HEAD + MODEL_SIZE; i < CTRL_SIZE; i++)
            if (!isfinite(p[i])) return "controller spec: a gain of the linear feedback is not finite";
        return NULL;
    }
    return p[0] == 0 ? NULL : model_check(p + CTRL_HEAD);
}

static const char *ref_check(const double *p) {
    for (int i = 0; i < REF_SIZE; i++)
        if (!isfinite(p[i])) return "reference spec: an entry is not finite";
    if (!is_index(p[0], 0, 3)) return "reference spec: kind must be 0 (circle), 1 (line) or 2";
    if (!(p[2] > 0)) return "reference spec: the period must be positive";
    return NULL;
}

static const char *sim_check(const double *p) {
    const char *e = model_check(p);
    if (!e) e = ctrl_check(p + MODEL_SIZE);
    if (!e) e = ref_check(p + MODEL_SIZE + CTRL_SIZE);
    if (e) return e;
    const double *o = p + MODEL_SIZE + CTRL_SIZE + REF_SIZE;
    if (!(isfinite(o[0]) && o[0] > 0 && isfinite(o[1]) && o[1] > 0))
        return "sim spec: rtol and atol must be positive and finite";
    if (!(o[2] > 0)) return "sim spec: max_step must be positive";
    if (!isfinite(o[3])) return "sim spec: cos_fall must be finite";
    return NULL;
}

/* the map spec's indices against the lengths of qpos, qvel and ctrl */
static const char *map_check(const double *p, Py_ssize_t nq, Py_ssize_t nv, Py_ssize_t nu) {
    for (int i = 0; i < MAP_SIZE; i++)
        if (!isfinite(p[i])) return "map spec: an entry is not finite";
    if (!is_index(p[0], 0, 2)) return "map spec: form must be 0 (tree) or 1 (free body)";
    int tree = p[0] == 0;
    int qw = tree ? 4 : 7, vw = tree ? 3 : 6; /* a ball joint's or a free joint's width */
    if (!is_index(p[1], 0, nq - qw + 1) || !is_index(p[2], 0, nq - qw + 1) ||
        !is_index(p[3], 0, nv - vw + 1) || !is_index(p[4], 0, nv - vw + 1))
        return "map spec: a joint index lies outside qpos/qvel";
    if (tree)
        for (int i = 0; i < 3; i++)
            if (!is_index(p[5 + i], 0, nq) || !is_index(p[8 + i], 0, nv))
                return "map spec: a slide joint index lies outside qpos/qvel";
    if (!is_index(p[28], 0, 17)) return "map spec: nu must be 0..16";
    for (int i = 0; i < 3; i++)
        if (!is_index(p[25 + i], -1, (double)(nu < p[28] ? nu : p[28])))
            return "map spec: a motor index lies outside ctrl";
    return NULL;
}

static PyObject *spec_error(const char *e) {
    PyErr_SetString(PyExc_ValueError, e);
    return NULL;
}

/* derivative(model_spec, x, tau, out) -> 0, or -1 when the system is singular */
static PyObject *py_derivative(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 4) return PyErr_Format(PyExc_TypeError, "derivative takes 4 arguments");
    Buf B[4];
    memset(B, 0, sizeof B);
    PyObject *res = NULL;
    if (get_buf(args[0], &B[0], 0, MODEL_SIZE, "model spec") || get_buf(args[1], &B[1], 0, 26, "x") ||
        get_buf(args[2], &B[2], 0, 3, "tau") || get_buf(args[3], &B[3], 1, 26, "out"))
        goto done;
    const char *e = model_check(BD(B[0]));
    if (e) {
        spec_error(e);
        goto done;
    }
    Model m;
    model_parse(BD(B[0]), &m);
    Kin k;
    kinematics(&m, BD(B[1]), &k);
    Sol s;
    int rc = model_solve(&m, &k, BD(B[2]), NULL, &s);
    if (rc == 0) derivative_from(&k, &s, BD(B[3]));
    res = PyLong_FromLong(rc);
done:
    release(B, 4);
    return res;
}

/* solve(model_spec, x, tau_or_target, inverse, out[33]) -> 0 / -1.
 * out: Pdot_b Ldot_b wdot_b Pdot_r Ldot_r wdot_r F_b F_r tau_rz tau_bz tau_b(3) */
static PyObject *py_solve(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 5) return PyErr_Format(PyExc_TypeError, "solve takes 5 arguments");
    Buf B[4];
    memset(B, 0, sizeof B);
    PyObject *res = NULL;
    int inverse = PyObject_IsTrue(args[3]);
    if (get_buf(args[0], &B[0], 0, MODEL_SIZE, "model spec") || get_buf(args[1], &B[1], 0, 26, "x") ||
        get_buf(args[2], &B[2], 0, 2, "input") || get_buf(args[4], &B[3], 1, 29, "out"))
        goto done;
    const char *e = model_check(BD(B[0]));
    if (e) {
        spec_error(e);
        goto done;
    }
    Model m;
    model_parse(BD(B[0]), &m);
    if (LEN(B[2]) < (inverse ? m.n_in : 3)) {
        PyErr_SetString(PyExc_ValueError, "input too short");
        goto done;
    }
    Kin k;
    kinematics(&m, BD(B[1]), &k);
    Sol s;
    int rc = inverse ? model_solve(&m, &k, NULL, BD(B[2]), &s) : model_solve(&m, &k, BD(B[2]), NULL, &s);
    if (rc == 0) {
        double *o = BD(B[3]);
        memcpy(o + 0, s.Pdot_b, 24);
        memcpy(o + 3, s.Ldot_b, 24);
        memcpy(o + 6, s.wdot_b, 24);
        memcpy(o + 9, s.Pdot_r, 24);
        memcpy(o + 12, s.Ldot_r, 24);
        memcpy(o + 15, s.wdot_r, 24);
        memcpy(o + 18, s.F_b, 24);
        memcpy(o + 21, s.F_r, 24);
        o[24] = s.tau_rz;
        o[25] = s.tau_bz;
        memcpy(o + 26, s.tau_b, 24);
    }
    res = PyLong_FromLong(rc);
done:
    release(B, 4);
    return res;
}

/* project(model_spec, x, out) -> 0 / -1 */
static PyObject *py_project(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 3) return PyErr_Format(PyExc_TypeError, "project takes 3 arguments");
    Buf B[3];
    memset(B, 0, sizeof B);
    PyObject *res = NULL;
    if (get_buf(args[0], &B[0], 0, MODEL_SIZE, "model spec") || get_buf(args[1], &B[1], 0, 26, "x") ||
        get_buf(args[2], &B[2], 1, 26, "out"))
        goto done;
    const char *e = model_check(BD(B[0]));
    if (e) {
        spec_error(e);
        goto done;
    }
    Model m;
    model_parse(BD(B[0]), &m);
    res = PyLong_FromLong(model_project(&m, BD(B[1]), BD(B[2])));
done:
    release(B, 3);
    return res;
}

/* torque(ctrl_spec, ref_spec, t, meas[13] = q_b w_b p_r v_r, out[3]) -> 0 / 1 (ModelError) */
static PyObject *py_torque(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 5) return PyErr_Format(PyExc_TypeError, "torque takes 5 arguments");
    Buf B[4];
    memset(B, 0, sizeof B);
    PyObject *res = NULL;
    double t = PyFloat_AsDouble(args[2]);
    if (PyErr_Occurred()) return NULL;
    if (get_buf(args[0], &B[0], 0, CTRL_SIZE, "controller spec") ||
        get_buf(args[1], &B[1], 0, REF_SIZE, "reference spec") ||
        get_buf(args[3], &B[2], 0, 13, "measurement") || get_buf(args[4], &B[3], 1, 3, "out"))
        goto done;
    const char *e = ctrl_check(BD(B[0]));
    if (!e) e = ref_check(BD(B[1]));
    if (e) {
        spec_error(e);
        goto done;
    }
    Ctrl c;
    ctrl_parse(BD(B[0]), &c);
    Ref r;
    ref_parse(BD(B[1]), &r);
    RefSample rs;
    ref_eval(&r, t, &rs);
    Meas me;
    const double *mv = BD(B[2]);
    meas_set(&me, mv, mv + 4, mv + 7, mv + 10);
    res = PyLong_FromLong(control(&c, &me, &rs, BD(B[3])));
done:
    release(B, 4);
    return res;
}

/* reference(ref_spec, t, out[7]) : theta theta_dot theta_ddot psi */
static PyObject *py_reference(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 3) return PyErr_Format(PyExc_TypeError, "reference takes 3 arguments");
    Buf B[2];
    memset(B, 0, sizeof B);
    PyObject *res = NULL;
    double t = PyFloat_AsDouble(args[1]);
    if (PyErr_Occurred()) return NULL;
    if (get_buf(args[0], &B[0], 0, REF_SIZE, "reference spec") || get_buf(args[2], &B[1], 1, 7, "out"))
        goto done;
    const char *e = ref_check(BD(B[0]));
    if (e) {
        spec_error(e);
        goto done;
    }
    Ref r;
    ref_parse(BD(B[0]), &r);
    RefSample rs;
    ref_eval(&r, t, &rs);
    memcpy(BD(B[1]), &rs, 7 * sizeof(double));
    Py_INCREF(Py_None);
    res = Py_None;
done:
    release(B, 2);
    return res;
}

/* segment(sim_spec, t0, t_bound, y0, y_end, times, states, filled, budget) -> (status, filled, t_stop,
 * nfev). Runs one reset interval of the closed loop; the GIL is released meanwhile. */
static PyObject *py_segment(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 9) return PyErr_Format(PyExc_TypeError, "segment takes 9 arguments");
    Buf B[5];
    memset(B, 0, sizeof B);
    PyObject *res = NULL;
    double t0 = PyFloat_AsDouble(args[1]), t_bound = PyFloat_AsDouble(args[2]);
    Py_ssize_t filled = PyLong_AsSsize_t(args[7]);
    long budget = PyLong_AsLong(args[8]);
    if (PyErr_Occurred()) return NULL;
    if (!(isfinite(t0) && isfinite(t_bound) && t_bound >= t0))
        return PyErr_Format(PyExc_ValueError, "segment: need finite t0 <= t_bound");
    if (budget < 1) return PyErr_Format(PyExc_ValueError, "segment: the budget must be >= 1");
    if (get_buf(args[0], &B[0], 0, SIM_SIZE, "sim spec") || get_buf(args[3], &B[1], 0, 26, "y0") ||
        get_buf(args[4], &B[2], 1, 26, "y_end") || get_buf(args[5], &B[3], 0, -1, "times") ||
        get_buf(args[6], &B[4], 1, -1, "states"))
        goto done;
    Py_ssize_t n_ts = LEN(B[3]);
    if (LEN(B[4]) < n_ts * 26 || filled < 0 || filled > n_ts) {
        PyErr_SetString(PyExc_ValueError, "states must hold 26 values per sample time");
        goto done;
    }
    const char *e = sim_check(BD(B[0]));
    if (e) {
        spec_error(e);
        goto done;
    }
    Sim S;
    sim_parse(BD(B[0]), &S);
    double t_stop;
    int rc;
    Poll P = poll_release();
    rc = rk45_segment(&S, t0, t_bound, BD(B[1]), BD(B[2]), BD(B[3]), n_ts, &filled, BD(B[4]),
                      &t_stop, budget, &P);
    poll_acquire(&P);
    if (rc != ST_INTERRUPT) res = Py_BuildValue("(indl)", rc, filled, t_stop, S.nfev);
done:
    release(B, 5);
    return res;
}

/* record(sim_spec, times, states, out) : per sample q_b w_b p_b p_r v_r q_r w_r tau_b F_r
 * reference(2) residuals(7) energy = 39 columns (StandaloneSimulator.record) */
#define REC_COLS 39
static PyObject *py_record(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 4) return PyErr_Format(PyExc_TypeError, "record takes 4 arguments");
    Buf B[4];
    memset(B, 0, sizeof B);
    PyObject *res = NULL;
    if (get_buf(args[0], &B[0], 0, SIM_SIZE, "sim spec") || get_buf(args[1], &B[1], 0, -1, "times") ||
        get_buf(args[2], &B[2], 0, -1, "states") || get_buf(args[3], &B[3], 1, -1, "out"))
        goto done;
    Py_ssize_t n = LEN(B[1]);
    if (LEN(B[2]) < 26 * n || LEN(B[3]) < REC_COLS * n) {
        PyErr_SetString(PyExc_ValueError, "states/out too small");
        goto done;
    }
    const char *e = sim_check(BD(B[0]));
    if (e) {
        spec_error(e);
        goto done;
    }
    Sim S;
    sim_parse(BD(B[0]), &S);
    const double *ts = BD(B[1]), *X = BD(B[2]);
    double *O = BD(B[3]);
    for (Py_ssize_t j = 0; j < n; j++) {
        const double *x = X + 26 * j;
        double *o = O + REC_COLS * j;
        double t = ts[j];
        Kin k;
        RefSample ref;
        double tau[3], F[3];
        int ok = standalone_control(&S, t, x, &k, &ref, tau) == ST_OK;
        Sol s;
        if (ok && model_solve(&S.plant, &k, tau, NULL, &s) == 0) {
            memcpy(F, s.F_r, 24);
        } else {
            if (!ok) tau[0] = tau[1] = tau[2] = NAN;
            F[0] = F[1] = F[2] = NAN;
        }
        memcpy(o + 0, k.q_b, 32);
        memcpy(o + 4, k.w_b, 24);
        memcpy(o + 7, x, 24);
        memcpy(o + 10, x + 13, 24);
        memcpy(o + 13, k.v_r, 24);
        memcpy(o + 16, k.q_r, 32);
        memcpy(o + 20, k.w_r, 24);
        memcpy(o + 23, tau, 24);
        memcpy(o + 26, F, 24);
        o[29] = ref.theta[0];
        o[30] = ref.theta[1];
        model_residuals(&S.plant, x, &k, o + 31);
        o[38] = model_energy(&S.plant, x, &k);
    }
    Py_INCREF(Py_None);
    res = Py_None;
done:
    release(B, 4);
    return res;
}

/* thesis_kinematics(model_spec, states, out) : per state w_b w_r energy (7 columns) */
static PyObject *py_thesis_kinematics(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 3) return PyErr_Format(PyExc_TypeError, "thesis_kinematics takes 3 arguments");
    Buf B[3];
    memset(B, 0, sizeof B);
    PyObject *res = NULL;
    if (get_buf(args[0], &B[0], 0, MODEL_SIZE, "model spec") ||
        get_buf(args[1], &B[1], 0, -1, "states") || get_buf(args[2], &B[2], 1, -1, "out"))
        goto done;
    Py_ssize_t n = LEN(B[1]) / 26;
    if (LEN(B[2]) < 7 * n) {
        PyErr_SetString(PyExc_ValueError, "out too small");
        goto done;
    }
    const char *e = model_check(BD(B[0]));
    if (e) {
        spec_error(e);
        goto done;
    }
    Model m;
    model_parse(BD(B[0]), &m);
    for (Py_ssize_t j = 0; j < n; j++) {
        const double *x = BD(B[1]) + 26 * j;
        double *o = BD(B[2]) + 7 * j;
        Kin k;
        kinematics(&m, x, &k);
        memcpy(o, k.w_b, 24);
        memcpy(o + 3, k.w_r, 24);
        o[6] = model_energy(&m, x, &k);
    }
    Py_INCREF(Py_None);
    res = Py_None;
done:
    release(B, 3);
    return res;
}

/* to_thesis(map_spec, qpos, qvel, out) */
static PyObject *py_to_thesis(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 4) return PyErr_Format(PyExc_TypeError, "to_thesis takes 4 arguments");
    Buf B[4];
    memset(B, 0, sizeof B);
    PyObject *res = NULL;
    if (get_buf(args[0], &B[0], 0, MAP_SIZE, "map spec") || get_buf(args[1], &B[1], 0, -1, "qpos") ||
        get_buf(args[2], &B[2], 0, -1, "qvel") || get_buf(args[3], &B[3], 1, 26, "out"))
        goto done;
    const char *e = map_check(BD(B[0]), LEN(B[1]), LEN(B[2]), 16);
    if (e) {
        spec_error(e);
        goto done;
    }
    Map M;
    map_parse(BD(B[0]), &M);
    map_to_thesis(&M, BD(B[1]), BD(B[2]), BD(B[3]));
    Py_INCREF(Py_None);
    res = Py_None;
done:
    release(B, 4);
    return res;
}

/* mj_loop(spec = map|ctrl|ref|cos_fall dt, mj_step address, model address, data address,
 *         qpos, qvel, ctrl, (warning counters' address, count, stride in bytes), qacc_warmstart,
 *         i, n_steps, every, report_every,
 *         s_times, s_states, s_tau, s_ref, s_qpos, s_qvel, s_warm, s_ctrl, filled,
 *         ctrl_log or None)
 * -> (status, i, filled, t_fail, step_seconds, finished); i is the next step to run, or the
 * step the loop ended at when finished
 *
 * plant.MuJoCoSimulator.run's loop from step i until a report boundary, the end or a failure:
 * per step the measurement, reference and controller, a sample every `every` steps, the fall
 * check, ctrl, mj_step, and the warning counters at every sample step. ctrl_log, if given,
 * receives the ctrl of every step (row i), for an open-loop replay of the run.
 *
 * MuJoCo's warnings (bad qacc etc.) end the loop as in Python. A MuJoCo *error* (mju_error,
 * e.g. an exhausted mjData arena) raises a C++ exception from the bindings' handler, which
 * cannot cross this C code: the process aborts instead of raising mujoco.FatalError. The
 * shipped models do not come near such limits. */
#define MJ_SPEC_SIZE (MAP_SIZE + CTRL_SIZE + REF_SIZE + 2)
static PyObject *py_mj_loop(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 23) return PyErr_Format(PyExc_TypeError, "mj_loop takes 23 arguments");
    Buf B[15];
    memset(B, 0, sizeof B);
    PyObject *res = NULL;
    mj_step_fn step = (mj_step_fn)PyLong_AsVoidPtr(args[1]);
    void *mptr = PyLong_AsVoidPtr(args[2]);
    void *dptr = PyLong_AsVoidPtr(args[3]);
    long i = PyLong_AsLong(args[9]);
    long n_steps = PyLong_AsLong(args[10]);
    long every = PyLong_AsLong(args[11]);
    long report_every = PyLong_AsLong(args[12]);
    Py_ssize_t filled = PyLong_AsSsize_t(args[21]);
    if (PyErr_Occurred()) return NULL;
    if (!step || !mptr || !dptr || every < 1 || report_every < 1)
        return PyErr_Format(PyExc_ValueError, "mj_loop: bad pointer or step counts");
    if (get_buf(args[0], &B[0], 0, MJ_SPEC_SIZE, "spec") || get_buf(args[4], &B[1], 1, -1, "qpos") ||
        get_buf(args[5], &B[2], 1, -1, "qvel") || get_buf(args[6], &B[3], 1, -1, "ctrl") ||
        get_buf(args[8], &B[5], 0, -1, "qacc_warmstart") ||
        get_buf(args[13], &B[6], 1, -1, "s_times") || get_buf(args[14], &B[7], 1, -1, "s_states") ||
        get_buf(args[15], &B[8], 1, -1, "s_tau") || get_buf(args[16], &B[9], 1, -1, "s_ref") ||
        get_buf(args[17], &B[10], 1, -1, "s_qpos") || get_buf(args[18], &B[11], 1, -1, "s_qvel") ||
        get_buf(args[19], &B[12], 1, -1, "s_warm") || get_buf(args[20], &B[13], 1, -1, "s_ctrl"))
        goto done;
    double *ctrl_log = NULL;
    if (args[22] != Py_None) {
        if (get_buf(args[22], &B[14], 1, -1, "ctrl_log")) goto done;
        if (LEN(B[14]) < (n_steps + 1) * LEN(B[3])) {
            PyErr_SetString(PyExc_ValueError, "mj_loop: ctrl_log needs n_steps + 1 rows");
            goto done;
        }
        ctrl_log = BD(B[14]);
    }
    Py_ssize_t nq = LEN(B[1]), nv = LEN(B[2]), nu = LEN(B[3]);
    const double *sp = BD(B[0]);
    const char *e = map_check(sp, nq, nv, nu);
    if (!e) e = ctrl_check(sp + MAP_SIZE);
    if (!e) e = ref_check(sp + MAP_SIZE + CTRL_SIZE);
    if (!e && !(isfinite(sp[MAP_SIZE + CTRL_SIZE + REF_SIZE]) &&
                isfinite(sp[MAP_SIZE + CTRL_SIZE + REF_SIZE + 1]) &&
                sp[MAP_SIZE + CTRL_SIZE + REF_SIZE + 1] > 0))
        e = "spec: cos_fall must be finite and dt positive";
    if (!e && !(0 <= i && i <= n_steps)) e = "mj_loop: need 0 <= i <= n_steps";
    if (e) {
        spec_error(e);
        goto done;
    }
    Map M;
    Ctrl C;
    Ref R;
    map_parse(sp, &M);
    ctrl_parse(sp + MAP_SIZE, &C);
    ref_parse(sp + MAP_SIZE + CTRL_SIZE, &R);
    double cos_fall = sp[MAP_SIZE + CTRL_SIZE + REF_SIZE];
    double dt = sp[MAP_SIZE + CTRL_SIZE + REF_SIZE + 1];
    Py_ssize_t cap = LEN(B[6]);
    /* the int32 `number` fields of mjData.warning[], a strided view */
    if (!PyTuple_Check(args[7]) || PyTuple_GET_SIZE(args[7]) != 3) {
        PyErr_SetString(PyExc_TypeError, "mj_loop: warnings must be (address, count, stride)");
        goto done;
    }
    const char *warn_base = (const char *)PyLong_AsVoidPtr(PyTuple_GET_ITEM(args[7], 0));
    long nwarn = PyLong_AsLong(PyTuple_GET_ITEM(args[7], 1));
    long warn_stride = PyLong_AsLong(PyTuple_GET_ITEM(args[7], 2));
    if (PyErr_Occurred()) goto done;
    if (!warn_base || nwarn < 0) {
        PyErr_SetString(PyExc_ValueError, "mj_loop: bad warning counters");
        goto done;
    }
    if (LEN(B[5]) < nv || LEN(B[7]) < 26 * cap || LEN(B[8]) < 3 * cap || LEN(B[9]) < 2 * cap ||
        LEN(B[10]) < nq * cap || LEN(B[11]) < nv * cap || LEN(B[12]) < nv * cap ||
        LEN(B[13]) < nu * cap || nu < M.nu) {
        PyErr_SetString(PyExc_ValueError, "mj_loop: sample buffers too small");
        goto done;
    }
    double *qpos = BD(B[1]), *qvel = BD(B[2]), *ctrl = BD(B[3]), *warm = BD(B[5]);
    if (nu > 16) {
        PyErr_SetString(PyExc_ValueError, "mj_loop: at most 16 actuators");
        goto done;
    }
    int status = ST_OK, finished = 0;
    double t_fail = 0.0, step_s = 0.0;
    Poll P = poll_release();
    for (;; i++) {
        if (poll_signals(&P)) {
            status = ST_INTERRUPT;
            break;
        }
        double t = i * dt;
        MjKin k;
        map_velocities(&M, qpos, qvel, &k);
        Meas me;
        meas_set(&me, k.q_b, k.w_b, k.p_r, k.v_r);
        RefSample rs;
        ref_eval(&R, t, &rs);
        double tau[3];
        int rc = control(&C, &me, &rs, tau);
        t_fail = t;
        if (rc != ERR_NONE) {
            status = ST_MODEL;
            finished = 1;
            break;
        }
        if (!(isfinite(tau[0]) && isfinite(tau[1]) && isfinite(tau[2]))) {
            status = ST_CTRL;
            finished = 1;
            break;
        }
        /* the ctrl this step applies (map.ctrl): motors by name, other actuators 0 */
        double u[16];
        for (Py_ssize_t a = 0; a < nu && a < 16; a++) u[a] = 0.0;
        for (int a = 0; a < 3; a++)
            if (M.motor[a] >= 0) u[M.motor[a]] = tau[a];
        if (i % every == 0) {
            if (filled >= cap) {
                status = -1;
                break;
            }
            BD(B[6])[filled] = t;
            map_to_thesis(&M, qpos, qvel, BD(B[7]) + 26 * filled);
            memcpy(BD(B[8]) + 3 * filled, tau, 24);
            BD(B[9])[2 * filled] = rs.theta[0];
            BD(B[9])[2 * filled + 1] = rs.theta[1];
            memcpy(BD(B[10]) + nq * filled, qpos, 8 * nq);
            memcpy(BD(B[11]) + nv * filled, qvel, 8 * nv);
            memcpy(BD(B[12]) + nv * filled, warm, 8 * nv);
            memcpy(BD(B[13]) + nu * filled, u, 8 * nu);
            filled++;
        }
        const double *q = k.q_b;
        if (1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]) < cos_fall) {
            status = ST_FELL;
            finished = 1;
            break;
        }
        if (i == n_steps) {
            finished = 1;
            break;
        }
        memcpy(ctrl, u, 8 * nu);
        if (ctrl_log) memcpy(ctrl_log + nu * i, u, 8 * nu);
        double s0 = now_s();
        step(mptr, dptr);
        step_s += now_s() - s0;
        if ((i + 1) % every == 0) {
            long total = 0;
            for (long w = 0; w < nwarn; w++) total += *(const int32_t *)(warn_base + w * warn_stride);
            if (total > 0) {
                t_fail = (i + 1) * dt;
                status = ST_WARNING;
                finished = 1;
                break;
            }
        }
        if ((i + 1) % report_every == 0) {
            i++;
            break;
        }
    }
    poll_acquire(&P);
    if (status == ST_INTERRUPT) goto done;
    if (status == -1) {
        PyErr_SetString(PyExc_ValueError, "mj_loop: sample buffer full");
        goto done;
    }
    res = Py_BuildValue("(ilnddi)", status, i, filled, t_fail, step_s, finished);
done:
    release(B, 15);
    return res;
}

static PyObject *py_abi(PyObject *self, PyObject *unused) {
    return Py_BuildValue("(iiiiiiii)", CORE_ABI, MODEL_SIZE, CTRL_SIZE, REF_SIZE, SIM_SIZE,
                         MAP_SIZE, MJ_SPEC_SIZE, REC_COLS);
}

static PyMethodDef methods[] = {
    {"derivative", (PyCFunction)(void (*)(void))py_derivative, METH_FASTCALL, "state derivative"},
    {"solve", (PyCFunction)(void (*)(void))py_solve, METH_FASTCALL, "forward/inverse solve"},
    {"project", (PyCFunction)(void (*)(void))py_project, METH_FASTCALL, "reset projection"},
    {"torque", (PyCFunction)(void (*)(void))py_torque, METH_FASTCALL, "controller torque"},
    {"reference", (PyCFunction)(void (*)(void))py_reference, METH_FASTCALL, "reference sample"},
    {"segment", (PyCFunction)(void (*)(void))py_segment, METH_FASTCALL, "one RK45 reset interval"},
    {"record", (PyCFunction)(void (*)(void))py_record, METH_FASTCALL, "per-sample record"},
    {"thesis_kinematics", (PyCFunction)(void (*)(void))py_thesis_kinematics, METH_FASTCALL,
     "w_b, w_r, energy of states"},
    {"to_thesis", (PyCFunction)(void (*)(void))py_to_thesis, METH_FASTCALL, "MuJoCo -> thesis"},
    {"mj_loop", (PyCFunction)(void (*)(void))py_mj_loop, METH_FASTCALL, "MuJoCo closed loop"},
    {"abi", py_abi, METH_NOARGS, "layout constants"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef moduledef = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_core",
    .m_doc = "Compiled fast path of ballbot.model (see fast.py).",
    .m_size = -1,
    .m_methods = methods,
};

PyMODINIT_FUNC PyInit__core(void) { return PyModule_Create(&moduledef); }
