/*
 * _plant_core: the plant core (plant_core.h) as a CPython extension module on the stable
 * ABI (abi3, CPython >= 3.10), bundled into EhssPlant.fmu as ehss_plant_core/_plant_core
 * and loaded by plant_fmu/core.py. The pythonfmu slave runs its doStep with one call of
 * Plant.step, which reads the inputs from and writes the outputs into the slave's exchange
 * table (the C array of doubles the FMU binary reads and writes, Plant.bind).
 *
 *   check(params) -> None or "parameter 'NAME': ..."     (params: PlantParameters.as_vector())
 *   derived(params) -> (h_stable, v_max, F_max, x_margin, F_hold, p_max)
 *                                                 (parameters.derived_quantities, table order)
 *   Plant(params, t0)         a started plant (ValueError: the message of check)
 *   Plant.bind(address, owner)  the exchange table: inputs then outputs, row order
 *   Plant.step(t, h) -> None or (plant_error code, message)  (inputs from, outputs into the
 *                                                 table)
 *   Plant.advance(t, h, u, F_ext) -> outputs              (ValueError: the error message)
 *   Plant.outputs() -> outputs; Plant.publish()           (the current ones, into the table)
 *   Plant.get_state() / set_state(state)    [[t, x, v, p1, p2, xv, vxv, u, F_ext],
 *                                            SensorModel.get_state()'s list]
 *   Plant.last_substeps
 *
 * SOURCE_SHA256 (given at compile time) names the sources the module was built from.
 */
#define PY_SSIZE_T_CLEAN
#define Py_LIMITED_API 0x030A0000
#include <Python.h>

#include "plant_core.h"
#include "py_core_common.h"

typedef struct {
    EHSS_CORE_HEAD
    Plant plant;
} PlantObject;

/* params (a tuple of PLANT_N_PARAMETERS floats) into values; -1 with an exception set. */
static int read_parameters(PyObject *params, double *values) {
    return ehss_read_floats(params, values, PLANT_N_PARAMETERS, "PlantParameters.as_vector()");
}

static PyObject *core_check(PyObject *module, PyObject *params) {
    (void)module;
    double values[PLANT_N_PARAMETERS];
    char message[512];
    if (read_parameters(params, values) < 0) return NULL;
    if (plant_check(values, message, sizeof message) < 0) Py_RETURN_NONE;
    return PyUnicode_FromString(message);
}

static PyObject *core_derived(PyObject *module, PyObject *params) {
    (void)module;
    double values[PLANT_N_PARAMETERS], derived[PLANT_N_DERIVED];
    if (read_parameters(params, values) < 0) return NULL;
    plant_derived(values, derived);
    return ehss_floats(derived, PLANT_N_DERIVED, 0);
}

static int Plant_init(PyObject *self, PyObject *args, PyObject *kwds) {
    PyObject *params;
    double t0;
    double values[PLANT_N_PARAMETERS], out[PLANT_N_OUTPUTS];
    PlantObject *obj = (PlantObject *)self;
    if (kwds != NULL && PyDict_Size(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Plant() takes no keyword arguments");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "Od:Plant", &params, &t0)) return -1;
    if (read_parameters(params, values) < 0) return -1;
    if (plant_check(values, obj->message, sizeof obj->message) >= 0) {
        PyErr_SetString(PyExc_ValueError, obj->message);
        return -1;
    }
    plant_start(&obj->plant, values, t0, out);
    return 0;
}

static PyObject *Plant_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    PlantObject *obj = (PlantObject *)self;
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "step() takes 2 arguments (t, h)");
        return NULL;
    }
    double t = PyFloat_AsDouble(args[0]);
    double h = PyFloat_AsDouble(args[1]);
    if (PyErr_Occurred()) return NULL;
    double *table = ehss_core_table(self, "step()");
    if (table == NULL) return NULL;
    int code = plant_step(&obj->plant, t, h, table[PLANT_IN_u], table[PLANT_IN_F_ext],
                          table + PLANT_N_INPUTS, obj->message, sizeof obj->message);
    if (code) return Py_BuildValue("(is)", code, obj->message);
    Py_RETURN_NONE;
}

static PyObject *Plant_advance(PyObject *self, PyObject *args) {
    double t, h, u, F_ext, out[PLANT_N_OUTPUTS];
    PlantObject *obj = (PlantObject *)self;
    if (!PyArg_ParseTuple(args, "dddd:advance", &t, &h, &u, &F_ext)) return NULL;
    if (plant_step(&obj->plant, t, h, u, F_ext, out, obj->message, sizeof obj->message)) {
        PyErr_SetString(PyExc_ValueError, obj->message);
        return NULL;
    }
    return ehss_floats(out, PLANT_N_OUTPUTS, 0);
}

EHSS_OUTPUT_METHODS(Plant, PlantObject, plant, plant_outputs, PLANT_N_INPUTS, PLANT_N_OUTPUTS)

static PyObject *Plant_get_state(PyObject *self, PyObject *unused) {
    (void)unused;
    const Plant *p = &((PlantObject *)self)->plant;
    double state[9] = {p->t, p->x, p->v, p->p1, p->p2, p->xv, p->vxv, p->u, p->F_ext};
    PyObject *internal = PyList_New(625);
    if (internal == NULL) return NULL;
    for (Py_ssize_t i = 0; i < 625; i++) {
        PyObject *word =
            PyLong_FromUnsignedLong(i < 624 ? p->rng.mt[i] : (unsigned long)p->rng.index);
        if (word == NULL || PyList_SetItem(internal, i, word) < 0) {
            Py_DECREF(internal);
            return NULL;
        }
    }
    PyObject *gauss = p->rng.has_gauss_next ? PyFloat_FromDouble(p->rng.gauss_next)
                                            : (Py_INCREF(Py_None), Py_None);
    return Py_BuildValue("[N[iNNddd]]", ehss_floats(state, 9, 1), 3, internal, gauss, p->x_meas,
                         p->p1_meas, p->p2_meas);
}

static PyObject *Plant_set_state(PyObject *self, PyObject *args) {
    PyObject *internal, *gauss;
    double s[9];
    int version;
    Plant copy = ((PlantObject *)self)->plant;
    if (!PyArg_ParseTuple(args, "((ddddddddd)(iOOddd)):set_state", &s[0], &s[1], &s[2], &s[3],
                          &s[4], &s[5], &s[6], &s[7], &s[8], &version, &internal, &gauss,
                          &copy.x_meas, &copy.p1_meas, &copy.p2_meas))
        return NULL;
    if (version != 3 || !PySequence_Check(internal) || PySequence_Size(internal) != 625) {
        PyErr_SetString(PyExc_ValueError, "set_state(): not a random.Random state");
        return NULL;
    }
    for (Py_ssize_t i = 0; i < 625; i++) {
        PyObject *item = PySequence_GetItem(internal, i);
        if (item == NULL) return NULL;
        unsigned long word = PyLong_AsUnsignedLong(item);
        Py_DECREF(item);
        if (PyErr_Occurred()) return NULL;
        if (i < 624)
            copy.rng.mt[i] = (uint32_t)word;
        else
            copy.rng.index = (int)word;
    }
    copy.rng.has_gauss_next = gauss != Py_None;
    copy.rng.gauss_next = copy.rng.has_gauss_next ? PyFloat_AsDouble(gauss) : 0.0;
    if (PyErr_Occurred()) return NULL;
    copy.t = s[0];
    copy.x = s[1];
    copy.v = s[2];
    copy.p1 = s[3];
    copy.p2 = s[4];
    copy.xv = s[5];
    copy.vxv = s[6];
    copy.u = s[7];
    copy.F_ext = s[8];
    ((PlantObject *)self)->plant = copy;
    Py_RETURN_NONE;
}

static PyObject *Plant_last_substeps(PyObject *self, void *closure) {
    (void)closure;
    return PyLong_FromLong(((PlantObject *)self)->plant.last_substeps);
}

static PyMethodDef Plant_methods[] = {
    EHSS_CORE_METHODS(Plant),
    {"step", (PyCFunction)(void (*)(void))Plant_step, METH_FASTCALL,
     "step(t, h) -> None or (code, message) (inputs from, outputs into the table)"},
    {"advance", Plant_advance, METH_VARARGS, "advance(t, h, u, F_ext) -> outputs"},
    {"get_state", Plant_get_state, METH_NOARGS, "get_state() -> the complete state"},
    {"set_state", Plant_set_state, METH_VARARGS, "set_state(state): restore get_state()"},
    {NULL, NULL, 0, NULL}};

static PyGetSetDef Plant_getset[] = {
    {"last_substeps", Plant_last_substeps, NULL, "RK4 substeps of the last step", NULL},
    {NULL, NULL, NULL, NULL, NULL}};

EHSS_SLOTS_BEGIN
static PyType_Slot Plant_slots[] = {
    {Py_tp_doc, "Plant(params, t0): the plant core of one parameter set (C)."},
    {Py_tp_init, Plant_init},
    {Py_tp_new, PyType_GenericNew},
    {Py_tp_dealloc, ehss_core_dealloc},
    {Py_tp_methods, Plant_methods},
    {Py_tp_getset, Plant_getset},
    {0, NULL}};
EHSS_SLOTS_END

static PyType_Spec Plant_spec = {"_plant_core.Plant", sizeof(PlantObject), 0,
                                 Py_TPFLAGS_DEFAULT, Plant_slots};

static PyObject *names(const char *const *items, Py_ssize_t n) {
    PyObject *out = PyTuple_New(n);
    if (out == NULL) return NULL;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *item = PyUnicode_FromString(items[i]);
        if (item == NULL || PyTuple_SetItem(out, i, item) < 0) {
            Py_DECREF(out);
            return NULL;
        }
    }
    return out;
}

static int module_exec(PyObject *module) {
    static const char *const parameter_names[] = PLANT_PARAMETER_NAMES;
    if (ehss_add_core(module, "Plant", &Plant_spec, PLANT_N_INPUTS, PLANT_N_OUTPUTS) < 0 ||
        ehss_add_object(module, "PARAMETER_NAMES", names(parameter_names, PLANT_N_PARAMETERS)) <
            0)
        return -1;
    return 0;
}

static PyMethodDef module_methods[] = {
    {"check", core_check, METH_O, "check(params) -> None or the reason they are refused"},
    {"derived", core_derived, METH_O, "derived(params) -> the derived quantities"},
    {NULL, NULL, 0, NULL}};

EHSS_CORE_MODULE(_plant_core, "The plant core of EhssPlant (plant_fmu/core.py).",
                 module_methods, module_exec)
