/* ballbot's compiled core: the model (model/spatial.py) around the generated solves: the
 * solve by structure, the derivative, the reset projection, the consistent state, the energy,
 * the residuals and the model spec's check. Included by the generated model/_laws.h (id3d's
 * internal model calls these). */
#ifndef BALLBOT_MODEL_H
#define BALLBOT_MODEL_H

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
static void kinematics(const Model *m, const double *x, Kin *k) {
    gen_kinematics(m, x, k);
    if (m->drive)
        gen_drive_kinematics(m, x, k);
    else
        memset(k->Jdw, 0, sizeof k->Jdw);
}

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
    int inverse = target != NULL;
    if (!inverse) {
        tau3[0] = tau_b[0];
        tau3[1] = tau_b[1];
        tau3[2] = m->imd ? 0.0 : tau_b[2];
    }
    /* with a drive, the solves with its inertia; without one, the thesis's own */
    if (gen_solve(m, k, inverse ? target : tau3, inverse, U) != 0) return -1;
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
    double pos[6]; /* [p_r, p_b] (generated) */
    gen_grounded_positions(m, x, &k, pos);
    memcpy(x + 13, pos, 3 * sizeof(double));
    memcpy(x, pos + 3, 3 * sizeof(double));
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
    double q_b[4], d[3], v[12], lin[6], P[12];
    Kin k; /* gen_momenta reads its rotation only */
    normalize4(q_b_in, q_b);
    to_matrix(q_b, k.R);
    for (int i = 0; i < 3; i++) d[i] = k.R[3 * i + 2] * m->l;
    const double p_r[3] = {bx, by, m->r};
    gen_consistent_velocities(m, d, w_b, w_r, lin); /* [v_b, v_r] (generated) */
    for (int i = 0; i < 3; i++) {
        v[i] = lin[i];
        v[3 + i] = w_b[i];
        v[6 + i] = lin[3 + i];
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
    return m->drive ? gen_energy_drive(m, x, k) : gen_energy(m, x, k);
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

#endif /* BALLBOT_MODEL_H */
