/* The optional compiled accelerator of the YuMi's glide planning (episodic_yumi.kernel).
 *
 * Each function here does the very float operations of its Python reference, in the same
 * order, so every result is the same double, to the bit (the clearance odometer and the
 * state hash run on them): sim_shapes.py_hull and py_shape_gap, sim_sweep.Swept.py_gap (with
 * Swept.node) and GlideGaps.py_gap, sim_clearance.py_capsule_gap, sim_glide.py_self_points
 * and py_zone_ticks, sim_profile.py_solve_points and py_glide_plan, and
 * ArmKinematics.points_of over many joints. Built with -O2 -ffp-contract=off and no
 * fast-math (no fused multiply-add, no reassociation), sin and cos called one by one (no
 * sincos); libm's sin, cos, atan2 and sqrt are those math calls, math.remainder is
 * CPython's own algorithm, and a sum is Python's own sum(). Python's min(a, b) keeps a
 * unless b < a, max(a, b) keeps a unless b > a; the code spells that out wherever the
 * reference calls them.
 *
 * Anything the fast path does not take as it is (a coordinate or radius that is not a
 * float, a point that is not a pair, too many points, NaN in a hull or a sort, a value the
 * reference would raise on) goes to the Python reference, registered by the module that
 * has it (setup), so the answer is always the reference's. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#define MAXPTS 32  /* more points: the reference */

static PyObject *py_hull;       /* sim_shapes.py_hull */
static PyObject *py_shape_gap;  /* sim_shapes.py_shape_gap */
static PyObject *py_swept_gap;  /* sim_sweep.Swept.py_gap */
static PyObject *py_capsule_gap;  /* sim_clearance.py_capsule_gap */
static double exact_within = 30.0;  /* sim_clearance.EXACT_WITHIN */
static long exact_run = 4;          /* sim_sweep.EXACT_RUN */
static PyObject *s_nodes, *s_node, *s_boxes, *s_shapes, *s_pts, *s_radii, *s_last;

typedef struct {
    int n;
    double x[MAXPTS], y[MAXPTS];
    double r;
} Poly;

/* A float's value; 0 when it is not exactly a float (the caller falls back). */
static inline int as_double(PyObject *o, double *out) {
    if (!PyFloat_CheckExact(o))
        return 0;
    *out = PyFloat_AS_DOUBLE(o);
    return 1;
}

/* The point pair (x, y) of a 2-tuple of floats; 0 when it is something else. */
static inline int as_point(PyObject *p, double *x, double *y) {
    if (!PyTuple_CheckExact(p) || PyTuple_GET_SIZE(p) != 2)
        return 0;
    return as_double(PyTuple_GET_ITEM(p, 0), x) && as_double(PyTuple_GET_ITEM(p, 1), y);
}

/* A shape (points, radius) into a Poly; 0 when the fast path cannot take it. */
static int as_poly(PyObject *shape, Poly *out) {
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

/* The reference f on these arguments (RuntimeError before setup). */
static PyObject *reference(PyObject *f, PyObject *const *args, Py_ssize_t nargs) {
    if (f == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "_sweep_kernel: setup() not called");
        return NULL;
    }
    return PyObject_Vectorcall(f, args, nargs, NULL);
}


/* Tuples and lists made directly (Py_BuildValue parses its format on every call). A new
 * reference, NULL on an error; the items given are borrowed. */
static PyObject *floats(int list, int n, const double *v) {
    PyObject *o = list ? PyList_New(n) : PyTuple_New(n);
    if (o == NULL)
        return NULL;
    for (int k = 0; k < n; k++) {
        PyObject *f = PyFloat_FromDouble(v[k]);
        if (f == NULL) {
            Py_DECREF(o);
            return NULL;
        }
        if (list)
            PyList_SET_ITEM(o, k, f);
        else
            PyTuple_SET_ITEM(o, k, f);
    }
    return o;
}

static inline PyObject *float_pair(double x, double y) {
    double v[2] = {x, y};
    return floats(0, 2, v);
}

static PyObject *objects(int list, int n, PyObject *const *items) {
    PyObject *o = list ? PyList_New(n) : PyTuple_New(n);
    if (o == NULL)
        return NULL;
    for (int k = 0; k < n; k++) {
        Py_INCREF(items[k]);
        if (list)
            PyList_SET_ITEM(o, k, items[k]);
        else
            PyTuple_SET_ITEM(o, k, items[k]);
    }
    return o;
}

static PyObject *int_pair(long a, long b) {
    PyObject *x = PyLong_FromLong(a), *y = x != NULL ? PyLong_FromLong(b) : NULL;
    PyObject *t = y != NULL ? PyTuple_New(2) : NULL;
    if (t == NULL) {
        Py_XDECREF(x);
        Py_XDECREF(y);
        return NULL;
    }
    PyTuple_SET_ITEM(t, 0, x);
    PyTuple_SET_ITEM(t, 1, y);
    return t;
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

static double gap_of(const Poly *p, const Poly *q) {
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

static PyObject *k_shape_gap(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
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
static PyObject *try_hull(PyObject *points, int *fallback) {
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

static PyObject *k_hull(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs == 1) {
        int fallback;
        PyObject *res = try_hull(args[0], &fallback);
        if (!fallback)
            return res;
    }
    return reference(py_hull, args, nargs);
}

/* ---- Swept.gap ------------------------------------------------------------------------- */

typedef struct {
    PyObject *swept, *nodes, *target, *box_obj, *i_obj;
    Py_ssize_t i;
    Poly t;
    double box[4];
} Sweep;

/* A number as the reference computes with it: a float, or an int a double holds exactly
 * (int + float converts the int first); 0 for anything else. */
static inline int as_number(PyObject *o, double *out) {
    if (PyFloat_CheckExact(o)) {
        *out = PyFloat_AS_DOUBLE(o);
        return 1;
    }
    if (!PyLong_CheckExact(o))
        return 0;
    int overflow;
    long long v = PyLong_AsLongLongAndOverflow(o, &overflow);
    if (overflow || v > (1LL << 53) || v < -(1LL << 53))
        return 0;
    *out = (double)v;
    return 1;
}

static inline int attr_number(PyObject *obj, PyObject *name, double *out) {
    PyObject *v = PyObject_GetAttr(obj, name);
    if (v == NULL)
        return -1;
    int ok = as_number(v, out);
    Py_DECREF(v);
    return ok;
}

static inline int pair_numbers(PyObject *p, double *x, double *y) {
    return PyTuple_CheckExact(p) && PyTuple_GET_SIZE(p) == 2
           && as_number(PyTuple_GET_ITEM(p, 0), x) && as_number(PyTuple_GET_ITEM(p, 1), y);
}

static inline double min3(double a, double b, double c) {
    if (b < a) a = b;
    if (c < a) a = c;
    return a;
}
static inline double max3(double a, double b, double c) {
    if (b > a) a = b;
    if (c > a) a = c;
    return a;
}
static inline double min4(double a, double b, double c, double d) {
    return min3(a, b, c) > d ? d : min3(a, b, c);
}
static inline double max4(double a, double b, double c, double d) {
    return max3(a, b, c) < d ? d : max3(a, b, c);
}

static PyObject *node_type;  /* sim_sweep._Node */
static double upper_r = 65.0, fore_r = 60.0, wrist_r = 45.0, rad = 0.017453292519943295;
static PyObject *s_q1s, *s_slack, *s_shoulder, *s_l1, *s_heading, *s_points, *s_g;

/* Swept.node(a, b) made here: the same floats, in a _Node of the same lists and tuples.
 * A new reference; Py_None (a new reference) when the fast path cannot take the swept's
 * values (the caller asks Swept.node). */
static PyObject *make_node(Sweep *s, long a, long b, PyObject *key) {
    PyObject *sw = s->swept, *q1s = NULL, *points = NULL, *shoulder = NULL, *g = NULL;
    PyObject *node = NULL, *res = Py_None;
    double slack, l1, heading, sx, sy, gx, gy, xa, ya, xb, yb;
    int ok;
    if ((ok = attr_number(sw, s_slack, &slack)) == 1 && (ok = attr_number(sw, s_l1, &l1)) == 1)
        ok = attr_number(sw, s_heading, &heading);
    if (ok < 0)
        return NULL;
    if (!ok || node_type == NULL)
        return Py_NewRef(Py_None);
    q1s = PyObject_GetAttr(sw, s_q1s);
    if (q1s != NULL)
        points = PyObject_GetAttr(sw, s_points);
    if (points != NULL)
        shoulder = PyObject_GetAttr(sw, s_shoulder);
    if (shoulder != NULL)
        g = PyObject_GetAttr(sw, s_g);
    if (g == NULL) {
        res = NULL;
        goto done;
    }
    if (!PyList_CheckExact(q1s) || !PyList_CheckExact(points) || b >= PyList_GET_SIZE(q1s)
            || b >= PyList_GET_SIZE(points) || a >= b || !pair_numbers(shoulder, &sx, &sy)
            || !pair_numbers(g, &gx, &gy))
        goto done;
    double lo, hi;
    if (!as_number(PyList_GET_ITEM(q1s, a), &lo))
        goto done;
    hi = lo;
    for (long k = a + 1; k <= b; k++) {  /* min(q1s[a:b + 1]), max(...) */
        double v;
        if (!as_number(PyList_GET_ITEM(q1s, k), &v))
            goto done;
        if (v < lo) lo = v;
        if (v > hi) hi = v;
    }
    PyObject *pa = PyList_GET_ITEM(points, a), *pb = PyList_GET_ITEM(points, b);
    if (!PyTuple_CheckExact(pa) || PyTuple_GET_SIZE(pa) < 3 || !PyTuple_CheckExact(pb)
            || PyTuple_GET_SIZE(pb) < 3)
        goto done;
    PyObject *wa = PyTuple_GET_ITEM(pa, 2), *wb = PyTuple_GET_ITEM(pb, 2);
    if (!pair_numbers(wa, &xa, &ya) || !pair_numbers(wb, &xb, &yb))
        goto done;
    /* _elbows */
    double an = (heading + (lo - slack)) * rad, bn = (heading + (hi + slack)) * rad;
    if (!isfinite(an) || !isfinite(bn))
        goto done;  /* math.cos raises on inf: the reference says how */
    double sag = l1 * (1.0 - cos((bn - an) / 2.0));
    double x1 = sx + l1 * cos(an), y1 = sy + l1 * sin(an);
    double x2 = sx + l1 * cos(bn), y2 = sy + l1 * sin(bn);
    double tax = xa + gx, tay = ya + gy, tbx = xb + gx, tby = yb + gy;
    double r1 = upper_r + sag, r2 = fore_r + sag, r3 = wrist_r;
    res = NULL;
    PyObject *e1 = float_pair(x1, y1), *e2 = float_pair(x2, y2);
    PyObject *ta = float_pair(tax, tay), *tb = float_pair(tbx, tby);
    PyObject *pts = NULL, *radii = NULL, *boxes = NULL, *shapes = NULL;
    if (e1 && e2 && ta && tb) {
        PyObject *p0[3] = {shoulder, e1, e2}, *p1[4] = {e1, e2, wa, wb},
                 *p2[4] = {wa, ta, wb, tb};
        PyObject *l[3] = {objects(1, 3, p0), objects(1, 4, p1), objects(1, 4, p2)};
        if (l[0] && l[1] && l[2])
            pts = objects(1, 3, l);
        for (int k = 0; k < 3; k++)
            Py_XDECREF(l[k]);
    }
    if (pts) {
        double r[3] = {r1, r2, r3};
        radii = floats(1, 3, r);
    }
    if (radii) {
        double b0[4] = {min3(sx, x1, x2) - r1, min3(sy, y1, y2) - r1, max3(sx, x1, x2) + r1,
                        max3(sy, y1, y2) + r1};
        double b1[4] = {min4(x1, x2, xa, xb) - r2, min4(y1, y2, ya, yb) - r2,
                        max4(x1, x2, xa, xb) + r2, max4(y1, y2, ya, yb) + r2};
        double b2[4] = {min4(xa, tax, xb, tbx) - r3, min4(ya, tay, yb, tby) - r3,
                        max4(xa, tax, xb, tbx) + r3, max4(ya, tay, yb, tby) + r3};
        PyObject *t[3] = {floats(0, 4, b0), floats(0, 4, b1), floats(0, 4, b2)};
        if (t[0] && t[1] && t[2])
            boxes = objects(1, 3, t);
        for (int k = 0; k < 3; k++)
            Py_XDECREF(t[k]);
    }
    if (boxes) {
        PyObject *none[3] = {Py_None, Py_None, Py_None};
        shapes = objects(1, 3, none);
    }
    if (shapes) {
        PyTypeObject *tp = (PyTypeObject *)node_type;
        PyObject *empty = PyTuple_New(0);
        node = empty ? tp->tp_new(tp, empty, NULL) : NULL;
        Py_XDECREF(empty);
    }
    if (node && PyObject_SetAttr(node, s_pts, pts) == 0
            && PyObject_SetAttr(node, s_radii, radii) == 0
            && PyObject_SetAttr(node, s_boxes, boxes) == 0
            && PyObject_SetAttr(node, s_shapes, shapes) == 0
            && PyDict_SetItem(s->nodes, key, node) == 0)
        res = Py_NewRef(node);
    Py_XDECREF(node);
    Py_XDECREF(e1);
    Py_XDECREF(e2);
    Py_XDECREF(ta);
    Py_XDECREF(tb);
    Py_XDECREF(pts);
    Py_XDECREF(radii);
    Py_XDECREF(boxes);
    Py_XDECREF(shapes);
    Py_XDECREF(q1s);
    Py_XDECREF(points);
    Py_XDECREF(shoulder);
    Py_XDECREF(g);
    return res;
done:
    Py_XDECREF(q1s);
    Py_XDECREF(points);
    Py_XDECREF(shoulder);
    Py_XDECREF(g);
    return res == NULL ? NULL : Py_NewRef(res);
}

/* The node of run (a, b), a new reference (made here, or by Swept.node when the fast path
 * cannot take the swept's values). */
static PyObject *node_of(Sweep *s, long a, long b) {
    PyObject *key = int_pair(a, b);
    if (key == NULL)
        return NULL;
    PyObject *node = PyDict_GetItemWithError(s->nodes, key);
    if (node != NULL && node != Py_None) {
        Py_DECREF(key);
        Py_INCREF(node);
        return node;
    }
    if (PyErr_Occurred()) {
        Py_DECREF(key);
        return NULL;
    }
    node = make_node(s, a, b, key);
    Py_DECREF(key);
    if (node != Py_None)
        return node;
    Py_DECREF(node);
    return PyObject_CallMethod(s->swept, "node", "ll", a, b);
}

/* Node.shape(i): the hull of the capsule's points, made once and kept in the node. A
 * borrowed reference (the node's list holds it). */
static PyObject *shape_of(PyObject *node, Py_ssize_t i) {
    PyObject *shapes = PyObject_GetAttr(node, s_shapes);
    if (shapes == NULL)
        return NULL;
    if (!PyList_CheckExact(shapes) || PyList_GET_SIZE(shapes) <= i) {
        Py_DECREF(shapes);
        PyErr_SetString(PyExc_TypeError, "_Node.shapes: a list of three expected");
        return NULL;
    }
    PyObject *got = PyList_GET_ITEM(shapes, i);
    if (got == Py_None) {
        PyObject *pts = PyObject_GetAttr(node, s_pts), *radii = NULL, *h = NULL;
        if (pts != NULL)
            radii = PyObject_GetAttr(node, s_radii);
        if (radii != NULL) {
            PyObject *p = PySequence_GetItem(pts, i);
            if (p != NULL) {
                int fallback;
                h = try_hull(p, &fallback);
                if (fallback)
                    h = reference(py_hull, &p, 1);
                Py_DECREF(p);
            }
        }
        if (h != NULL) {
            PyObject *r = PySequence_GetItem(radii, i);
            if (r != NULL) {
                got = PyTuple_Pack(2, h, r);
                Py_DECREF(r);
            } else {
                got = NULL;
            }
            Py_DECREF(h);
        } else {
            got = NULL;
        }
        Py_XDECREF(pts);
        Py_XDECREF(radii);
        if (got == NULL || PyList_SetItem(shapes, i, got) < 0) {  /* steals got */
            Py_DECREF(shapes);
            return NULL;
        }
    }
    Py_DECREF(shapes);
    return got;
}

/* The reference on run (a, b), for a node the fast path cannot take. */
static int gap_py(Sweep *s, long a, long b, double *out) {
    if (py_swept_gap == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "_sweep_kernel: setup() not called");
        return -1;
    }
    PyObject *res = PyObject_CallFunction(py_swept_gap, "OOOOll", s->swept, s->i_obj, s->target,
                                          s->box_obj, a, b);
    if (res == NULL)
        return -1;
    *out = PyFloat_AsDouble(res);
    Py_DECREF(res);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

/* Swept.gap over points a..b: 0, or -1 with an exception set. */
static int gap_rec(Sweep *s, long a, long b, double *out) {
    PyObject *node = node_of(s, a, b);
    if (node == NULL)
        return -1;
    PyObject *boxes = PyObject_GetAttr(node, s_boxes);
    if (boxes == NULL) {
        Py_DECREF(node);
        return -1;
    }
    double nb[4];
    PyObject *bx = (PyList_CheckExact(boxes) && PyList_GET_SIZE(boxes) > s->i)
                       ? PyList_GET_ITEM(boxes, s->i) : NULL;
    int ok = bx != NULL && PyTuple_CheckExact(bx) && PyTuple_GET_SIZE(bx) == 4;
    for (int k = 0; ok && k < 4; k++)
        ok = as_double(PyTuple_GET_ITEM(bx, k), &nb[k]);
    Py_DECREF(boxes);
    if (!ok) {
        Py_DECREF(node);
        return gap_py(s, a, b, out);
    }
    const double *box = s->box;
    double g = box[0] - nb[2], v;  /* box_gap: max of the four, in order */
    if ((v = nb[0] - box[2]) > g) g = v;
    if ((v = box[1] - nb[3]) > g) g = v;
    if ((v = nb[1] - box[3]) > g) g = v;
    if (g > 0.0) {
        Py_DECREF(node);
        *out = g;
        return 0;
    }
    if (b - a > exact_run) {
        g = -INFINITY;
    } else {
        PyObject *shape = shape_of(node, s->i);
        if (shape == NULL) {
            Py_DECREF(node);
            return -1;
        }
        Poly p;
        if (!as_poly(shape, &p)) {
            Py_DECREF(node);
            return gap_py(s, a, b, out);
        }
        g = gap_of(&p, &s->t);
        if (g > 0.0 || b - a == 1) {
            Py_DECREF(node);
            *out = g;
            return 0;
        }
    }
    Py_DECREF(node);
    long mid = (a + b) / 2;
    double left, right;
    if (gap_rec(s, a, mid, &left) < 0)
        return -1;
    if (left <= 0.0) {
        *out = left;
        return 0;
    }
    if (gap_rec(s, mid, b, &right) < 0)
        return -1;
    *out = right < left ? right : left;
    return 0;
}

/* swept_gap(swept, i, target, box, a, b): Swept.gap. */
static PyObject *k_swept_gap(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 6)
        return reference(py_swept_gap, args, nargs);
    Sweep s;
    s.swept = args[0];
    s.i_obj = args[1];
    s.target = args[2];
    s.box_obj = args[3];
    int ok = PyLong_CheckExact(args[1]) && PyLong_CheckExact(args[4])
             && PyLong_CheckExact(args[5]) && as_poly(args[2], &s.t)
             && PyTuple_CheckExact(args[3]) && PyTuple_GET_SIZE(args[3]) == 4;
    for (int k = 0; ok && k < 4; k++)
        ok = as_double(PyTuple_GET_ITEM(args[3], k), &s.box[k]);
    if (!ok)
        return reference(py_swept_gap, args, nargs);
    s.i = PyLong_AsSsize_t(args[1]);
    long a = PyLong_AsLong(args[4]), b = PyLong_AsLong(args[5]);
    if (PyErr_Occurred())
        return NULL;
    if (s.i < 0 || s.i > 2 || a < 0)
        return reference(py_swept_gap, args, nargs);
    if (b < 0) {
        PyObject *last = PyObject_GetAttr(s.swept, s_last);
        if (last == NULL)
            return NULL;
        b = PyLong_AsLong(last);
        Py_DECREF(last);
        if (b == -1 && PyErr_Occurred())
            return NULL;
    }
    s.nodes = PyObject_GetAttr(s.swept, s_nodes);
    if (s.nodes == NULL)
        return NULL;
    if (!PyDict_CheckExact(s.nodes)) {
        Py_DECREF(s.nodes);
        return reference(py_swept_gap, args, nargs);
    }
    double g;
    int rc = gap_rec(&s, a, b, &g);
    Py_DECREF(s.nodes);
    return rc < 0 ? NULL : PyFloat_FromDouble(g);
}


/* ---- GlideGaps.gap --------------------------------------------------------------------- */

static PyObject *py_box_of;  /* sim_shapes.box_of */
static PyObject *builtin_min, *builtin_max, *builtin_sum, *small_zero, *small_one, *small_minus_one;
static PyObject *s_gaps, *s__swept, *s_pairs, *s__at_once, *s__whole, *s__group_of, *s_groups,
    *s_members, *s_shape, *s_box, *s_body, *s_left, *s_order, *s_all, *s_least, *s_root;

/* Swept.gap(i, target, box) of the kernel (the recursion above). */
static PyObject *sweep(PyObject *own, PyObject *i, PyObject *target, PyObject *box) {
    PyObject *args[6] = {own, i, target, box, small_zero, small_minus_one};
    return k_swept_gap(NULL, args, 6);
}

/* g <= 0.0, as Python compares: 1, 0, or -1 on an error. */
static int touches(PyObject *g) {
    if (PyFloat_CheckExact(g))
        return PyFloat_AS_DOUBLE(g) <= 0.0;
    PyObject *zero = PyFloat_FromDouble(0.0);
    if (zero == NULL)
        return -1;
    int r = PyObject_RichCompareBool(g, zero, Py_LE);
    Py_DECREF(zero);
    return r;
}

/* The at-once gap of capsule i against (shape, box), kept under key in at_once: a new
 * reference. */
static PyObject *at_once_gap(PyObject *at_once, PyObject *key, PyObject *own, PyObject *i,
                             PyObject *shape, PyObject *box) {
    PyObject *g = PyDict_GetItemWithError(at_once, key);
    if (g != NULL && g != Py_None)
        return Py_NewRef(g);
    if (PyErr_Occurred())
        return NULL;
    g = sweep(own, i, shape, box);
    if (g != NULL && PyDict_SetItem(at_once, key, g) < 0)
        Py_CLEAR(g);
    return g;
}

/* The other arm's whole glide as one shape and its box (GlideGaps._whole): a new reference. */
static PyObject *whole_of(PyObject *other) {
    PyObject *root = PyObject_CallMethodNoArgs(other, s_root);
    if (root == NULL)
        return NULL;
    PyObject *pts = PyList_New(0), *res = NULL;
    for (int k = 0; pts != NULL && k < 3; k++) {
        PyObject *sh = PyObject_CallMethod(root, "shape", "i", k);
        PyObject *p = sh != NULL && PyTuple_Check(sh) && PyTuple_GET_SIZE(sh) >= 1
                          ? PyTuple_GET_ITEM(sh, 0) : NULL;
        int ok = 0;
        if (p != NULL) {  /* pts.extend(p) */
            Py_ssize_t at = PyList_GET_SIZE(pts);
            ok = PyList_SetSlice(pts, at, at, p) == 0;
        } else if (sh != NULL) {
            PyErr_SetString(PyExc_TypeError, "_Node.shape: a (points, radius) pair expected");
        }
        Py_XDECREF(sh);
        if (!ok)
            Py_CLEAR(pts);
    }
    PyObject *radii = pts != NULL ? PyObject_GetAttr(root, s_radii) : NULL;
    PyObject *h = NULL, *r = NULL, *shape = NULL, *box = NULL;
    if (radii != NULL)
        h = k_hull(NULL, &pts, 1);
    if (h != NULL)
        r = PyObject_CallOneArg(builtin_max, radii);
    if (r != NULL)
        shape = PyTuple_Pack(2, h, r);
    if (shape != NULL)
        box = PyObject_CallOneArg(py_box_of, shape);
    if (box != NULL)
        res = PyTuple_Pack(2, shape, box);
    Py_XDECREF(box);
    Py_XDECREF(shape);
    Py_XDECREF(r);
    Py_XDECREF(h);
    Py_XDECREF(radii);
    Py_XDECREF(pts);
    Py_DECREF(root);
    return res;
}

/* The kind-0 pair: capsule i against the other arm's capsule j (the whole arm first). */
static PyObject *arm_gap(PyObject *found, PyObject *at_once, PyObject *own, PyObject *other,
                         PyObject *i, PyObject *j) {
    PyObject *whole = PyObject_GetAttr(found, s__whole);
    if (whole == NULL)
        return NULL;
    if (whole == Py_None) {
        Py_DECREF(whole);
        whole = whole_of(other);
        if (whole == NULL || PyObject_SetAttr(found, s__whole, whole) < 0) {
            Py_XDECREF(whole);
            return NULL;
        }
    }
    PyObject *key = PyTuple_Pack(2, i, small_minus_one), *g = NULL;
    if (key != NULL && PyTuple_Check(whole) && PyTuple_GET_SIZE(whole) == 2)
        g = at_once_gap(at_once, key, own, i, PyTuple_GET_ITEM(whole, 0),
                        PyTuple_GET_ITEM(whole, 1));
    Py_XDECREF(key);
    Py_DECREF(whole);
    int t = g != NULL ? touches(g) : -1;
    if (t <= 0)
        return t < 0 ? (Py_XDECREF(g), NULL) : g;
    Py_DECREF(g);
    PyObject *root = PyObject_CallMethodNoArgs(other, s_root);
    if (root == NULL)
        return NULL;
    PyObject *sh = PyObject_CallMethodOneArg(root, s_shape, j), *boxes = NULL, *bx = NULL;
    if (sh != NULL)
        boxes = PyObject_GetAttr(root, s_boxes);
    if (boxes != NULL)
        bx = PyObject_GetItem(boxes, j);
    g = bx != NULL ? sweep(own, i, sh, bx) : NULL;
    Py_XDECREF(bx);
    Py_XDECREF(boxes);
    Py_XDECREF(sh);
    Py_DECREF(root);
    return g;
}

/* The kind-3 pair: capsule i against obstacle j (its group first). */
static PyObject *obstacle_gap(PyObject *found, PyObject *at_once, PyObject *own, PyObject *i,
                              PyObject *j) {
    PyObject *group_of = PyObject_GetAttr(found, s__group_of);
    if (group_of == NULL)
        return NULL;
    if (!PyDict_CheckExact(group_of)) {
        Py_DECREF(group_of);
        PyErr_SetString(PyExc_TypeError, "GlideGaps._group_of: a dict expected");
        return NULL;
    }
    if (PyDict_GET_SIZE(group_of) == 0) {  /* {k: grp for grp in groups for k, _, _ in ...} */
        PyObject *groups = PyObject_GetAttr(found, s_groups), *it = NULL, *grp;
        if (groups != NULL)
            it = PyObject_GetIter(groups);
        while (it != NULL && (grp = PyIter_Next(it)) != NULL) {
            PyObject *members = PyObject_GetAttr(grp, s_members), *mi = NULL, *m;
            if (members != NULL)
                mi = PyObject_GetIter(members);
            int bad = mi == NULL;
            while (!bad && (m = PyIter_Next(mi)) != NULL) {
                PyObject *k = PySequence_GetItem(m, 0);
                bad = k == NULL || PyDict_SetItem(group_of, k, grp) < 0;
                Py_XDECREF(k);
                Py_DECREF(m);
            }
            bad = bad || PyErr_Occurred();
            Py_XDECREF(mi);
            Py_XDECREF(members);
            Py_DECREF(grp);
            if (bad)
                Py_CLEAR(it);
        }
        int failed = it == NULL || PyErr_Occurred();
        Py_XDECREF(it);
        Py_XDECREF(groups);
        if (failed) {
            Py_DECREF(group_of);
            return NULL;
        }
    }
    PyObject *grp = PyDict_GetItemWithError(group_of, j);  /* borrowed */
    if (grp == NULL) {
        if (!PyErr_Occurred())
            PyErr_SetObject(PyExc_KeyError, j);
        Py_DECREF(group_of);
        return NULL;
    }
    Py_INCREF(grp);
    Py_DECREF(group_of);
    PyObject *id = PyLong_FromVoidPtr(grp);  /* id(grp) */
    PyObject *key = id != NULL ? PyTuple_Pack(2, i, id) : NULL;
    PyObject *shape = key != NULL ? PyObject_GetAttr(grp, s_shape) : NULL;
    PyObject *box = shape != NULL ? PyObject_GetAttr(grp, s_box) : NULL;
    PyObject *g = box != NULL ? at_once_gap(at_once, key, own, i, shape, box) : NULL;
    Py_XDECREF(box);
    Py_XDECREF(shape);
    Py_XDECREF(key);
    Py_XDECREF(id);
    int t = g != NULL ? touches(g) : -1;
    if (t <= 0) {
        Py_DECREF(grp);
        return t < 0 ? (Py_XDECREF(g), NULL) : g;
    }
    Py_DECREF(g);
    g = NULL;
    PyObject *members = PyObject_GetAttr(grp, s_members), *it = NULL, *m;
    Py_DECREF(grp);
    if (members != NULL)
        it = PyObject_GetIter(members);
    while (it != NULL && g == NULL && (m = PyIter_Next(it)) != NULL) {
        if (PyTuple_Check(m) && PyTuple_GET_SIZE(m) == 3) {
            int eq = PyObject_RichCompareBool(PyTuple_GET_ITEM(m, 0), j, Py_EQ);
            if (eq > 0)
                g = sweep(own, i, PyTuple_GET_ITEM(m, 1), PyTuple_GET_ITEM(m, 2));
            if (eq < 0 || (eq > 0 && g == NULL)) {
                Py_DECREF(m);
                break;
            }
        }
        Py_DECREF(m);
    }
    if (g == NULL && !PyErr_Occurred())
        PyErr_SetNone(PyExc_StopIteration);  /* next() of nothing, as the reference */
    Py_XDECREF(it);
    Py_XDECREF(members);
    return g;
}

/* What GlideGaps.gap does once all pairs are measured: keep them as a list, the least, and
 * let the shapes go. */
static int all_measured(PyObject *found, PyObject *gaps) {
    PyObject *order = PyObject_GetAttr(found, s_order);
    if (order == NULL)
        return -1;
    PyObject *seq = PySequence_Fast(order, "GlideGaps.order: a sequence expected");
    Py_DECREF(order);
    if (seq == NULL)
        return -1;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
    PyObject *all = PyList_New(n), *values = PyList_New(n);
    int rc = all != NULL && values != NULL ? 0 : -1;
    for (Py_ssize_t k = 0; rc == 0 && k < n; k++) {
        PyObject *key = PySequence_Fast_GET_ITEM(seq, k);
        PyObject *g = PyObject_GetItem(gaps, key);
        PyObject *pair = g != NULL ? PyTuple_Pack(2, key, g) : NULL;
        if (pair == NULL) {
            Py_XDECREF(g);
            rc = -1;
            break;
        }
        PyList_SET_ITEM(all, k, pair);
        PyList_SET_ITEM(values, k, g);  /* steals g */
    }
    PyObject *least = rc == 0 ? PyObject_CallOneArg(builtin_min, values) : NULL;
    PyObject *at_once = least != NULL ? PyDict_New() : NULL;
    PyObject *group_of = at_once != NULL ? PyDict_New() : NULL;
    if (group_of == NULL || PyObject_SetAttr(found, s_all, all) < 0
            || PyObject_SetAttr(found, s_least, least) < 0
            || PyObject_SetAttr(found, s__swept, Py_None) < 0
            || PyObject_SetAttr(found, s__whole, Py_None) < 0
            || PyObject_SetAttr(found, s__at_once, at_once) < 0
            || PyObject_SetAttr(found, s__group_of, group_of) < 0)
        rc = -1;
    Py_XDECREF(group_of);
    Py_XDECREF(at_once);
    Py_XDECREF(least);
    Py_XDECREF(values);
    Py_XDECREF(all);
    Py_DECREF(seq);
    return rc;
}

/* glide_gap(found, n, swept): GlideGaps.gap, the same values (the same objects) kept in the
 * same places. */
static PyObject *k_glide_gap(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "glide_gap(found, n, swept)");
        return NULL;
    }
    PyObject *found = args[0], *n = args[1];
    PyObject *gaps = PyObject_GetAttr(found, s_gaps);
    if (gaps == NULL)
        return NULL;
    if (!PyDict_CheckExact(gaps)) {
        Py_DECREF(gaps);
        PyErr_SetString(PyExc_TypeError, "GlideGaps.gaps: a dict expected");
        return NULL;
    }
    PyObject *g = PyDict_GetItemWithError(gaps, n);
    if (g != NULL && g != Py_None) {
        Py_DECREF(gaps);
        return Py_NewRef(g);
    }
    g = NULL;
    PyObject *swept = NULL, *pairs = NULL, *pair = NULL, *at_once = NULL;
    if (PyErr_Occurred())
        goto out;
    swept = PyObject_GetAttr(found, s__swept);
    if (swept == Py_None) {
        Py_DECREF(swept);
        swept = PyObject_CallNoArgs(args[2]);
        if (swept != NULL && PyObject_SetAttr(found, s__swept, swept) < 0)
            Py_CLEAR(swept);
    }
    if (swept == NULL)
        goto out;
    if (!PyTuple_Check(swept) || PyTuple_GET_SIZE(swept) != 2) {
        PyErr_SetString(PyExc_TypeError, "GlideGaps._swept: a pair expected");
        goto out;
    }
    PyObject *own = PyTuple_GET_ITEM(swept, 0), *other = PyTuple_GET_ITEM(swept, 1);
    pairs = PyObject_GetAttr(found, s_pairs);
    if (pairs != NULL)
        pair = PyObject_GetItem(pairs, n);
    if (pair == NULL)
        goto out;
    if (!PyTuple_Check(pair) || PyTuple_GET_SIZE(pair) != 3) {
        PyErr_SetString(PyExc_TypeError, "GlideGaps.pairs: (kind, i, j) expected");
        goto out;
    }
    at_once = PyObject_GetAttr(found, s__at_once);
    if (at_once == NULL)
        goto out;
    if (!PyDict_CheckExact(at_once)) {
        PyErr_SetString(PyExc_TypeError, "GlideGaps._at_once: a dict expected");
        goto out;
    }
    PyObject *kind = PyTuple_GET_ITEM(pair, 0), *i = PyTuple_GET_ITEM(pair, 1),
             *j = PyTuple_GET_ITEM(pair, 2);
    long k = PyLong_AsLong(kind);
    if (k == -1 && PyErr_Occurred())
        goto out;
    if (k == 0) {
        g = arm_gap(found, at_once, own, other, i, j);
    } else if (k == 1) {
        PyObject *body = PyObject_GetAttr(found, s_body);
        PyObject *sh = body != NULL ? PySequence_GetItem(body, 0) : NULL;
        PyObject *bx = sh != NULL ? PySequence_GetItem(body, 1) : NULL;
        g = bx != NULL ? sweep(own, i, sh, bx) : NULL;
        Py_XDECREF(bx);
        Py_XDECREF(sh);
        Py_XDECREF(body);
    } else {
        g = obstacle_gap(found, at_once, own, i, j);
    }
    if (g == NULL)
        goto out;
    PyObject *left = NULL, *less = NULL;
    if (PyDict_SetItem(gaps, n, g) < 0 || (left = PyObject_GetAttr(found, s_left)) == NULL
            || (less = PyNumber_Subtract(left, small_one)) == NULL
            || PyObject_SetAttr(found, s_left, less) < 0) {
        Py_XDECREF(left);
        Py_XDECREF(less);
        Py_CLEAR(g);
        goto out;
    }
    int done = PyObject_Not(less);
    Py_DECREF(left);
    Py_DECREF(less);
    if (done < 0 || (done && all_measured(found, gaps) < 0))
        Py_CLEAR(g);
out:
    Py_XDECREF(at_once);
    Py_XDECREF(pair);
    Py_XDECREF(pairs);
    Py_XDECREF(swept);
    Py_DECREF(gaps);
    return g;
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

static PyObject *k_capsule_gap(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    double s[5], t[5];
    if (nargs != 2 || !as_seg(args[0], s) || !as_seg(args[1], t))
        return reference(py_capsule_gap, args, nargs);
    return PyFloat_FromDouble(capsule(s, t));
}

/* self_points(solved, sx, sy, l1, l2, heading, half, rad, grip, wrist_r, upper_r): the loop
 * of sim_glide.self_gap over the points solved, or None when the fast path cannot take
 * them (the caller runs the loop itself). */
static PyObject *k_self_points(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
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


/* ---- the points of a glide plan (sim_profile.py_solve_points) ---------------------------- */

static PyObject *py_solve_points;  /* sim_profile.py_solve_points */
static double deg = 57.29577951308232;  /* sim_line._DEG */
static PyObject *s_sx, *s_sy, *s_l2, *s_sign, *s_r2_lo, *s_r2_hi, *s_q1_lo, *s_q1_hi,
    *s_q3_lo, *s_q3_hi;

/* CPython's math.remainder (m_remainder), for finite x and y != 0. */
static double py_remainder(double x, double y) {
    double absx = fabs(x), absy = fabs(y);
    double m = fmod(absx, absy);
    double c = absy - m, r;
    if (m < c)
        r = m;
    else if (m > c)
        r = -c;
    else
        r = m - 2.0 * fmod(0.5 * (absx - m), absy);
    return copysign(1.0, x) * r;
}

typedef struct {
    double sx, sy, l1, l2, sign, heading, r2_lo, r2_hi, q1_lo, q1_hi, q3_lo, q3_hi;
} Line;

/* A number of a LineStepper: 1, 0 when the fast path cannot take it (an int a product of
 * two does not keep exact), -1 on an error. */
static int line_number(PyObject *line, PyObject *name, double *out) {
    int ok = attr_number(line, name, out);
    return ok == 1 && fabs(*out) >= 67108864.0 ? 0 : ok;  /* 2**26 */
}

static int as_line(PyObject *line, Line *l) {
    PyObject *names[12] = {s_sx, s_sy, s_l1, s_l2, s_sign, s_heading, s_r2_lo, s_r2_hi,
                           s_q1_lo, s_q1_hi, s_q3_lo, s_q3_hi};
    double *slots[12] = {&l->sx, &l->sy, &l->l1, &l->l2, &l->sign, &l->heading, &l->r2_lo,
                         &l->r2_hi, &l->q1_lo, &l->q1_hi, &l->q3_lo, &l->q3_hi};
    for (int k = 0; k < 12; k++) {
        int ok = line_number(line, names[k], slots[k]);
        if (ok != 1)
            return ok;
    }
    return 1;
}

/* LineStepper.solve: 1 with q, 0 for None, -1 when the reference must answer (it raises, or
 * a value the fast path does not take). */
static int line_solve(const Line *l, double c1, double c3, double nx, double ny, double yaw,
                      double *q) {
    double wx = nx - l->sx, wy = ny - l->sy;
    double r2 = wx * wx + wy * wy;
    if (!(l->r2_lo < r2 && r2 < l->r2_hi))
        return 0;
    double l1 = l->l1, l2 = l->l2;
    double k2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    double under = 1.0 - k2 * k2;
    if (!(under >= 0.0))
        return -1;  /* math.sqrt raises */
    double s2 = l->sign * sqrt(under);
    double y2 = l2 * s2, x2 = l1 + l2 * k2;
    if (!isfinite(s2) || !isfinite(k2) || !isfinite(wx) || !isfinite(wy) || !isfinite(y2)
            || !isfinite(x2) || !isfinite(c1) || !isfinite(c3) || !isfinite(yaw))
        return -1;
    double q2 = atan2(s2, k2) * deg;
    double raw = (atan2(wy, wx) - atan2(y2, x2)) * deg - l->heading;
    double q1 = c1 + py_remainder(raw - c1, 360.0);
    if (!(l->q1_lo < q1 && q1 < l->q1_hi))
        return 0;
    double v = yaw - l->heading - q1 - q2 - c3;
    if (!isfinite(v))
        return -1;
    double q3 = c3 + py_remainder(v, 360.0);
    if (!(l->q3_lo < q3 && q3 < l->q3_hi))
        return 0;
    q[0] = q1;
    q[1] = q2;
    q[2] = q3;
    return 1;
}

/* sim_profile._rates: 0, or -1 when the reference must answer (a division by zero). */
static int line_rates(const Line *l, double wx, double wy, double ux, double uy, double *out) {
    double l1 = l->l1, l2 = l->l2;
    double r2 = wx * wx + wy * wy;
    double r = sqrt(r2);
    if (r == 0.0 || r2 == 0.0)
        return -1;
    double dr = (wx * ux + wy * uy) / r;
    double polar = (wx * uy - wy * ux) / r2;
    double c = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    double u = 1.0 - c * c;
    double sin2 = sqrt(1e-12 > u ? 1e-12 : u);
    double den = l1 * l2 * sin2, den1 = 2.0 * l1 * l2 * r * sin2;
    if (den == 0.0 || den1 == 0.0)
        return -1;
    double q2 = -l->sign * r * dr / den;
    double q1 = polar + l->sign * (r2 - l1 * l1 + l2 * l2) / den1 * dr;
    out[0] = fabs(q1) / rad;
    out[1] = fabs(q2) / rad;
    out[2] = fabs(q1 + q2) / rad;
    return 0;
}

#define MOST 64  /* points of a plan; more: the reference */

/* The joints at the n + 1 points and the rates per stretch (py_solve_points) into sq and
 * rt: 1, 0 for None, -1 when the reference must answer. */
static int points_core(const Line *l, double q1, double q3, double x, double y, double yaw,
                       long n, double span, double ux, double uy, double (*sq)[3],
                       double (*rt)[3]) {
    double at[MOST][3];
    int rc = line_solve(l, q1, q3, x, y, yaw, sq[0]);
    if (rc <= 0)
        return rc;
    for (long i = 1; i <= n; i++) {
        double d = (double)i * span;
        rc = line_solve(l, sq[i - 1][0], sq[i - 1][2], x + d * ux, y + d * uy, yaw, sq[i]);
        if (rc <= 0)
            return rc;
    }
    double wx = x - l->sx, wy = y - l->sy;
    double closest = -(wx * ux + wy * uy);
    for (long i = 0; i <= n; i++) {
        double d = (double)i * span;
        if (line_rates(l, wx + d * ux, wy + d * uy, ux, uy, at[i]) < 0)
            return -1;
    }
    double extra[3];
    int have_extra = 0;
    for (long i = 0; i < n; i++) {
        double *r = rt[i];
        for (int k = 0; k < 3; k++) {
            double m = fabs(sq[i + 1][k] - sq[i][k]) / span;
            if (at[i][k] > m) m = at[i][k];
            if (at[i + 1][k] > m) m = at[i + 1][k];
            r[k] = m;
        }
        if ((double)i * span < closest && closest < (double)(i + 1) * span) {
            if (!have_extra) {
                if (line_rates(l, wx + closest * ux, wy + closest * uy, ux, uy, extra) < 0)
                    return -1;
                have_extra = 1;
            }
            for (int k = 0; k < 3; k++)
                if (extra[k] > r[k])
                    r[k] = extra[k];
        }
    }
    return 1;
}

/* A list of n tuples (or lists) of three floats. */
static PyObject *triples(int lists, long n, double (*v)[3]) {
    PyObject *out = PyList_New(n);
    for (long i = 0; out != NULL && i < n; i++) {
        PyObject *t = floats(lists, 3, v[i]);
        if (t == NULL)
            Py_CLEAR(out);
        else
            PyList_SET_ITEM(out, i, t);
    }
    return out;
}

static PyObject *solve_points(PyObject *const *args) {
    /* args: line, q1, q3, x, y, yaw, n, span, ux, uy */
    Line l;
    int ok = as_line(args[0], &l);
    if (ok < 0)
        return NULL;
    double v[9];
    for (int k = 1; ok && k < 10; k++)
        if (k != 6)
            ok = as_double(args[k], &v[k - 1]);
    if (!ok || !PyLong_CheckExact(args[6]))
        return Py_NewRef(Py_NotImplemented);
    long n = PyLong_AsLong(args[6]);
    if (n == -1 && PyErr_Occurred())
        return NULL;
    if (n < 1 || n >= MOST)
        return Py_NewRef(Py_NotImplemented);
    double sq[MOST][3], rt[MOST][3];
    int rc = points_core(&l, v[0], v[1], v[2], v[3], v[4], n, v[6], v[7], v[8], sq, rt);
    if (rc <= 0)
        return rc < 0 ? Py_NewRef(Py_NotImplemented) : Py_NewRef(Py_None);
    PyObject *solved = triples(0, n + 1, sq), *rates = solved ? triples(1, n, rt) : NULL;
    PyObject *res = rates ? PyTuple_Pack(2, solved, rates) : NULL;
    Py_XDECREF(solved);
    Py_XDECREF(rates);
    return res;
}

/* solve_points(line, q1, q3, x, y, yaw, n, span, ux, uy): sim_profile.py_solve_points. */
static PyObject *k_solve_points(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs == 10) {
        PyObject *res = solve_points(args);
        if (res != Py_NotImplemented)
            return res;
        Py_DECREF(res);
    }
    return reference(py_solve_points, args, nargs);
}


/* points_of(sx, sy, l1, l2, heading, rad, joints): ArmKinematics.points_of of each (q1, q2,
 * ...) of joints, a list of (shoulder, elbow, wrist); None when the fast path cannot take
 * them (the caller asks points_of). */
static PyObject *k_points_of(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    double v[6];
    if (nargs != 7 || !PyList_CheckExact(args[6]))
        Py_RETURN_NONE;
    for (int k = 0; k < 6; k++)
        if (!as_number(args[k], &v[k]))
            Py_RETURN_NONE;
    double sx = v[0], sy = v[1], l1 = v[2], l2 = v[3], heading = v[4], r = v[5];
    PyObject *joints = args[6];
    Py_ssize_t n = PyList_GET_SIZE(joints);
    double q[MAXPTS][2];
    if (n > MAXPTS)
        Py_RETURN_NONE;
    for (Py_ssize_t k = 0; k < n; k++) {
        PyObject *j = PyList_GET_ITEM(joints, k);
        if (!PyTuple_CheckExact(j) || PyTuple_GET_SIZE(j) < 2
                || !as_double(PyTuple_GET_ITEM(j, 0), &q[k][0])
                || !as_double(PyTuple_GET_ITEM(j, 1), &q[k][1]))
            Py_RETURN_NONE;
    }
    PyObject *out = PyList_New(n);
    if (out == NULL)
        return NULL;
    for (Py_ssize_t k = 0; k < n; k++) {
        double a1 = (heading + q[k][0]) * r;
        double a2 = a1 + q[k][1] * r;
        if (!isfinite(a1) || !isfinite(a2)) {  /* math.cos raises on inf */
            Py_DECREF(out);
            Py_RETURN_NONE;
        }
        double ex = sx + l1 * cos(a1);
        double ey = sy + l1 * sin(a1);
        PyObject *sh = objects(0, 2, args), *el = float_pair(ex, ey);
        PyObject *wr = float_pair(ex + l2 * cos(a2), ey + l2 * sin(a2)), *t = NULL;
        if (sh && el && wr) {
            PyObject *three[3] = {sh, el, wr};
            t = objects(0, 3, three);
        }
        Py_XDECREF(sh);
        Py_XDECREF(el);
        Py_XDECREF(wr);
        if (t == NULL) {
            Py_DECREF(out);
            return NULL;
        }
        PyList_SET_ITEM(out, k, t);
    }
    return out;
}


/* ---- glide_plan ------------------------------------------------------------------------ */

static PyObject *py_glide_plan, *plan_type;  /* sim_profile.py_glide_plan, GlidePlan */
static double pos_tol = 0.01, speed_threshold = 2.0, interval = 45.0, margin = 0.95,
              grip_len = 40.0;
static long most_points = 16;
static PyObject *s_tcp_max, *s_dt, *s_lim;

/* min(a, b) and max(a, b) of Python on floats. */
static inline double pmin(double a, double b) { return b < a ? b : a; }
static inline double pmax(double a, double b) { return b > a ? b : a; }

/* glide_plan in C: the plan, None, or NotImplemented when the reference must answer. */
static PyObject *glide_plan(PyObject *const *args) {
    /* args: line, q1, q3, x, y, yaw, tx, ty, speed */
    Line l;
    double q1, q3, x, y, yaw, tx, ty, speed, tcp_max, dt, lim[3];
    int ok = as_line(args[0], &l);
    if (ok < 0)
        return NULL;
    ok = ok && as_double(args[1], &q1) && as_double(args[2], &q3) && as_double(args[3], &x)
         && as_double(args[4], &y) && as_double(args[5], &yaw) && as_number(args[6], &tx)
         && as_number(args[7], &ty) && as_number(args[8], &speed);
    if (ok && (ok = attr_number(args[0], s_tcp_max, &tcp_max)) == 1)
        ok = attr_number(args[0], s_dt, &dt);
    if (ok < 0)
        return NULL;
    if (!ok || plan_type == NULL)
        return Py_NewRef(Py_NotImplemented);
    PyObject *lims = PyObject_GetAttr(args[0], s_lim);
    if (lims == NULL)
        return NULL;
    ok = PyTuple_CheckExact(lims) && PyTuple_GET_SIZE(lims) == 3;
    for (int k = 0; ok && k < 3; k++)
        ok = as_number(PyTuple_GET_ITEM(lims, k), &lim[k]);
    Py_DECREF(lims);
    if (!ok)
        return Py_NewRef(Py_NotImplemented);
    double dx = tx - x, dy = ty - y;
    double dist = sqrt(dx * dx + dy * dy);
    double s_max = pmin(speed, tcp_max) * dt;
    if (!isfinite(dist) || !isfinite(s_max))
        return Py_NewRef(Py_NotImplemented);
    if (dist <= pos_tol || s_max <= speed_threshold * dt)
        Py_RETURN_NONE;
    double ux = dx / dist, uy = dy / dist;
    double c = ceil(dist / interval);
    if (!(c < 1e15))
        return Py_NewRef(Py_NotImplemented);
    long n = (long)c;
    if (n < 2)
        n = 2;
    if (most_points < n)
        n = most_points;
    if (n >= MOST)
        return Py_NewRef(Py_NotImplemented);
    double span = dist / (double)n;
    double sq[MOST][3], rt[MOST][3];
    int rc = points_core(&l, q1, q3, x, y, yaw, n, span, ux, uy, sq, rt);
    if (rc <= 0)
        return rc < 0 ? Py_NewRef(Py_NotImplemented) : Py_NewRef(Py_None);
    double lim1 = lim[0] * margin, lim2 = lim[1] * margin, lim3 = lim[2] * margin;
    double speeds[MOST], worst_r1 = 0.0, rel = 0.0;
    for (long i = 0; i < n; i++) {
        double r1 = rt[i][0], r2 = rt[i][1], r3 = rt[i][2];
        double fit = r1 != 0.0 ? lim1 / r1 : INFINITY;
        fit = pmin(fit, r2 != 0.0 ? lim2 / r2 : INFINITY);
        fit = pmin(fit, r3 != 0.0 ? lim3 / r3 : INFINITY);
        speeds[i] = pmin(s_max, fit);
        worst_r1 = pmax(worst_r1, r1 * speeds[i]);
        rel = pmax(rel, (l.l2 * r2 + grip_len * (r2 + r3)) * span * rad);
    }
    /* total = sum(span / s for s in speeds), by Python's own sum */
    PyObject *parts = PyList_New(n);
    if (parts == NULL)
        return NULL;
    for (long i = 0; i < n; i++) {
        if (speeds[i] == 0.0) {  /* ZeroDivisionError: the reference says so */
            Py_DECREF(parts);
            return Py_NewRef(Py_NotImplemented);
        }
        PyObject *f = PyFloat_FromDouble(span / speeds[i]);
        if (f == NULL) {
            Py_DECREF(parts);
            return NULL;
        }
        PyList_SET_ITEM(parts, i, f);
    }
    PyObject *sum = PyObject_CallOneArg(builtin_sum, parts);
    Py_DECREF(parts);
    if (sum == NULL)
        return NULL;
    double total = PyFloat_AsDouble(sum);
    Py_DECREF(sum);
    if (total == -1.0 && PyErr_Occurred())
        return NULL;
    double tc = ceil(total - 1e-9);
    if (!(fabs(tc) < 1e15))
        return Py_NewRef(Py_NotImplemented);
    long ticks = (long)tc;
    double least = speeds[0];
    for (long i = 1; i < n; i++)
        if (speeds[i] < least)
            least = speeds[i];
    if (ticks < 2 || least <= speed_threshold * dt)
        Py_RETURN_NONE;
    double stretch = total / (double)ticks;
    double times[MOST], arcs[MOST], t = 0.0;
    for (long i = 0; i < n; i++) {
        speeds[i] = speeds[i] * stretch;
        if (speeds[i] == 0.0)
            return Py_NewRef(Py_NotImplemented);
        t += span / speeds[i];
        times[i] = t;
        arcs[i] = (double)(i + 1) * span;
    }
    times[n - 1] = (double)ticks;
    arcs[n - 1] = dist;
    double step = speeds[0];
    for (long i = 1; i < n; i++)
        if (speeds[i] > step)
            step = speeds[i];
    double rate = pmax(l.l1 * worst_r1 * rad, step) * 1.05;
    double top = rt[0][0];
    for (long i = 1; i < n; i++)
        if (rt[i][0] > top)
            top = rt[i][0];
    double slack = top * span / 4.0;
    PyObject *a[12] = {PyLong_FromLong(ticks), Py_NewRef(args[6]), Py_NewRef(args[7]),
                       PyFloat_FromDouble(ux), PyFloat_FromDouble(uy),
                       floats(1, (int)n, times), floats(1, (int)n, arcs),
                       floats(1, (int)n, speeds), PyFloat_FromDouble(rate),
                       PyFloat_FromDouble(slack), PyFloat_FromDouble(rel),
                       triples(0, n + 1, sq)};
    PyObject *res = NULL;
    int all = 1;
    for (int k = 0; k < 12; k++)
        all = all && a[k] != NULL;
    if (all)
        res = PyObject_Vectorcall(plan_type, a, 12, NULL);
    for (int k = 0; k < 12; k++)
        Py_XDECREF(a[k]);
    return res;
}

/* glide_plan(line, q1, q3, x, y, yaw, tx, ty, speed): sim_profile.glide_plan. */
static PyObject *k_glide_plan(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs == 9) {
        PyObject *res = glide_plan(args);
        if (res != Py_NotImplemented)
            return res;
        Py_DECREF(res);
    }
    return reference(py_glide_plan, args, nargs);
}


/* method(f): f bound as a method when got from an instance (f(self, ...)), as a Python
 * function would be: a class attribute that is a builtin function is not. */
static PyObject *k_method(PyObject *self, PyObject *f) {
    (void)self;
    return PyInstanceMethod_New(f);
}


/* ---- zone crossings (sim_glide.py_zone_ticks) ------------------------------------------ */

static PyObject *py_zone_ticks;  /* sim_glide.py_zone_ticks */
static PyObject *s_zones, *s_inside, *s_enter, *s_exit, *s_x0, *s_y0, *s_x1, *s_y1, *s_arcs,
    *s_times, *s_speeds;

/* A Rect's x0, y0, x1, y1: 1, 0 when the fast path cannot take them, -1 on an error. */
static int as_rect(PyObject *zone, PyObject *name, double *r) {
    PyObject *rect = PyObject_GetAttr(zone, name);
    if (rect == NULL)
        return -1;
    PyObject *names[4] = {s_x0, s_y0, s_x1, s_y1};
    int ok = 1;
    for (int k = 0; ok == 1 && k < 4; k++)
        ok = attr_number(rect, names[k], &r[k]);
    Py_DECREF(rect);
    return ok;
}

/* zones._clip: 1 with (t0, t1), 0 when the segment misses the rectangle. */
static int clip(const double *r, double x0, double y0, double x1, double y1, double *out) {
    double t0 = 0.0, t1 = 1.0;
    double dx = x1 - x0, dy = y1 - y0;
    double ps[4] = {-dx, dx, -dy, dy};
    double qs[4] = {x0 - r[0], r[2] - x0, y0 - r[1], r[3] - y0};
    for (int k = 0; k < 4; k++) {
        double p = ps[k], q = qs[k];
        if (p == 0.0) {
            if (q < 0.0)
                return 0;
        } else if (p < 0.0) {
            double v = q / p;
            if (v > t0)
                t0 = v;
        } else {
            double v = q / p;
            if (v < t1)
                t1 = v;
        }
        if (t0 > t1)
            return 0;
    }
    out[0] = t0;
    out[1] = t1;
    return 1;
}

/* A list of floats into v (at most most): its length, or -1 when the fast path cannot take
 * it. */
static Py_ssize_t float_list(PyObject *obj, PyObject *name, double *v, Py_ssize_t most) {
    PyObject *l = PyObject_GetAttr(obj, name);
    if (l == NULL)
        return -2;
    Py_ssize_t n = PyList_CheckExact(l) ? PyList_GET_SIZE(l) : -1;
    if (n > most)
        n = -1;
    for (Py_ssize_t k = 0; k < n; k++)
        if (!as_double(PyList_GET_ITEM(l, k), &v[k]))
            n = -1;
    Py_DECREF(l);
    return n;
}

#define MOST_ZONES 64

static PyObject *zone_ticks(PyObject *const *args) {
    /* args: zones (a ZoneIndex), i, x0, y0, x1, y1, plan, end */
    double x0, y0, x1, y1, end;
    if (!PyLong_CheckExact(args[1]) || !as_number(args[2], &x0) || !as_number(args[3], &y0)
            || !as_number(args[4], &x1) || !as_number(args[5], &y1)
            || !as_double(args[7], &end))
        return Py_NewRef(Py_NotImplemented);
    Py_ssize_t i = PyLong_AsSsize_t(args[1]);
    if (i == -1 && PyErr_Occurred())
        return NULL;
    double arcs[MOST], times[MOST], speeds[MOST];
    Py_ssize_t na = float_list(args[6], s_arcs, arcs, MOST);
    Py_ssize_t nt = na >= 0 ? float_list(args[6], s_times, times, MOST) : na;
    Py_ssize_t ns = nt >= 0 ? float_list(args[6], s_speeds, speeds, MOST) : nt;
    if (ns == -2)
        return NULL;
    if (ns < 0 || na < 1 || nt < na || ns < na)
        return Py_NewRef(Py_NotImplemented);
    PyObject *zl = PyObject_GetAttr(args[0], s_zones);
    if (zl == NULL)
        return NULL;
    if (!PyList_CheckExact(zl) || PyList_GET_SIZE(zl) > MOST_ZONES) {
        Py_DECREF(zl);
        return Py_NewRef(Py_NotImplemented);
    }
    Py_ssize_t nz = PyList_GET_SIZE(zl), m = 0;
    double ct[2 * MOST_ZONES];
    long cn[2 * MOST_ZONES];
    int rc = 1;
    for (Py_ssize_t n = 0; rc == 1 && n < nz; n++) {
        PyObject *z = PyList_GET_ITEM(zl, n);
        PyObject *flags = PyObject_GetAttr(z, s_inside);
        if (flags == NULL) {
            rc = -1;
            break;
        }
        PyObject *flag = PyList_CheckExact(flags) && i >= 0 && i < PyList_GET_SIZE(flags)
                             ? PyList_GET_ITEM(flags, i) : NULL;
        int inside = flag != NULL && PyBool_Check(flag) ? flag == Py_True : -1;
        Py_DECREF(flags);
        double enter[4], exit_[4], c[2];
        if (inside < 0 || (rc = as_rect(z, s_enter, enter)) != 1
                || (rc = as_rect(z, s_exit, exit_)) != 1) {
            rc = rc < 0 ? -1 : 0;
            break;
        }
        if (!inside) {
            if (!clip(enter, x0, y0, x1, y1, c))
                continue;
            ct[m] = c[0];
            cn[m++] = (long)n;
        }
        /* z.exit.contains(x1, y1) */
        if (exit_[0] <= x1 && x1 <= exit_[2] && exit_[1] <= y1 && y1 <= exit_[3])
            continue;
        int got = clip(exit_, x0, y0, x1, y1, c);
        ct[m] = !got || (inside && c[0] > 0.0) ? 0.0 : c[1];
        cn[m++] = (long)n;
    }
    Py_DECREF(zl);
    if (rc < 0)
        return NULL;
    if (rc == 0)
        return Py_NewRef(Py_NotImplemented);
    for (Py_ssize_t k = 0; k < m; k++)
        if (isnan(ct[k]))
            return Py_NewRef(Py_NotImplemented);  /* sort() has its own rules for NaN */
    /* out.sort(): by t, then zone (a stable insertion sort; no two entries are equal) */
    for (Py_ssize_t k = 1; k < m; k++) {
        double t = ct[k];
        long n = cn[k];
        Py_ssize_t j = k;
        while (j > 0 && (t < ct[j - 1] || (t == ct[j - 1] && n < cn[j - 1]))) {
            ct[j] = ct[j - 1];
            cn[j] = cn[j - 1];
            j--;
        }
        ct[j] = t;
        cn[j] = n;
    }
    /* (max(1, ceil(plan.done_at(t * end) - 1e-9)), n) of each */
    PyObject *out = PyList_New(m);
    if (out == NULL)
        return NULL;
    for (Py_ssize_t k = 0; k < m; k++) {
        double arc = ct[k] * end;
        Py_ssize_t lo = 0, hi = na;  /* bisect_left(arcs, arc) */
        while (lo < hi) {
            Py_ssize_t mid = (lo + hi) / 2;
            if (arcs[mid] < arc)
                lo = mid + 1;
            else
                hi = mid;
        }
        Py_ssize_t at = lo < na - 1 ? lo : na - 1;
        double t0 = at ? times[at - 1] : 0.0, a0 = at ? arcs[at - 1] : 0.0;
        if (speeds[at] == 0.0) {
            Py_DECREF(out);
            return Py_NewRef(Py_NotImplemented);  /* ZeroDivisionError: the reference's */
        }
        double tick = ceil(t0 + (arc - a0) / speeds[at] - 1e-9);
        if (!(fabs(tick) < 1e15)) {
            Py_DECREF(out);
            return Py_NewRef(Py_NotImplemented);
        }
        long ti = (long)tick;
        PyObject *a = PyLong_FromLong(ti > 1 ? ti : 1), *b = a ? PyLong_FromLong(cn[k]) : NULL;
        PyObject *pair = b ? PyTuple_New(2) : NULL;
        if (pair == NULL) {
            Py_XDECREF(a);
            Py_XDECREF(b);
            Py_DECREF(out);
            return NULL;
        }
        PyTuple_SET_ITEM(pair, 0, a);
        PyTuple_SET_ITEM(pair, 1, b);
        PyList_SET_ITEM(out, k, pair);
    }
    return out;
}

/* zone_ticks(zones, i, x0, y0, x1, y1, plan, end): sim_glide.py_zone_ticks. */
static PyObject *k_zone_ticks(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs == 8) {
        PyObject *res = zone_ticks(args);
        if (res != Py_NotImplemented)
            return res;
        Py_DECREF(res);
    }
    return reference(py_zone_ticks, args, nargs);
}

/* ---- setup ----------------------------------------------------------------------------- */

/* setup(hull=..., shape_gap=..., swept_gap=..., capsule_gap=..., exact_within=...,
 * exact_run=...): each module gives its references and constants when it is imported. */
static PyObject *k_setup(PyObject *self, PyObject *args, PyObject *kw) {
    (void)self;
    if (PyTuple_GET_SIZE(args) != 0) {
        PyErr_SetString(PyExc_TypeError, "setup() takes keyword arguments only");
        return NULL;
    }
    if (kw == NULL)
        Py_RETURN_NONE;
    PyObject *key, *value;
    Py_ssize_t pos = 0;
    while (PyDict_Next(kw, &pos, &key, &value)) {
        const char *name = PyUnicode_AsUTF8(key);
        if (name == NULL)
            return NULL;
        PyObject **ref = !strcmp(name, "hull") ? &py_hull
                         : !strcmp(name, "shape_gap") ? &py_shape_gap
                         : !strcmp(name, "swept_gap") ? &py_swept_gap
                         : !strcmp(name, "capsule_gap") ? &py_capsule_gap
                         : !strcmp(name, "solve_points") ? &py_solve_points
                         : !strcmp(name, "box_of") ? &py_box_of
                         : !strcmp(name, "glide_plan") ? &py_glide_plan
                         : !strcmp(name, "plan_type") ? &plan_type
                         : !strcmp(name, "zone_ticks") ? &py_zone_ticks : NULL;
        double *num = !strcmp(name, "upper_r") ? &upper_r : !strcmp(name, "fore_r") ? &fore_r
                      : !strcmp(name, "wrist_r") ? &wrist_r : !strcmp(name, "rad") ? &rad
                      : !strcmp(name, "deg") ? &deg : !strcmp(name, "pos_tol") ? &pos_tol
                      : !strcmp(name, "speed_threshold") ? &speed_threshold
                      : !strcmp(name, "interval") ? &interval
                      : !strcmp(name, "margin") ? &margin
                      : !strcmp(name, "grip_len") ? &grip_len : NULL;
        if (!strcmp(name, "node_type")) {
            if (!PyType_Check(value)) {
                PyErr_SetString(PyExc_TypeError, "setup(): node_type must be a class");
                return NULL;
            }
            Py_XSETREF(node_type, Py_NewRef(value));
        } else if (num != NULL) {
            double v = PyFloat_AsDouble(value);
            if (v == -1.0 && PyErr_Occurred())
                return NULL;
            *num = v;
        } else if (ref != NULL) {
            Py_XSETREF(*ref, Py_NewRef(value));
        } else if (!strcmp(name, "exact_within")) {
            double v = PyFloat_AsDouble(value);
            if (v == -1.0 && PyErr_Occurred())
                return NULL;
            exact_within = v;
        } else if (!strcmp(name, "most_points")) {
            long v = PyLong_AsLong(value);
            if (v == -1 && PyErr_Occurred())
                return NULL;
            most_points = v;
        } else if (!strcmp(name, "exact_run")) {
            long v = PyLong_AsLong(value);
            if (v == -1 && PyErr_Occurred())
                return NULL;
            exact_run = v;
        } else {
            PyErr_Format(PyExc_TypeError, "setup(): unknown argument %s", name);
            return NULL;
        }
    }
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"setup", (PyCFunction)(void (*)(void))k_setup, METH_VARARGS | METH_KEYWORDS,
     "setup(hull=, shape_gap=, swept_gap=, capsule_gap=, exact_within=, exact_run=): the "
     "Python references (for what the fast path does not take) and the constants."},
    {"hull", (PyCFunction)(void (*)(void))k_hull, METH_FASTCALL, "sim_shapes.hull"},
    {"shape_gap", (PyCFunction)(void (*)(void))k_shape_gap, METH_FASTCALL,
     "sim_shapes.shape_gap"},
    {"swept_gap", (PyCFunction)(void (*)(void))k_swept_gap, METH_FASTCALL,
     "swept_gap(swept, i, target, box, a, b): sim_sweep.Swept.gap"},
    {"capsule_gap", (PyCFunction)(void (*)(void))k_capsule_gap, METH_FASTCALL,
     "sim_clearance.capsule_gap"},
    {"self_points", (PyCFunction)(void (*)(void))k_self_points, METH_FASTCALL,
     "the loop of sim_glide.self_gap over the points solved (None: not taken)"},
    {"solve_points", (PyCFunction)(void (*)(void))k_solve_points, METH_FASTCALL,
     "solve_points(line, q1, q3, x, y, yaw, n, span, ux, uy): sim_profile.py_solve_points"},
    {"points_of", (PyCFunction)(void (*)(void))k_points_of, METH_FASTCALL,
     "points_of(sx, sy, l1, l2, heading, rad, joints): ArmKinematics.points_of of each"},
    {"glide_gap", (PyCFunction)(void (*)(void))k_glide_gap, METH_FASTCALL,
     "glide_gap(found, n, swept): sim_sweep.GlideGaps.gap"},
    {"glide_plan", (PyCFunction)(void (*)(void))k_glide_plan, METH_FASTCALL,
     "glide_plan(line, q1, q3, x, y, yaw, tx, ty, speed): sim_profile.glide_plan"},
    {"method", k_method, METH_O,
     "method(f): f as a method of a class (f(self, ...) when got from an instance)"},
    {"zone_ticks", (PyCFunction)(void (*)(void))k_zone_ticks, METH_FASTCALL,
     "zone_ticks(zones, i, x0, y0, x1, y1, plan, end): sim_glide.py_zone_ticks"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_sweep_kernel",
    "The compiled accelerator of the YuMi's sweep clearance: bit-identical to the Python code.",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__sweep_kernel(void) {
    s_nodes = PyUnicode_InternFromString("_nodes");
    s_node = PyUnicode_InternFromString("node");
    s_boxes = PyUnicode_InternFromString("boxes");
    s_shapes = PyUnicode_InternFromString("shapes");
    s_pts = PyUnicode_InternFromString("pts");
    s_radii = PyUnicode_InternFromString("radii");
    s_last = PyUnicode_InternFromString("last");
    s_q1s = PyUnicode_InternFromString("q1s");
    s_slack = PyUnicode_InternFromString("slack");
    s_shoulder = PyUnicode_InternFromString("shoulder");
    s_l1 = PyUnicode_InternFromString("l1");
    s_heading = PyUnicode_InternFromString("heading");
    s_points = PyUnicode_InternFromString("points");
    s_g = PyUnicode_InternFromString("g");
    s_sx = PyUnicode_InternFromString("sx");
    s_sy = PyUnicode_InternFromString("sy");
    s_l2 = PyUnicode_InternFromString("l2");
    s_sign = PyUnicode_InternFromString("sign");
    s_r2_lo = PyUnicode_InternFromString("r2_lo");
    s_r2_hi = PyUnicode_InternFromString("r2_hi");
    s_q1_lo = PyUnicode_InternFromString("q1_lo");
    s_q1_hi = PyUnicode_InternFromString("q1_hi");
    s_q3_lo = PyUnicode_InternFromString("q3_lo");
    s_q3_hi = PyUnicode_InternFromString("q3_hi");
    const char *names[] = {"gaps", "_swept", "pairs", "_at_once", "_whole", "_group_of",
                           "groups", "members", "shape", "box", "body", "left", "order", "all",
                           "least", "root"};
    PyObject **slots[] = {&s_gaps, &s__swept, &s_pairs, &s__at_once, &s__whole, &s__group_of,
                          &s_groups, &s_members, &s_shape, &s_box, &s_body, &s_left, &s_order,
                          &s_all, &s_least, &s_root};
    for (size_t k = 0; k < sizeof(names) / sizeof(names[0]); k++)
        if ((*slots[k] = PyUnicode_InternFromString(names[k])) == NULL)
            return NULL;
    PyObject *builtins = PyImport_ImportModule("builtins");
    if (builtins == NULL)
        return NULL;
    builtin_min = PyObject_GetAttrString(builtins, "min");
    builtin_max = PyObject_GetAttrString(builtins, "max");
    builtin_sum = PyObject_GetAttrString(builtins, "sum");
    Py_DECREF(builtins);
    if (builtin_min == NULL || builtin_max == NULL || builtin_sum == NULL)
        return NULL;
    const char *znames[] = {"zones", "inside", "enter", "exit", "x0", "y0", "x1", "y1", "arcs",
                            "times", "speeds"};
    PyObject **zslots[] = {&s_zones, &s_inside, &s_enter, &s_exit, &s_x0, &s_y0, &s_x1, &s_y1,
                           &s_arcs, &s_times, &s_speeds};
    for (size_t k = 0; k < sizeof(znames) / sizeof(znames[0]); k++)
        if ((*zslots[k] = PyUnicode_InternFromString(znames[k])) == NULL)
            return NULL;
    s_tcp_max = PyUnicode_InternFromString("tcp_max");
    s_dt = PyUnicode_InternFromString("dt");
    s_lim = PyUnicode_InternFromString("lim");
    if (!s_tcp_max || !s_dt || !s_lim)
        return NULL;
    small_zero = PyLong_FromLong(0);
    small_one = PyLong_FromLong(1);
    small_minus_one = PyLong_FromLong(-1);
    if (!small_zero || !small_one || !small_minus_one)
        return NULL;
    if (!s_sx || !s_sy || !s_l2 || !s_sign || !s_r2_lo || !s_r2_hi || !s_q1_lo || !s_q1_hi
            || !s_q3_lo || !s_q3_hi)
        return NULL;
    if (!s_q1s || !s_slack || !s_shoulder || !s_l1 || !s_heading || !s_points || !s_g)
        return NULL;
    if (!s_nodes || !s_node || !s_boxes || !s_shapes || !s_pts || !s_radii || !s_last)
        return NULL;
    return PyModule_Create(&module);
}
