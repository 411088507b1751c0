/* What an arm's capsule sweeps over a glide against a shape: sim_sweep.Swept.py_gap
 * (and Swept.node). */

#include "kernel.h"

/* ---- Swept.gap ------------------------------------------------------------------------- */

typedef struct {
    PyObject *swept, *nodes, *target, *box_obj, *i_obj;
    Py_ssize_t i;
    Poly t;
    double box[4];
} Sweep;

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
PyObject *k_swept_gap(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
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


