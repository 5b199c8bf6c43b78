/* ballbot's compiled core, shared part: what model/_core.c (the standalone model and its
 * closed loop, the extension ballbot.model._core) and mjcf/_loop.c (the MuJoCo closed loop and
 * state map, ballbot.mjcf._loop) both compile. Static functions only: each extension holds its
 * own copy, and neither calls into the other.
 *
 * The same equations as model/spatial.py, controllers.py and references.py (the straightforward
 * reference implementation), arranged for speed:
 *
 *  - M U = N of thesis (3.35)/(3.44)/(3.52) is not assembled as the 25/26-unknown system. The
 *    momentum, force and acceleration unknowns are eliminated by substitution (they enter
 *    linearly with identity or 1/m blocks), leaving the 6 angular accelerations (ω̇_b, ω̇_r)
 *    plus the compensator torques (τ_rz, τ_bz) and, for inverse dynamics, the input torques:
 *    a 6–10 unknown system solved by Gaussian elimination with partial pivoting. The
 *    substitution is exact algebra, so the solution equals the big system's to round-off. It is
 *    generated from model/equations.py (_generated.h).
 *  - The control laws and references are not written here: each is traced from its one Python
 *    text (model/controllers.py, model/references.py; tools/codegen.py) into _laws.h. What is
 *    here are the primitives they call (the swing–twist chart and its rates, the solves).
 *
 * No Python object but buffers crosses this boundary: every configuration arrives as a flat
 * float64 "spec" array packed by model/fast.py (and mjcf/plant.py), whose layout constants
 * mirror the ones here. tests/test_fast.py checks every entry point against the Python
 * implementation. */
#ifndef BALLBOT_CORE_H
#define BALLBOT_CORE_H
#define PY_SSIZE_T_CLEAN
#include <Python.h> /* first, as Python asks */

/* The control laws and references, each traced from its one text in model/controllers.py and
 * model/references.py (tools/codegen.py, model/trace.py): gen_control_law, gen_reference,
 * their spec checks and GEN_CTRL_SIZE, GEN_REF_SIZE. */
#include "_laws.h"

#define CTRL_SIZE GEN_CTRL_SIZE
#define REF_SIZE GEN_REF_SIZE

/* controller.torque(meas, ref): writes τ_b (3), each component clipped to ±torque_limit
 * (controllers._Saturating; the spec's second entry, 0 for none) */
static int control(const double *c, const Meas *me, const RefSample *ref, double *tau_b) {
    int err = gen_control_law(c, me, ref, tau_b);
    double limit = c[1];
    if (err == ERR_NONE && limit > 0.0)
        for (int i = 0; i < 3; i++) /* a NaN stays NaN (np.clip's), to be reported as such */
            if (!isnan(tau_b[i])) tau_b[i] = fmin(fmax(tau_b[i], -limit), limit);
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

/* what a controller measures at time t (controllers.Measurement) */
static void meas_set(Meas *me, double t, const double *q_b, const double *w_b, const double *p_r,
                     const double *v_r) {
    me->t = t;
    memcpy(me->q_b, q_b, sizeof me->q_b);
    memcpy(me->w_b, w_b, sizeof me->w_b);
    memcpy(me->p_r, p_r, sizeof me->p_r);
    memcpy(me->v_r, v_r, sizeof me->v_r);
}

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

static PyObject *spec_error(const char *e) {
    PyErr_SetString(PyExc_ValueError, e);
    return NULL;
}

#endif /* BALLBOT_CORE_H */
