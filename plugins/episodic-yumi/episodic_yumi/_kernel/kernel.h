/* The sweep kernel's shared declarations: what one part of it (a .c file of this folder)
 * uses of another, the values setup() gives, the attribute names it reads. */

#ifndef SWEEP_KERNEL_H
#define SWEEP_KERNEL_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#define MAXPTS 32  /* points of a shape; more: the reference */
#define MOST 64    /* points of a plan; more: the reference */

/* The Python references (for what the fast path does not take) and classes, from setup(). */
extern PyObject *py_hull, *py_shape_gap, *py_swept_gap, *py_capsule_gap, *py_box_of,
    *py_solve_points, *py_glide_plan, *py_zone_ticks, *node_type, *plan_type;
/* Constants of the Python modules, from setup() (the defaults are theirs). */
extern double exact_within, upper_r, fore_r, wrist_r, rad, deg, pos_tol, speed_threshold,
    interval, margin, grip_len;
extern long exact_run, most_points;
extern PyObject *builtin_min, *builtin_max, *builtin_sum, *small_zero, *small_one,
    *small_minus_one;
/* Attribute names, interned at import. */
extern PyObject *s_nodes, *s_node, *s_boxes, *s_shapes, *s_pts, *s_radii, *s_last, *s_gaps,
    *s__swept, *s_pairs, *s__at_once, *s__whole, *s__group_of, *s_groups, *s_members,
    *s_shape, *s_box, *s_body, *s_left, *s_order, *s_all, *s_least, *s_root, *s_tcp_max,
    *s_dt, *s_lim, *s_sx, *s_sy, *s_l2, *s_sign, *s_r2_lo, *s_r2_hi, *s_q1_lo, *s_q1_hi,
    *s_q3_lo, *s_q3_hi, *s_q1s, *s_slack, *s_shoulder, *s_l1, *s_heading, *s_points, *s_g,
    *s_zones, *s_inside, *s_enter, *s_exit, *s_x0, *s_y0, *s_x1, *s_y1, *s_arcs, *s_times,
    *s_speeds;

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

/* Tuples and lists made directly, and the reference called (module.c). */
PyObject *floats(int list, int n, const double *v);
PyObject *objects(int list, int n, PyObject *const *items);
PyObject *int_pair(long a, long b);
PyObject *reference(PyObject *f, PyObject *const *args, Py_ssize_t nargs);

static inline PyObject *float_pair(double x, double y) {
    double v[2] = {x, y};
    return floats(0, 2, v);
}


/* shapes.c */
int as_poly(PyObject *shape, Poly *out);
double gap_of(const Poly *p, const Poly *q);
PyObject *try_hull(PyObject *points, int *fallback);
PyObject *k_hull(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *k_shape_gap(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *k_capsule_gap(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *k_self_points(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
/* sweep.c, glide_gaps.c */
PyObject *k_swept_gap(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *k_glide_gap(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
/* plan.c */
PyObject *k_solve_points(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *k_points_of(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *k_glide_plan(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
/* zones.c */
PyObject *k_zone_ticks(PyObject *self, PyObject *const *args, Py_ssize_t nargs);

#endif
