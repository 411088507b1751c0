/* The gap of each clearance pair over a glide: sim_sweep.GlideGaps.py_gap. */

#include "kernel.h"

/* ---- GlideGaps.gap --------------------------------------------------------------------- */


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
PyObject *k_glide_gap(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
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

