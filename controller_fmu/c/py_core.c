/*
 * _controller_core: the controller core (controller_core.h) as a CPython extension module
 * on the stable ABI (abi3, CPython >= 3.10), bundled into EhssController.fmu as
 * ehss_controller_core/_controller_core and loaded by controller_fmu/core.py. The pythonfmu
 * slave runs its doStep with one call of Controller.step, which reads the inputs from and
 * writes the outputs into the slave's exchange table (the C array of doubles the FMU binary
 * reads and writes, Controller.bind).
 *
 *   check(params) -> None or "parameter 'NAME': ..."  (params: the model parameters as
 *                                                       floats, table row order)
 *   Controller(params)          a started controller (ValueError: the message of check)
 *   Controller.bind(address, owner)  the exchange table: inputs then outputs, row order
 *   Controller.step(h) -> None or (code, message)   (inputs from, outputs into the table)
 *   Controller.exchange(h, inputs) -> outputs       (ValueError: the error message)
 *   Controller.outputs() -> outputs; Controller.publish()  (the current ones, into the table)
 *   Controller.get_state() / set_state(state)  SampledController.get_state()'s dict
 *   LAWS, ESTIMATORS                the algorithm and estimator codes the core implements
 *
 * SOURCE_SHA256 (given at compile time) names the sources the module was built from.
 */
#define PY_SSIZE_T_CLEAN
#define Py_LIMITED_API 0x030A0000
#include <Python.h>
#include <string.h>

#include "controller_core.h"
#include "py_core_common.h"

typedef struct {
    EHSS_CORE_HEAD
    Controller controller;
} ControllerObject;

static PyObject *core_check(PyObject *module, PyObject *params) {
    (void)module;
    double values[CONTROLLER_N_PARAMETERS];
    char message[512];
    ControllerConstants c;
    if (ehss_read_floats(params, values, CONTROLLER_N_PARAMETERS, "the model parameters") < 0)
        return NULL;
    if (controller_setup(&c, values, message, sizeof message) < 0) Py_RETURN_NONE;
    return PyUnicode_FromString(message);
}

static int Controller_init(PyObject *self, PyObject *args, PyObject *kwds) {
    PyObject *params;
    double values[CONTROLLER_N_PARAMETERS], out[CONTROLLER_N_OUTPUTS];
    ControllerConstants c;
    ControllerObject *obj = (ControllerObject *)self;
    if (kwds != NULL && PyDict_Size(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Controller() takes no keyword arguments");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "O:Controller", &params)) return -1;
    if (ehss_read_floats(params, values, CONTROLLER_N_PARAMETERS, "the model parameters") < 0)
        return -1;
    if (controller_setup(&c, values, obj->message, sizeof obj->message) >= 0) {
        PyErr_SetString(PyExc_ValueError, obj->message);
        return -1;
    }
    controller_start(&obj->controller, &c, out);
    return 0;
}

static PyObject *Controller_step(PyObject *self, PyObject *h_obj) {
    ControllerObject *obj = (ControllerObject *)self;
    double h = PyFloat_AsDouble(h_obj);
    if (h == -1.0 && PyErr_Occurred()) return NULL;
    double *table = ehss_core_table(self, "step()");
    if (table == NULL) return NULL;
    int code = controller_step(&obj->controller, h, table, table + CONTROLLER_N_INPUTS,
                               obj->message, sizeof obj->message);
    if (code) return Py_BuildValue("(is)", code, obj->message);
    Py_RETURN_NONE;
}

static PyObject *Controller_exchange(PyObject *self, PyObject *args) {
    double h, in[CONTROLLER_N_INPUTS], out[CONTROLLER_N_OUTPUTS];
    PyObject *inputs;
    ControllerObject *obj = (ControllerObject *)self;
    if (!PyArg_ParseTuple(args, "dO:exchange", &h, &inputs)) return NULL;
    if (ehss_read_floats(inputs, in, CONTROLLER_N_INPUTS, "the inputs") < 0) return NULL;
    if (controller_step(&obj->controller, h, in, out, obj->message, sizeof obj->message)) {
        PyErr_SetString(PyExc_ValueError, obj->message);
        return NULL;
    }
    return ehss_floats(out, CONTROLLER_N_OUTPUTS, 0);
}

EHSS_OUTPUT_METHODS(Controller, ControllerObject, controller, controller_outputs,
                    CONTROLLER_N_INPUTS, CONTROLLER_N_OUTPUTS)

/* The estimator's and the law's state vectors in the order of their STATE_NAMES. */
static Py_ssize_t estimator_state(const Controller *k, double *v) {
    const ControllerState *s = &k->st;
    double kalman[4] = {s->kalman_started, s->kalman_x1, s->kalman_x2, s->kalman_x3};
    switch (k->c.estimator) {
    case CONTROLLER_ESTIMATOR_MEASURED: v[0] = s->x1, v[1] = s->x2, v[2] = s->x3; return 3;
    case CONTROLLER_ESTIMATOR_KALMAN: memcpy(v, kalman, sizeof kalman); return 4;
    default:
        memcpy(v, kalman, sizeof kalman);
        v[4] = s->x1, v[5] = s->x2, v[6] = s->x3;
        return 7;
    }
}

static Py_ssize_t law_state(const Controller *k, double *v) {
    const ControllerState *s = &k->st;
    if (k->c.algorithm == CONTROLLER_ALGORITHM_PID) {
        double pid[6] = {s->integral, s->derivative, s->e_prev, s->pid_started, s->e, s->u};
        memcpy(v, pid, sizeof pid);
        return 6;
    }
    double sm[7] = {s->phi[0], s->phi[1], s->phi[2], s->phi[3], s->e, s->s, s->u};
    memcpy(v, sm, sizeof sm);
    return 7;
}

static PyObject *Controller_get_state(PyObject *self, PyObject *unused) {
    (void)unused;
    const Controller *k = &((ControllerObject *)self)->controller;
    double est[7], law[7], out[5] = {k->st.u, k->st.e, k->st.s, k->st.x2, k->st.x3};
    Py_ssize_t n_est = estimator_state(k, est), n_law = law_state(k, law);
    return Py_BuildValue("{sNsNsN}", "estimator", ehss_floats(est, n_est, 1), "law",
                         ehss_floats(law, n_law, 1), "outputs", ehss_floats(out, 5, 1));
}

/* state[key] as n floats into v; -1 with an exception set. */
static int state_floats(PyObject *state, const char *key, double *v, Py_ssize_t n) {
    PyObject *item = PyMapping_GetItemString(state, key);
    if (item == NULL) return -1;
    PyObject *seq = PySequence_Tuple(item);
    Py_DECREF(item);
    if (seq == NULL) return -1;
    int rc = ehss_read_floats(seq, v, n, key);
    Py_DECREF(seq);
    return rc;
}

static PyObject *Controller_set_state(PyObject *self, PyObject *state) {
    Controller copy = ((ControllerObject *)self)->controller;
    ControllerState *s = &copy.st;
    double est[7], law[7];
    Py_ssize_t n_est = estimator_state(&copy, est), n_law = law_state(&copy, law);
    if (state_floats(state, "estimator", est, n_est) < 0 ||
        state_floats(state, "law", law, n_law) < 0)
        return NULL;
    switch (copy.c.estimator) {
    case CONTROLLER_ESTIMATOR_MEASURED: s->x1 = est[0], s->x2 = est[1], s->x3 = est[2]; break;
    case CONTROLLER_ESTIMATOR_KALMAN:
        s->kalman_started = est[0] != 0.0 ? 1.0 : 0.0;
        s->kalman_x1 = s->x1 = est[1];
        s->kalman_x2 = s->x2 = est[2];
        s->kalman_x3 = s->x3 = est[3];
        break;
    default:
        s->kalman_started = est[0] != 0.0 ? 1.0 : 0.0;
        s->kalman_x1 = est[1], s->kalman_x2 = est[2], s->kalman_x3 = est[3];
        s->x1 = est[4], s->x2 = est[5], s->x3 = est[6];
    }
    if (copy.c.algorithm == CONTROLLER_ALGORITHM_PID) {
        s->integral = law[0], s->derivative = law[1], s->e_prev = law[2];
        s->pid_started = law[3] != 0.0 ? 1.0 : 0.0;
        s->e = law[4], s->u = law[5], s->s = 0.0;
    } else {
        memcpy(s->phi, law, sizeof s->phi);
        s->e = law[4], s->s = law[5], s->u = law[6];
    }
    ((ControllerObject *)self)->controller = copy;
    Py_RETURN_NONE;
}

static PyMethodDef Controller_methods[] = {
    EHSS_CORE_METHODS(Controller),
    {"step", Controller_step, METH_O,
     "step(h) -> None or (code, message) (inputs from, outputs into the table)"},
    {"exchange", Controller_exchange, METH_VARARGS, "exchange(h, inputs) -> outputs"},
    {"get_state", Controller_get_state, METH_NOARGS, "get_state() -> the complete state"},
    {"set_state", Controller_set_state, METH_O, "set_state(state): restore get_state()"},
    {NULL, NULL, 0, NULL}};

EHSS_SLOTS_BEGIN
static PyType_Slot Controller_slots[] = {
    {Py_tp_doc, "Controller(params): the controller core of one parameter set (C)."},
    {Py_tp_init, Controller_init},
    {Py_tp_new, PyType_GenericNew},
    {Py_tp_dealloc, ehss_core_dealloc},
    {Py_tp_methods, Controller_methods},
    {0, NULL}};
EHSS_SLOTS_END

static PyType_Spec Controller_spec = {"_controller_core.Controller", sizeof(ControllerObject),
                                      0, Py_TPFLAGS_DEFAULT, Controller_slots};

/* The codes in 0 .. 63 that has(code) accepts, as a tuple. */
static PyObject *codes(int (*has)(int)) {
    PyObject *out = PyList_New(0);
    if (out == NULL) return NULL;
    for (int code = 0; code < 64; code++) {
        if (!has(code)) continue;
        PyObject *item = PyLong_FromLong(code);
        if (item == NULL || PyList_Append(out, item) < 0) {
            Py_XDECREF(item);
            Py_DECREF(out);
            return NULL;
        }
        Py_DECREF(item);
    }
    PyObject *tuple = PySequence_Tuple(out);
    Py_DECREF(out);
    return tuple;
}

static int module_exec(PyObject *module) {
    if (ehss_add_core(module, "Controller", &Controller_spec, CONTROLLER_N_INPUTS,
                      CONTROLLER_N_OUTPUTS) < 0 ||
        ehss_add_object(module, "LAWS", codes(controller_has_law)) < 0 ||
        ehss_add_object(module, "ESTIMATORS", codes(controller_has_estimator)) < 0 ||
        PyModule_AddIntConstant(module, "N_PARAMETERS", CONTROLLER_N_PARAMETERS) < 0)
        return -1;
    return 0;
}

static PyMethodDef module_methods[] = {
    {"check", core_check, METH_O, "check(params) -> None or the reason they are refused"},
    {NULL, NULL, 0, NULL}};

EHSS_CORE_MODULE(_controller_core,
                 "The controller core of EhssController (controller_fmu/core.py).",
                 module_methods, module_exec)
