/* The zone crossings of a glide: sim_glide.py_zone_ticks. */

#include "kernel.h"

/* ---- zone crossings (sim_glide.py_zone_ticks) ------------------------------------------ */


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
PyObject *k_zone_ticks(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs == 8) {
        PyObject *res = zone_ticks(args);
        if (res != Py_NotImplemented)
            return res;
        Py_DECREF(res);
    }
    return reference(py_zone_ticks, args, nargs);
}

