/* Grown convex polygons and capsules: sim_shapes.py_shape_gap and py_hull,
 * sim_clearance.py_capsule_gap, the loop of sim_glide.py_self_points. */

#include "kernel.h"

/* A shape (points, radius) into a Poly; 0 when the fast path cannot take it. */
int as_poly(PyObject *shape, Poly *out) {
    if (!PyTuple_CheckExact(shape) || PyTuple_GET_SIZE(shape) != 2)
        return 0;
    PyObject *pts = PyTuple_GET_ITEM(shape, 0);
    if (!as_double(PyTuple_GET_ITEM(shape, 1), &out->r))
        return 0;
    if (!PyList_CheckExact(pts) && !PyTuple_CheckExact(pts))
        return 0;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(pts);
    if (n < 1 || n > MAXPTS)
        return 0;
    PyObject **items = PySequence_Fast_ITEMS(pts);
    for (Py_ssize_t k = 0; k < n; k++)
        if (!as_point(items[k], &out->x[k], &out->y[k]))
            return 0;
    out->n = (int)n;
    return 1;
}

/* ---- shape_gap ------------------------------------------------------------------------ */

/* sim_shapes._ends: edge e of an n-gon runs from point ec(e) to point ee(e). */
static inline int ecount(int n) { return n <= 2 ? 1 : n; }
static inline int ec(int n, int e) { (void)n; return e; }
static inline int ee(int n, int e) { return n == 1 ? 0 : (e + 1) % n; }

/* sim_shapes._sides: side[v * ne + e] of point v of p against edge e of q; the least
 * squared distance of a point of p to an edge of q. */
static double sides(const Poly *p, const Poly *q, double *side) {
    int ne = ecount(q->n);
    double sax[MAXPTS], say[MAXPTS], sbx[MAXPTS], sby[MAXPTS], sab2[MAXPTS];
    for (int e = 0; e < ne; e++) {
        int c = ec(q->n, e), d = ee(q->n, e);
        double ax = q->x[c], ay = q->y[c];
        double abx = q->x[d] - ax, aby = q->y[d] - ay;
        sax[e] = ax; say[e] = ay; sbx[e] = abx; sby[e] = aby;
        sab2[e] = abx * abx + aby * aby;
    }
    double best = INFINITY;
    for (int v = 0; v < p->n; v++) {
        double px = p->x[v], py = p->y[v];
        for (int e = 0; e < ne; e++) {
            double ax = sax[e], ay = say[e], abx = sbx[e], aby = sby[e], ab2 = sab2[e];
            double apx = px - ax, apy = py - ay;
            side[v * ne + e] = abx * apy - aby * apx;
            double t = ab2 > 0.0 ? (apx * abx + apy * aby) / ab2 : 0.0;
            double d;
            if (t <= 0.0) {
                d = apx * apx + apy * apy;
            } else if (t >= 1.0) {
                apx -= abx;
                apy -= aby;
                d = apx * apx + apy * apy;
            } else {
                apx -= t * abx;
                apy -= t * aby;
                d = apx * apx + apy * apy;
            }
            if (d < best)
                best = d;
        }
    }
    return best;
}

/* Python's min(row) >= 0.0 over one row of sides. */
static inline int row_inside(const double *row, int n) {
    double m = row[0];
    for (int k = 1; k < n; k++)
        if (row[k] < m)
            m = row[k];
    return m >= 0.0;
}

double gap_of(const Poly *p, const Poly *q) {
    double need = p->r + q->r;
    int nep = ecount(p->n), neq = ecount(q->n);
    double sp[MAXPTS * MAXPTS], sq[MAXPTS * MAXPTS];
    double d2 = sides(p, q, sp);
    if (q->n >= 3)
        for (int v = 0; v < p->n; v++)
            if (row_inside(sp + v * neq, neq))
                return -need;
    double d2q = sides(q, p, sq);
    if (p->n >= 3)
        for (int v = 0; v < q->n; v++)
            if (row_inside(sq + v * nep, nep))
                return -need;
    for (int i = 0; i < nep; i++) {
        const double *sa = sp + ec(p->n, i) * neq, *sb = sp + ee(p->n, i) * neq;
        for (int j = 0; j < neq; j++) {
            double d1 = sa[j], dd = sb[j];
            if ((d1 > 0.0 && 0.0 > dd) || (d1 < 0.0 && 0.0 < dd)) {
                double d3 = sq[ec(q->n, j) * nep + i], d4 = sq[ee(q->n, j) * nep + i];
                if ((d3 > 0.0 && 0.0 > d4) || (d3 < 0.0 && 0.0 < d4))
                    return 0.0 - need;
            }
        }
    }
    return sqrt(d2q < d2 ? d2q : d2) - need;
}

PyObject *k_shape_gap(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    Poly p, q;
    if (nargs != 2 || !as_poly(args[0], &p) || !as_poly(args[1], &q))
        return reference(py_shape_gap, args, nargs);
    return PyFloat_FromDouble(gap_of(&p, &q));
}

/* ---- hull ------------------------------------------------------------------------------ */

/* sim_shapes.hull on n points (their objects and values): the hull's objects, in order. */
static PyObject *hull_of(PyObject **objs, const double *x0, const double *y0, Py_ssize_t n) {
    /* sorted(set(points)): a stable sort, then of each run of equal points the first given
     * (set keeps the first of equal members; tuples compare by ==, then <). */
    int idx[MAXPTS];
    for (int k = 0; k < n; k++) {
        int j = k;
        while (j > 0) {
            int o = idx[j - 1];
            if (x0[k] < x0[o] || (x0[k] == x0[o] && y0[k] < y0[o])) {
                idx[j] = o;
                j--;
            } else {
                break;
            }
        }
        idx[j] = k;
    }
    int m = 0;
    int pts[MAXPTS];
    for (int k = 0; k < n; k++) {
        int v = idx[k];
        if (m && x0[pts[m - 1]] == x0[v] && y0[pts[m - 1]] == y0[v])
            continue;
        pts[m++] = v;
    }
    PyObject *res;
    if (m <= 2) {
        res = PyList_New(m);
        if (res == NULL)
            return NULL;
        for (int k = 0; k < m; k++) {
            Py_INCREF(objs[pts[k]]);
            PyList_SET_ITEM(res, k, objs[pts[k]]);
        }
        return res;
    }
    int lower[MAXPTS], upper[MAXPTS];
    int nl = 0, nu = 0;
    for (int pass = 0; pass < 2; pass++) {
        int *out = pass ? upper : lower;
        int no = 0;
        for (int s = 0; s < m; s++) {
            int p = pts[pass ? m - 1 - s : s];
            while (no >= 2) {
                int o1 = out[no - 1], o2 = out[no - 2];
                if (((x0[o1] - x0[o2]) * (y0[p] - y0[o2]) - (y0[o1] - y0[o2]) * (x0[p] - x0[o2]))
                        > 0)
                    break;
                no--;
            }
            out[no++] = p;
        }
        if (pass)
            nu = no;
        else
            nl = no;
    }
    res = PyList_New(nl - 1 + nu - 1);
    if (res == NULL)
        return NULL;
    int k = 0;
    for (int s = 0; s < nl - 1; s++, k++) {
        Py_INCREF(objs[lower[s]]);
        PyList_SET_ITEM(res, k, objs[lower[s]]);
    }
    for (int s = 0; s < nu - 1; s++, k++) {
        Py_INCREF(objs[upper[s]]);
        PyList_SET_ITEM(res, k, objs[upper[s]]);
    }
    return res;
}

/* The hull of a sequence of points, or NULL with *fallback set when the fast path cannot
 * take it (the caller asks the reference). */
PyObject *try_hull(PyObject *points, int *fallback) {
    double x[MAXPTS], y[MAXPTS];
    *fallback = 1;
    if (!PyList_CheckExact(points) && !PyTuple_CheckExact(points))
        return NULL;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(points);
    if (n > MAXPTS)
        return NULL;
    PyObject **items = PySequence_Fast_ITEMS(points);
    for (Py_ssize_t k = 0; k < n; k++) {
        if (!as_point(items[k], &x[k], &y[k]) || isnan(x[k]) || isnan(y[k]))
            return NULL;
    }
    *fallback = 0;
    return hull_of(items, x, y, n);
}

PyObject *k_hull(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs == 1) {
        int fallback;
        PyObject *res = try_hull(args[0], &fallback);
        if (!fallback)
            return res;
    }
    return reference(py_hull, args, nargs);
}

/* ---- capsules -------------------------------------------------------------------------- */

static inline double pt_seg2(double px, double py, double ax, double ay, double abx,
                             double aby, double ab2) {
    double apx = px - ax, apy = py - ay;
    double t = ab2 > 0.0 ? (apx * abx + apy * aby) / ab2 : 0.0;
    if (t <= 0.0)
        return apx * apx + apy * apy;
    if (t >= 1.0) {
        apx -= abx;
        apy -= aby;
        return apx * apx + apy * apy;
    }
    apx -= t * abx;
    apy -= t * aby;
    return apx * apx + apy * apy;
}

/* sim_clearance.seg_distance */
static double seg_distance(double ax, double ay, double bx, double by, double cx, double cy,
                           double dx, double dy) {
    double abx = bx - ax, aby = by - ay, cdx = dx - cx, cdy = dy - cy;
    double d1 = cdx * (ay - cy) - cdy * (ax - cx);
    double d2 = cdx * (by - cy) - cdy * (bx - cx);
    double d3 = abx * (cy - ay) - aby * (cx - ax);
    double d4 = abx * (dy - ay) - aby * (dx - ax);
    if (((d1 > 0.0 && 0.0 > d2) || (d1 < 0.0 && 0.0 < d2))
            && ((d3 > 0.0 && 0.0 > d4) || (d3 < 0.0 && 0.0 < d4)))
        return 0.0;
    double ab2 = abx * abx + aby * aby, cd2 = cdx * cdx + cdy * cdy;
    double m = pt_seg2(ax, ay, cx, cy, cdx, cdy, cd2), v;
    if ((v = pt_seg2(bx, by, cx, cy, cdx, cdy, cd2)) < m) m = v;
    if ((v = pt_seg2(cx, cy, ax, ay, abx, aby, ab2)) < m) m = v;
    if ((v = pt_seg2(dx, dy, ax, ay, abx, aby, ab2)) < m) m = v;
    return sqrt(m);
}

static inline double mn(double a, double b) { return b < a ? b : a; }
static inline double mx(double a, double b) { return b > a ? b : a; }

/* sim_clearance.capsule_gap on (ax, ay, bx, by, r) of each. */
static double capsule(const double *s, const double *t) {
    double need = s[4] + t[4];
    double lb = mn(t[0], t[2]) - mx(s[0], s[2]), v;
    if ((v = mn(s[0], s[2]) - mx(t[0], t[2])) > lb) lb = v;
    if ((v = mn(t[1], t[3]) - mx(s[1], s[3])) > lb) lb = v;
    if ((v = mn(s[1], s[3]) - mx(t[1], t[3])) > lb) lb = v;
    lb = lb - need;
    if (lb > exact_within)
        return lb;
    return seg_distance(s[0], s[1], s[2], s[3], t[0], t[1], t[2], t[3]) - need;
}

static int as_seg(PyObject *o, double *out) {
    if (!PyTuple_CheckExact(o) || PyTuple_GET_SIZE(o) < 5)
        return 0;
    for (int k = 0; k < 5; k++)
        if (!as_double(PyTuple_GET_ITEM(o, k), &out[k]))
            return 0;
    return 1;
}

PyObject *k_capsule_gap(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    double s[5], t[5];
    if (nargs != 2 || !as_seg(args[0], s) || !as_seg(args[1], t))
        return reference(py_capsule_gap, args, nargs);
    return PyFloat_FromDouble(capsule(s, t));
}

/* self_points(solved, sx, sy, l1, l2, heading, half, rad, grip, wrist_r, upper_r): the loop
 * of sim_glide.self_gap over the points solved, or None when the fast path cannot take
 * them (the caller runs the loop itself). */
PyObject *k_self_points(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    double v[10];
    if (nargs != 11 || !PyList_CheckExact(args[0]))
        Py_RETURN_NONE;
    for (int k = 0; k < 10; k++)
        if (!as_double(args[k + 1], &v[k]))
            Py_RETURN_NONE;
    double sx = v[0], sy = v[1], l1 = v[2], l2 = v[3], heading = v[4], half = v[5];
    double rad = v[6], grip = v[7], wrist_r = v[8], upper_r = v[9];
    PyObject *solved = args[0];
    Py_ssize_t n = PyList_GET_SIZE(solved);
    double out = INFINITY;
    for (Py_ssize_t k = 0; k < n; k++) {
        PyObject *q = PyList_GET_ITEM(solved, k);
        double q1, q2, q3;
        if (!PyTuple_CheckExact(q) || PyTuple_GET_SIZE(q) != 3
                || !as_double(PyTuple_GET_ITEM(q, 0), &q1)
                || !as_double(PyTuple_GET_ITEM(q, 1), &q2)
                || !as_double(PyTuple_GET_ITEM(q, 2), &q3))
            Py_RETURN_NONE;
        if (!isfinite(q1) || !isfinite(q2) || !isfinite(q3))
            Py_RETURN_NONE;  /* math.cos raises on inf: the reference says how */
        double a1 = (heading + q1) * rad;
        double a2 = a1 + q2 * rad;
        double ex = sx + l1 * cos(a1), ey = sy + l1 * sin(a1);
        double wx = ex + l2 * cos(a2), wy = ey + l2 * sin(a2);
        double yaw = (heading + q1 + q2 + q3) * rad;
        double w[5] = {wx, wy, wx + grip * cos(yaw), wy + grip * sin(yaw), wrist_r};
        double u[5] = {sx, sy, ex, ey, upper_r};
        double g = capsule(w, u);
        if (g < out) {
            out = g;
            if (g - half <= 0.0)
                break;
        }
    }
    return PyFloat_FromDouble(out - half);
}


