/* ballbot.model._core — the compiled fast path of the standalone model and its closed loop.
 *
 * The shared part (the numerics, the generated model and laws, the controller's saturation,
 * signal polling and the buffer helpers) is _core.h, which mjcf/_loop.c (the MuJoCo loop)
 * compiles too. Here: scipy's RK45 (Dormand–Prince 5(4), select_initial_step, the step-size
 * controller, the dense output and brentq for the fall time), reproduced operation by
 * operation, so a closed-loop run takes the same steps as scipy's and its samples agree to
 * round-off; and the Python entry points of the model. */
#include "_core.h"

#define CORE_ABI 8 /* bumped with any change of a spec layout (fast.py checks it) */

/* ---------------------------------------------------------------------------------------- */
/* the standalone closed loop (simulation.py, scipy's RK45)                                  */

/* sim spec: plant model | controller | reference | motors | rtol atol max_step cos_fall
 *
 * motors: a drive's motor saturation (Drive.saturate, model/drive.py; docs/design.md, "The
 * drive", Saturation): its limit (0: none), n_in (the torque components actuated), n_m (the
 * driven wheels, at most MOTORS_MAX), M (MOTORS_MAX × 3, row-major: the motor torques of τ_b,
 * Drive.motor_torques) and A (3 × MOTORS_MAX: τ_b of the motor torques, D.2), zero-padded */
#define MOTORS_MAX 4
#define MOTOR_SIZE (3 + 6 * MOTORS_MAX)
#define SIM_SIZE (MODEL_SIZE + CTRL_SIZE + REF_SIZE + MOTOR_SIZE + 4)

typedef struct {
    Model plant;
    double ctrl[CTRL_SIZE], ref[REF_SIZE]; /* the controller's and the reference's specs */
    double motor[MOTOR_SIZE];
    double rtol, atol, max_step, cos_fall;
    long nfev;
    double fail_t;
} Sim;

static void sim_parse(const double *p, Sim *s) {
    model_parse(p, &s->plant);
    memcpy(s->ctrl, p + MODEL_SIZE, sizeof s->ctrl);
    memcpy(s->ref, p + MODEL_SIZE + CTRL_SIZE, sizeof s->ref);
    memcpy(s->motor, p + MODEL_SIZE + CTRL_SIZE + REF_SIZE, sizeof s->motor);
    const double *o = p + MODEL_SIZE + CTRL_SIZE + REF_SIZE + MOTOR_SIZE;
    s->rtol = o[0];
    s->atol = o[1];
    s->max_step = o[2];
    s->cos_fall = o[3];
    s->nfev = 0;
    s->fail_t = 0.0;
}



/* Drive.saturate: τ_b as the motors deliver it. Where no motor's torque M τ exceeds the limit,
 * τ_b itself; else the motor torques clipped to ±limit and mapped back, τ = A m. A NaN passes
 * (to be reported as a non-finite torque). */
static void motor_saturate(const double *d, double *tau) {
    const double limit = d[0];
    if (!(limit > 0.0)) return;
    const int n_in = (int)d[1], n_m = (int)d[2];
    const double *M = d + 3, *A = d + 3 + 3 * MOTORS_MAX;
    double m[MOTORS_MAX];
    int over = 0;
    for (int i = 0; i < n_m; i++) {
        double s = 0.0;
        for (int j = 0; j < n_in; j++) s += M[3 * i + j] * tau[j];
        m[i] = s;
        if (fabs(s) > limit) over = 1;
    }
    if (!over) return;
    for (int i = 0; i < n_m; i++) m[i] = fmin(fmax(m[i], -limit), limit);
    for (int j = 0; j < n_in; j++) {
        double s = 0.0;
        for (int i = 0; i < n_m; i++) s += A[MOTORS_MAX * j + i] * m[i];
        tau[j] = s;
    }
}

/* StandaloneSimulator.control: kinematics k of plant state x, the reference at t and the
 * controller's torque for the measurement, through the drive's motors. ST_OK, ST_MODEL or
 * ST_CTRL (non-finite torque). */
static int standalone_control(const Sim *S, double t, const double *x, Kin *k, RefSample *ref,
                              double *tau) {
    kinematics(&S->plant, x, k);
    Meas me;
    meas_set(&me, t, k->q_b, k->w_b, x + 13, k->v_r);
    gen_reference(S->ref, t, ref);
    if (control(S->ctrl, &me, ref, tau) != ERR_NONE) return ST_MODEL;
    motor_saturate(S->motor, tau);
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
/* spec checks                                                                                */

static const char *sim_check(const double *p) {
    const char *e = model_check(p);
    if (!e) e = gen_controller_check(p + MODEL_SIZE);
    if (!e) e = gen_reference_check(p + MODEL_SIZE + CTRL_SIZE);
    if (e) return e;
    const double *d = p + MODEL_SIZE + CTRL_SIZE + REF_SIZE;
    if (!(isfinite(d[0]) && d[0] >= 0.0)) return "sim spec: the motor limit must be finite and >= 0";
    if (d[0] > 0.0) {
        if (!((d[1] == 2.0 || d[1] == 3.0) && d[2] >= 1.0 && d[2] <= MOTORS_MAX && d[2] == (int)d[2]))
            return "sim spec: the motors need 2 or 3 inputs and 1 to 4 driven wheels";
        for (int i = 3; i < MOTOR_SIZE; i++)
            if (!isfinite(d[i])) return "sim spec: the motor maps must be finite";
    }
    const double *o = d + MOTOR_SIZE;
    if (!(isfinite(o[0]) && o[0] > 0 && isfinite(o[1]) && o[1] > 0))
        return "sim spec: rtol and atol must be positive and finite";
    if (!(o[2] > 0)) return "sim spec: max_step must be positive";
    if (!isfinite(o[3])) return "sim spec: cos_fall must be finite";
    return NULL;
}

/* the map spec's indices against the lengths of qpos, qvel and ctrl */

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
    const char *e = gen_controller_check(BD(B[0]));
    if (!e) e = gen_reference_check(BD(B[1]));
    if (e) {
        spec_error(e);
        goto done;
    }
    RefSample rs;
    gen_reference(BD(B[1]), t, &rs);
    Meas me;
    const double *mv = BD(B[2]);
    meas_set(&me, t, mv, mv + 4, mv + 7, mv + 10);
    res = PyLong_FromLong(control(BD(B[0]), &me, &rs, BD(B[3])));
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
    const char *e = gen_reference_check(BD(B[0]));
    if (e) {
        spec_error(e);
        goto done;
    }
    RefSample rs;
    gen_reference(BD(B[0]), t, &rs);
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

static PyObject *py_abi(PyObject *self, PyObject *unused) {
    return Py_BuildValue("(iiiiii)", CORE_ABI, MODEL_SIZE, CTRL_SIZE, REF_SIZE, SIM_SIZE,
                         REC_COLS);
}

/* the spec layout of each compiled controller and reference, by kind (model/laws.py's
 * signature; fast.py compares them with the classes it packs, to find a stale build) */
static PyObject *py_layouts(PyObject *self, PyObject *unused) {
    PyObject *c = PyTuple_New(GEN_N_CONTROLLERS), *r = PyTuple_New(GEN_N_REFERENCES);
    if (!c || !r) goto fail;
    for (int i = 0; i < GEN_N_CONTROLLERS; i++) {
        PyObject *u = PyUnicode_FromString(GEN_CTRL_LAYOUTS[i]);
        if (!u) goto fail;
        PyTuple_SET_ITEM(c, i, u);
    }
    for (int i = 0; i < GEN_N_REFERENCES; i++) {
        PyObject *u = PyUnicode_FromString(GEN_REF_LAYOUTS[i]);
        if (!u) goto fail;
        PyTuple_SET_ITEM(r, i, u);
    }
    return Py_BuildValue("(NN)", c, r);
fail:
    Py_XDECREF(c);
    Py_XDECREF(r);
    return NULL;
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
    {"abi", py_abi, METH_NOARGS, "layout constants"},
    {"layouts", py_layouts, METH_NOARGS, "the compiled laws' spec layouts, by kind"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef moduledef = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_core",
    .m_doc = "Compiled fast path of ballbot.model (see fast.py).",
    .m_size = -1,
    .m_methods = methods,
};

PyMODINIT_FUNC PyInit__core(void) { return PyModule_Create(&moduledef); }

