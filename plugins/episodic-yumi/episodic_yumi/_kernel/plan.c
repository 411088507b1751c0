/* A glide's plan: sim_profile.py_solve_points and py_glide_plan, and
 * ArmKinematics.points_of over many joints. */

#include "kernel.h"

/* ---- the points of a glide plan (sim_profile.py_solve_points) ---------------------------- */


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
PyObject *k_solve_points(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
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
PyObject *k_points_of(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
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
PyObject *k_glide_plan(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs == 9) {
        PyObject *res = glide_plan(args);
        if (res != Py_NotImplemented)
            return res;
        Py_DECREF(res);
    }
    return reference(py_glide_plan, args, nargs);
}


