/* The pad ray cast's inner loops (sim_harness/pad_geometry.py), compiled.
 *
 * Each function takes ray origins o (3, N: rows x, y, z, C-contiguous float64) and one direction d
 * in a primitive's frame, intersects every ray with the primitive and, where the ray hits it
 * nearer than gap[i] so far, writes its entry distance to gap[i] and the entry point's distance
 * from its face boundary (clamped at 0) to edge[i] (both m). The arithmetic is, operation for
 * operation, that of the numpy reference in pad_geometry.py (_box, _cylinder and ray_hits's
 * update): the same IEEE double operations in the same order, no contraction into fused
 * multiply-adds (-ffp-contract=off), libm's hypot where numpy calls np.hypot. tests/test_pad_model.py checks the two bit for bit.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

/* Entry/exit parameters of a ray through the slab |x| <= h (o: the origin's coordinate, d the direction's). */
static inline void slab(double o, double d, double h, double *tn, double *tf) {
    if (fabs(d) < 1e-12) {
        int inside = fabs(o) <= h;
        *tn = inside ? -INFINITY : INFINITY;
        *tf = inside ? INFINITY : -INFINITY;
        return;
    }
    double t1 = (-h - o) / d, t2 = (h - o) / d;
    if (d > 0) { *tn = t1; *tf = t2; } else { *tn = t2; *tf = t1; }
}

/* numpy's maximum/minimum on non-NaN doubles */
static inline double maxd(double a, double b) { return a >= b ? a : b; }
static inline double mind(double a, double b) { return a <= b ? a : b; }

static inline void keep(double tn, double tf, double e, double *gap, double *edge, Py_ssize_t i) {
    if (tn <= tf && tf > 0 && tn < gap[i]) {
        gap[i] = tn;
        edge[i] = maxd(e, 0.0);
    }
}

/* One call's arguments: the origins' rows, six doubles, and the gap and edge arrays it updates. */
typedef struct {
    Py_buffer ob, gb, eb;
    const double *ox, *oy, *oz;
    double *gap, *edge, p[6];
    Py_ssize_t n;
} Rays;

static int parse(PyObject *args, Rays *r) {
    if (!PyArg_ParseTuple(args, "y*ddddddw*w*", &r->ob, r->p, r->p + 1, r->p + 2, r->p + 3, r->p + 4, r->p + 5, &r->gb, &r->eb))
        return -1;
    r->n = r->gb.len / (Py_ssize_t)sizeof(double);
    if (r->ob.len != 3 * r->gb.len || r->eb.len != r->gb.len) {
        PyBuffer_Release(&r->ob); PyBuffer_Release(&r->gb); PyBuffer_Release(&r->eb);
        PyErr_SetString(PyExc_ValueError, "origins must be (3, N) and gap, edge (N,) float64");
        return -1;
    }
    r->ox = (const double *)r->ob.buf;
    r->oy = r->ox + r->n;
    r->oz = r->oy + r->n;
    r->gap = (double *)r->gb.buf;
    r->edge = (double *)r->eb.buf;
    return 0;
}

static void box_loop(const Rays *R) {
    const double *ox = R->ox, *oy = R->oy, *oz = R->oz, *p = R->p;
    const double d[3] = {p[0], p[1], p[2]}, h[3] = {p[3], p[4], p[5]};
    double *gap = R->gap, *edge = R->edge;
    const Py_ssize_t n = R->n;
    for (Py_ssize_t i = 0; i < n; i++) {
        const double o[3] = {ox[i], oy[i], oz[i]};
        double tn, tf, a, b;
        int face = 0;
        slab(o[0], d[0], h[0], &tn, &tf);
        for (int k = 1; k < 3; k++) {
            slab(o[k], d[k], h[k], &a, &b);
            if (a > tn) face = k;
            tn = maxd(tn, a);
            tf = mind(tf, b);
        }
        if (!(tn <= tf && tf > 0))
            continue;
        double hit = isfinite(tn) ? tn : 0.0, e = INFINITY;
        for (int k = 0; k < 3; k++) {
            double x = o[k] + hit * d[k];
            if (face != k) e = mind(e, h[k] - fabs(x));
        }
        keep(tn, tf, e, gap, edge, i);
    }
}

static void cylinder_loop(const Rays *R) {
    const double *ox = R->ox, *oy = R->oy, *oz = R->oz, *p = R->p;
    /* a = d0**2 + d1**2 comes from the caller, computed as numpy computes it (its scalar power is not d0 * d0) */
    const double d0 = p[0], d1 = p[1], d2 = p[2], r = p[3], hh = p[4], a = p[5];
    const double rr = r * r, a4 = 4 * a, a2 = 2 * a;
    double *gap = R->gap, *edge = R->edge;
    const Py_ssize_t n = R->n;
    for (Py_ssize_t i = 0; i < n; i++) {
        double c = (ox[i] * ox[i] + oy[i] * oy[i]) - rr, tn, tf;
        if (a < 1e-12) {
            if (!(c <= 0)) continue;
            tn = -INFINITY;
            tf = INFINITY;
        } else {
            double b = 2 * (ox[i] * d0 + oy[i] * d1);
            double disc = b * b - a4 * c;
            if (!(disc >= 0)) continue;
            double sq = sqrt(disc);
            tn = (-b - sq) / a2;
            tf = (-b + sq) / a2;
        }
        double z1, z2;
        slab(oz[i], d2, hh, &z1, &z2);
        int side = tn >= z1;
        double t_in = maxd(tn, z1), t_out = mind(tf, z2);
        double hit = isfinite(t_in) ? t_in : 0.0, e;
        if (side)
            e = hh - fabs(oz[i] + hit * d2);
        else
            e = r - hypot(ox[i] + hit * d0, oy[i] + hit * d1);
        keep(t_in, t_out, e, gap, edge, i);
    }
}

/* Parse, run ``loop`` without the GIL (the buffers stay held: a planner thread may run meanwhile), release. */
static PyObject *run(PyObject *args, void (*loop)(const Rays *)) {
    Rays R;
    if (parse(args, &R) < 0)
        return NULL;
    Py_BEGIN_ALLOW_THREADS
    loop(&R);
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&R.ob); PyBuffer_Release(&R.gb); PyBuffer_Release(&R.eb);
    Py_RETURN_NONE;
}

static PyObject *box_hits(PyObject *self, PyObject *args) { return run(args, box_loop); }

static PyObject *cylinder_hits(PyObject *self, PyObject *args) { return run(args, cylinder_loop); }



static PyMethodDef methods[] = {
    {"box_hits", box_hits, METH_VARARGS,
     "box_hits(o, d0, d1, d2, h0, h1, h2, gap, edge): rays o (3, N) against the box of half extents h."},
    {"cylinder_hits", cylinder_hits, METH_VARARGS,
     "cylinder_hits(o, d0, d1, d2, r, hh, a, gap, edge): rays o (3, N) against the cylinder about z (a = d0**2 + d1**2)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_pad_rays", "The pad ray cast's inner loops.", -1, methods};

PyMODINIT_FUNC PyInit__pad_rays(void) { return PyModule_Create(&module); }
