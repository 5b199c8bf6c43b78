/* Pure-C timing loops for tools/spikes/bench.py (not part of the package).
 * - core_loop: the EXISTING hand-written model/_core.c derivative (what py_derivative does after
 *   its buffer checks: parse the spec, kinematics, the reduced model_solve, derivative_from);
 * - fn_loop: any generated function of sym_model.py's signature, through a pointer.
 * Built by bench.py: cc -O2 -ffp-contract=off -fPIC -shared -I<python include> -I<repo>/model */
#include "_core.c"

int core_loop(const double *spec, const double *x, const double *tau, double *out, long n) {
    int s = 0;
    for (long i = 0; i < n; i++) {
        Model m;
        Kin k;
        Sol so;
        model_parse(spec, &m);
        kinematics(&m, x, &k);
        s |= model_solve(&m, &k, tau, NULL, &so);
        derivative_from(&k, &so, out);
    }
    return s;
}

int core_inverse_loop(const double *spec, const double *x, const double *target, double *out, long n) {
    int s = 0;
    for (long i = 0; i < n; i++) {
        Model m;
        Kin k;
        Sol so;
        model_parse(spec, &m);
        kinematics(&m, x, &k);
        s |= model_solve(&m, &k, NULL, target, &so);
        memcpy(out, so.tau_b, 3 * sizeof(double));
    }
    return s;
}

typedef int (*gen_fn)(const double *, const double *, const double *, double *);

int fn_loop(gen_fn f, const double *p, const double *x, const double *tau, double *out, long n) {
    int s = 0;
    for (long i = 0; i < n; i++) s |= f(p, x, tau, out);
    return s;
}
