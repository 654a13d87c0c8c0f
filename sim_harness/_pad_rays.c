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

static int buffers(PyObject *args, const char *fmt, Py_buffer *o, Py_buffer *gap, Py_buffer *edge, double *p, Py_ssize_t *n) {
    if (!PyArg_ParseTuple(args, fmt, o, p, p + 1, p + 2, p + 3, p + 4, p + 5, gap, edge))
        return -1;
    *n = gap->len / (Py_ssize_t)sizeof(double);
    if (o->len != 3 * gap->len || edge->len != gap->len) {
        PyBuffer_Release(o); PyBuffer_Release(gap); PyBuffer_Release(edge);
        PyErr_SetString(PyExc_ValueError, "origins must be (3, N) and gap, edge (N,) float64");
        return -1;
    }
    return 0;
}

static PyObject *box_hits(PyObject *self, PyObject *args) {
    Py_buffer ob, gb, eb;
    double p[6];
    Py_ssize_t n;
    if (buffers(args, "y*ddddddw*w*", &ob, &gb, &eb, p, &n) < 0)
        return NULL;
    const double *ox = (const double *)ob.buf, *oy = ox + n, *oz = oy + n;
    double *gap = (double *)gb.buf, *edge = (double *)eb.buf;
    const double d[3] = {p[0], p[1], p[2]}, h[3] = {p[3], p[4], p[5]};
    Py_BEGIN_ALLOW_THREADS  /* the buffers stay held: other threads (a planner) may run meanwhile */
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
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&ob); PyBuffer_Release(&gb); PyBuffer_Release(&eb);
    Py_RETURN_NONE;
}

static PyObject *cylinder_hits(PyObject *self, PyObject *args) {
    Py_buffer ob, gb, eb;
    double p[6];
    Py_ssize_t n;
    if (buffers(args, "y*ddddddw*w*", &ob, &gb, &eb, p, &n) < 0)
        return NULL;
    const double *ox = (const double *)ob.buf, *oy = ox + n, *oz = oy + n;
    double *gap = (double *)gb.buf, *edge = (double *)eb.buf;
    /* a = d0**2 + d1**2 comes from the caller, computed as numpy computes it (its scalar power is not d0 * d0) */
    const double d0 = p[0], d1 = p[1], d2 = p[2], r = p[3], hh = p[4], a = p[5];
    const double rr = r * r, a4 = 4 * a, a2 = 2 * a;
    Py_BEGIN_ALLOW_THREADS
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
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&ob); PyBuffer_Release(&gb); PyBuffer_Release(&eb);
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"box_hits", box_hits, METH_VARARGS,
     "box_hits(o, d0, d1, d2, h0, h1, h2, gap, edge): rays o (3, N) against the box of half extents h."},
    {"cylinder_hits", cylinder_hits, METH_VARARGS,
     "cylinder_hits(o, d0, d1, d2, r, hh, a, gap, edge): rays o (3, N) against the cylinder about z (a = d0**2 + d1**2)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_pad_rays", "The pad ray cast's inner loops.", -1, methods};

PyMODINIT_FUNC PyInit__pad_rays(void) { return PyModule_Create(&module); }
