/* ballbot.mjcf._loop — the MuJoCo closed loop and the state map, compiled.
 *
 * plant.MuJoCoSimulator.run's loop (the measurement through the state map, the reference, the
 * controller, mj_step) without returning to Python, and the state map's MuJoCo -> thesis
 * conversion. mj_step is called through the function pointer mjcf/plant.py takes from the very
 * library the mujoco bindings load: no MuJoCo header is included. The controllers, references
 * and numerics are model/_core.h's (the same text as ballbot.model._core's). */
/* the shared part's functions this extension does not call (the model's solves and RK45's
 * helpers) are not slips here */
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#include "../model/_core.h"

#define LOOP_ABI 2 /* bumped with any change of the map or loop spec (mjcf/plant.py checks it) */

/* ---------------------------------------------------------------------------------------- */
/* MuJoCo state map (mjcf/mapping.py) and the MuJoCo closed loop (mjcf/plant.py)            */

/* The state map's spec: Map, map_parse, MAP_SIZE and each field's offset GEN_MAP_<name>, generated
 * from mjcf/mapping.py's MAP_FIELDS (tools/codegen.py). */
#include "_map.h"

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


static const char *map_check(const double *p, Py_ssize_t nq, Py_ssize_t nv, Py_ssize_t nu) {
    for (int i = 0; i < MAP_SIZE; i++)
        if (!isfinite(p[i])) return "map spec: an entry is not finite";
    if (!is_index(p[GEN_MAP_form], 0, 2)) return "map spec: form must be 0 (tree) or 1 (free body)";
    int tree = p[GEN_MAP_form] == 0;
    int qw = tree ? 4 : 7, vw = tree ? 3 : 6; /* a ball joint's or a free joint's width */
    if (!is_index(p[GEN_MAP_ball_qpos], 0, nq - qw + 1) ||
        !is_index(p[GEN_MAP_robot_qpos], 0, nq - qw + 1) ||
        !is_index(p[GEN_MAP_ball_dof], 0, nv - vw + 1) ||
        !is_index(p[GEN_MAP_robot_dof], 0, nv - vw + 1))
        return "map spec: a joint index lies outside qpos/qvel";
    if (tree)
        for (int i = 0; i < 3; i++)
            if (!is_index(p[GEN_MAP_slide_qpos + i], 0, nq) ||
                !is_index(p[GEN_MAP_slide_dof + i], 0, nv))
                return "map spec: a slide joint index lies outside qpos/qvel";
    if (!is_index(p[GEN_MAP_nu], 0, 17)) return "map spec: nu must be 0..16";
    double n_ctrl = nu < p[GEN_MAP_nu] ? (double)nu : p[GEN_MAP_nu];
    for (int i = 0; i < 3; i++)
        if (!is_index(p[GEN_MAP_motor + i], -1, n_ctrl))
            return "map spec: a motor index lies outside ctrl";
    return NULL;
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
    if (!e) e = gen_controller_check(sp + MAP_SIZE);
    if (!e) e = gen_reference_check(sp + MAP_SIZE + CTRL_SIZE);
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
    map_parse(sp, &M);
    const double *C = sp + MAP_SIZE, *R = sp + MAP_SIZE + CTRL_SIZE; /* their specs */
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
        meas_set(&me, t, k.q_b, k.w_b, k.p_r, k.v_r);
        RefSample rs;
        gen_reference(R, t, &rs);
        double tau[3];
        int rc = control(C, &me, &rs, tau);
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
    return Py_BuildValue("(iiiii)", LOOP_ABI, CTRL_SIZE, REF_SIZE, MAP_SIZE, MJ_SPEC_SIZE);
}

static PyMethodDef methods[] = {
    {"to_thesis", (PyCFunction)(void (*)(void))py_to_thesis, METH_FASTCALL, "MuJoCo -> thesis"},
    {"mj_loop", (PyCFunction)(void (*)(void))py_mj_loop, METH_FASTCALL, "MuJoCo closed loop"},
    {"abi", py_abi, METH_NOARGS, "layout constants"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef moduledef = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_loop",
    .m_doc = "The compiled MuJoCo closed loop of ballbot.mjcf (see plant.py).",
    .m_size = -1,
    .m_methods = methods,
};

PyMODINIT_FUNC PyInit__loop(void) { return PyModule_Create(&moduledef); }
