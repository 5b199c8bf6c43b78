/* ballbot's compiled core: the generic numerics and the primitives the generated code calls
 * (the small vector algebra, the quaternion helpers, the swing–twist chart of model/quaternion.py
 * and its rates, the LU solve), and what a control law sees (Meas, RefSample). Included by the
 * generated model/_generated.h; nothing here includes a file of this package, so the includes
 * run one way: _numerics.h <- _generated.h <- _model.h <- _laws.h <- _core.h <- _core.c and
 * mjcf/_loop.c. */
#ifndef BALLBOT_NUMERICS_H
#define BALLBOT_NUMERICS_H

#include <math.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif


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
/* what the control laws and references see, and the primitives they call (model/laws.py)    */

/* a reference sample (references.ReferenceSample) */
typedef struct {
    double theta[2], theta_dot[2], theta_ddot[2], psi;
} RefSample;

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

/* what a controller measures (controllers.Measurement): the time, the body's attitude and rate,
 * the ball's position and velocity */
typedef struct {
    double t, q_b[4], w_b[3], p_r[3], v_r[3];
} Meas;

#define ERR_NONE 0
#define ERR_MODEL 1 /* singular or non-finite constraint system (ModelError) */

#endif /* BALLBOT_NUMERICS_H */
