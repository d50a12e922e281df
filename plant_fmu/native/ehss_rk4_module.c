/*
 * _ehss_rk4: the native RK4 core of the pythonfmu plant EhssPlant, a CPython extension
 * module on the stable ABI (abi3, CPython >= 3.10), loaded by plant_fmu/rk4_native.py.
 *
 * Steppers(constants) holds one parameter set; its methods static_step and spool_step
 * take and return exactly what the generated Python steppers of plant_fmu/rk4_steppers.py
 * take and return (make_steppers documents the signatures), and compute it with the same
 * floating-point operations in the same order (ehss_plant_core.h), so HydraulicPlant gives
 * the same results bit for bit with either core (tests/test_plant_rk4_native.py).
 *
 * constants: a tuple of floats in the order of CONSTANT_NAMES, the values of
 * rk4_steppers._constants (SI units). SOURCE_SHA256 (given at compile time) names the
 * sources the module was built from.
 *
 * Compile without -ffast-math and with -ffp-contract=off (plant_fmu/native/build.py,
 * compile_rk4_module).
 */
#define PY_SSIZE_T_CLEAN
#define Py_LIMITED_API 0x030A0000
#include <Python.h>

#include <limits.h>

#include "ehss_plant_core.h"

#ifndef EHSS_SOURCE_SHA256
#error "compile with -DEHSS_SOURCE_SHA256=\"<sha256 of the sources>\""
#endif

/* The constructor's constants, in order (names of rk4_steppers._constants). */
static const char *const CONSTANT_NAMES[] = {
    "A1", "A2", "m_inv", "B", "k", "F_c", "vc_inv", "ps", "p0", "beta", "Ci", "Ce", "V10",
    "V20", "dp_lam", "sq_lam", "lam_inv", "kq", "lim", "x_min", "x_max", "k_stop", "c_stop",
    "k_spring", "x_spring0", "F_spring0", "t_on", "t_off", "w2", "two_zw", "kq_g",
    "leak_sum"};
#define N_CONSTANTS ((Py_ssize_t)(sizeof CONSTANT_NAMES / sizeof CONSTANT_NAMES[0]))

typedef struct {
    PyObject_HEAD
    Core core;
} Steppers;

static int Steppers_init(PyObject *self, PyObject *args, PyObject *kwds) {
    PyObject *seq;
    if (kwds != NULL && PyDict_Size(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Steppers() takes no keyword arguments");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "O!:Steppers", &PyTuple_Type, &seq)) return -1;
    if (PyTuple_Size(seq) != N_CONSTANTS) {
        PyErr_Format(PyExc_ValueError, "Steppers() needs %zd constants (CONSTANT_NAMES), got %zd",
                     N_CONSTANTS, PyTuple_Size(seq));
        return -1;
    }
    double k[sizeof CONSTANT_NAMES / sizeof CONSTANT_NAMES[0]];
    for (Py_ssize_t i = 0; i < N_CONSTANTS; i++) {
        k[i] = PyFloat_AsDouble(PyTuple_GetItem(seq, i));
        if (k[i] == -1.0 && PyErr_Occurred()) return -1;
    }
    Core *c = &((Steppers *)self)->core;
    memset(c, 0, sizeof *c);
    double *fields[] = {&c->A1, &c->A2, &c->m_inv, &c->B, &c->k, &c->F_c, &c->vc_inv,
                        &c->ps, &c->p0, &c->beta, &c->Ci, &c->Ce, &c->V10, &c->V20,
                        &c->dp_lam, &c->sq_lam, &c->lam_inv, &c->kq, &c->xv_lim, &c->x_min,
                        &c->x_max, &c->k_stop, &c->c_stop, &c->k_spring, &c->x_spring0,
                        &c->F_spring0, &c->t_on, &c->t_off, &c->w2, &c->two_zw, &c->kq_g,
                        &c->leak_sum};
    for (Py_ssize_t i = 0; i < N_CONSTANTS; i++) *fields[i] = k[i];
    return 0;
}

/* Checks the argument count; reads args[2] (the accuracy substep count) into *n and the
 * other arguments as doubles into out. */
static int parse(PyObject *const *args, Py_ssize_t nargs, Py_ssize_t expected,
                 const char *name, double *out, int *n) {
    if (nargs != expected) {
        PyErr_Format(PyExc_TypeError, "%s() takes %zd arguments (%zd given)", name, expected,
                     nargs);
        return -1;
    }
    for (Py_ssize_t i = 0; i < nargs; i++) {
        if (i == 2) {
            long value = PyLong_AsLong(args[i]);
            if (value == -1 && PyErr_Occurred()) return -1;
            if (value < 1 || value > INT_MAX) {
                PyErr_Format(PyExc_ValueError, "%s(): n must be an int >= 1, got %ld", name,
                             value);
                return -1;
            }
            *n = (int)value;
            out[i] = 0.0;
            continue;
        }
        out[i] = PyFloat_AsDouble(args[i]);
        if (out[i] == -1.0 && PyErr_Occurred()) return -1;
    }
    return 0;
}

/* (n, *values) as a new tuple, or NULL with an exception set. */
static PyObject *result(int n, const double *values, Py_ssize_t count) {
    PyObject *tuple = PyTuple_New(count + 1);
    if (tuple == NULL) return NULL;
    PyObject *item = PyLong_FromLong(n);
    if (item == NULL || PyTuple_SetItem(tuple, 0, item) < 0) goto fail;
    for (Py_ssize_t i = 0; i < count; i++) {
        item = PyFloat_FromDouble(values[i]);
        if (item == NULL || PyTuple_SetItem(tuple, i + 1, item) < 0) goto fail;
    }
    return tuple;
fail:
    Py_DECREF(tuple);
    return NULL;
}

/* static_step(t, h, n, x, v, p1, p2, xe, F_ext) -> (n, x, v, p1, p2, a, q1, q2, fs) */
static PyObject *Steppers_static_step(PyObject *self, PyObject *const *args,
                                      Py_ssize_t nargs) {
    double in[9];
    int n;
    if (parse(args, nargs, 9, "static_step", in, &n) < 0) return NULL;
    const Core *c = &((Steppers *)self)->core;
    double t = in[0], h = in[1], xe = in[7], F_ext = in[8];
    double y[4] = {in[3], in[4], in[5], in[6]};
    n = step_count(c, h, n, y[0], xe >= 0.0 ? xe : -xe);
    rk4_static(c, t, h / n, n, xe, F_ext, y);
    double dp1, dp2, extra[3];
    double a = rhs(c, t + h, y[0], y[1], y[2], y[3], xe, F_ext, &dp1, &dp2, extra);
    double out[8] = {y[0], y[1], y[2], y[3], a, extra[0], extra[1], extra[2]};
    return result(n, out, 8);
}

/* spool_step(t, h, n, x, v, p1, p2, xv, vxv, xc, F_ext)
 *   -> (n, x, v, p1, p2, xv, vxv, a, q1, q2, fs) */
static PyObject *Steppers_spool_step(PyObject *self, PyObject *const *args,
                                     Py_ssize_t nargs) {
    double in[11];
    int n;
    if (parse(args, nargs, 11, "spool_step", in, &n) < 0) return NULL;
    const Core *c = &((Steppers *)self)->core;
    double t = in[0], h = in[1], xv = in[7], vxv = in[8], xc = in[9], F_ext = in[10];
    double lim = c->xv_lim;
    double xe_abs = fabs(xv) + fabs(vxv) * h;
    if (fabs(xc) > xe_abs) xe_abs = fabs(xc);
    if (xe_abs > lim) xe_abs = lim;
    double y[6] = {in[3], in[4], in[5], in[6], xv, vxv};
    n = step_count(c, h, n, y[0], xe_abs);
    rk4_spool(c, t, h / n, n, xc, F_ext, y);
    double dp1, dp2, extra[3];
    double a = rhs(c, t + h, y[0], y[1], y[2], y[3], clip_spool(c, y[4]), F_ext, &dp1, &dp2,
                   extra);
    double out[10] = {y[0], y[1], y[2], y[3], y[4], y[5], a, extra[0], extra[1], extra[2]};
    return result(n, out, 10);
}

static PyMethodDef Steppers_methods[] = {
    {"static_step", (PyCFunction)(void (*)(void))Steppers_static_step, METH_FASTCALL,
     "static_step(t, h, n, x, v, p1, p2, xe, F_ext) -> (n, x, v, p1, p2, a, q1, q2, fs)"},
    {"spool_step", (PyCFunction)(void (*)(void))Steppers_spool_step, METH_FASTCALL,
     "spool_step(t, h, n, x, v, p1, p2, xv, vxv, xc, F_ext) -> "
     "(n, x, v, p1, p2, xv, vxv, a, q1, q2, fs)"},
    {NULL, NULL, 0, NULL}};

static PyType_Slot Steppers_slots[] = {
    {Py_tp_doc, "Steppers(constants): the RK4 steppers of one parameter set (C)."},
    {Py_tp_init, Steppers_init},
    {Py_tp_new, PyType_GenericNew},
    {Py_tp_methods, Steppers_methods},
    {0, NULL}};

static PyType_Spec Steppers_spec = {"_ehss_rk4.Steppers", sizeof(Steppers), 0,
                                    Py_TPFLAGS_DEFAULT, Steppers_slots};

static int module_exec(PyObject *module) {
    PyObject *type = PyType_FromSpec(&Steppers_spec);
    if (type == NULL) return -1;
    if (PyModule_AddObject(module, "Steppers", type) < 0) {
        Py_DECREF(type);
        return -1;
    }
    PyObject *names = PyTuple_New(N_CONSTANTS);
    if (names == NULL) return -1;
    for (Py_ssize_t i = 0; i < N_CONSTANTS; i++) {
        PyObject *name = PyUnicode_FromString(CONSTANT_NAMES[i]);
        if (name == NULL || PyTuple_SetItem(names, i, name) < 0) {
            Py_DECREF(names);
            return -1;
        }
    }
    if (PyModule_AddObject(module, "CONSTANT_NAMES", names) < 0) {
        Py_DECREF(names);
        return -1;
    }
    if (PyModule_AddStringConstant(module, "SOURCE_SHA256", EHSS_SOURCE_SHA256) < 0 ||
        PyModule_AddObject(module, "RK4_STABLE_HL", PyFloat_FromDouble(RK4_STABLE_HL)) < 0 ||
        PyModule_AddIntConstant(module, "MAX_SUBSTEPS", MAX_SUBSTEPS) < 0)
        return -1;
    return 0;
}

static PyModuleDef_Slot module_slots[] = {{Py_mod_exec, module_exec}, {0, NULL}};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "_ehss_rk4",
    "Native RK4 core of EhssPlant (plant_fmu/rk4_native.py).", 0, NULL, module_slots,
    NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__ehss_rk4(void) { return PyModuleDef_Init(&module_def); }
