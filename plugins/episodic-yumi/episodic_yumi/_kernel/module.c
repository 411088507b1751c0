/* The optional compiled accelerator of the YuMi's glide planning (episodic_yumi.kernel).
 *
 * Each function of the kernel does the very float operations of its Python reference, in the same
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
 * has it (setup), so the answer is always the reference's.
 *
 * This file: the module, setup() and the helpers every part uses; the others: shapes.c,
 * sweep.c, glide_gaps.c, plan.c, zones.c (kernel.h says what they share). */

#include "kernel.h"

PyObject *py_hull, *py_shape_gap, *py_swept_gap, *py_capsule_gap, *py_box_of, *py_solve_points,
    *py_glide_plan, *py_zone_ticks, *node_type, *plan_type;
double exact_within = 30.0;  /* sim_clearance.EXACT_WITHIN */
long exact_run = 4;          /* sim_sweep.EXACT_RUN */
double upper_r = 65.0, fore_r = 60.0, wrist_r = 45.0;  /* collision's radii */
double rad = 0.017453292519943295, deg = 57.29577951308232;  /* pi / 180, 180 / pi */
double pos_tol = 0.01, speed_threshold = 2.0, interval = 45.0, margin = 0.95, grip_len = 40.0;
long most_points = 16;  /* sim_profile's */
PyObject *builtin_min, *builtin_max, *builtin_sum, *small_zero, *small_one, *small_minus_one;
PyObject *s_nodes, *s_node, *s_boxes, *s_shapes, *s_pts, *s_radii, *s_last, *s_gaps, *s__swept,
    *s_pairs, *s__at_once, *s__whole, *s__group_of, *s_groups, *s_members, *s_shape, *s_box,
    *s_body, *s_left, *s_order, *s_all, *s_least, *s_root, *s_tcp_max, *s_dt, *s_lim, *s_sx,
    *s_sy, *s_l2, *s_sign, *s_r2_lo, *s_r2_hi, *s_q1_lo, *s_q1_hi, *s_q3_lo, *s_q3_hi, *s_q1s,
    *s_slack, *s_shoulder, *s_l1, *s_heading, *s_points, *s_g, *s_zones, *s_inside, *s_enter,
    *s_exit, *s_x0, *s_y0, *s_x1, *s_y1, *s_arcs, *s_times, *s_speeds;

/* The reference f on these arguments (RuntimeError before setup). */
PyObject *reference(PyObject *f, PyObject *const *args, Py_ssize_t nargs) {
    if (f == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "_sweep_kernel: setup() not called");
        return NULL;
    }
    return PyObject_Vectorcall(f, args, nargs, NULL);
}


/* Tuples and lists made directly (Py_BuildValue parses its format on every call). A new
 * reference, NULL on an error; the items given are borrowed. */
PyObject *floats(int list, int n, const double *v) {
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

PyObject *objects(int list, int n, PyObject *const *items) {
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

PyObject *int_pair(long a, long b) {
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

/* method(f): f bound as a method when got from an instance (f(self, ...)), as a Python
 * function would be: a class attribute that is a builtin function is not. */
static PyObject *k_method(PyObject *self, PyObject *f) {
    (void)self;
    return PyInstanceMethod_New(f);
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

