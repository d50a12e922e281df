/*
 * What the CPython extensions of the C cores share (plant_fmu/c/py_core.c,
 * controller_fmu/c/py_core.c): the object head with the bound exchange table, the
 * conversions between tuples of floats and C arrays, bind() and the deallocator. Included
 * once by each extension (static functions); stable ABI (Py_LIMITED_API) as they are.
 */
#ifndef EHSS_PY_CORE_COMMON_H
#define EHSS_PY_CORE_COMMON_H

#ifndef Py_LIMITED_API
#error "include Python.h with Py_LIMITED_API before py_core_common.h"
#endif

#ifndef EHSS_SOURCE_SHA256
#error "compile with -DEHSS_SOURCE_SHA256=\"<sha256 of the sources>\""
#endif

/* CPython's type and module slots hold functions as void * (and PyType_GetSlot returns
 * one), a conversion ISO C leaves undefined and -Wpedantic reports; every supported
 * compiler and CPython itself rely on it. The exception is limited to those places. */
#if defined(__GNUC__)
#define EHSS_SLOTS_BEGIN                                                                       \
    _Pragma("GCC diagnostic push") _Pragma("GCC diagnostic ignored \"-Wpedantic\"")
#define EHSS_SLOTS_END _Pragma("GCC diagnostic pop")
#else
#define EHSS_SLOTS_BEGIN
#define EHSS_SLOTS_END
#endif

/* The first members of every core object: the bound exchange table (inputs then outputs,
 * or NULL), what keeps it alive, and the last error message. A core object starts with
 * EHSS_CORE_HEAD and may be used as an EhssCoreObject. */
#define EHSS_CORE_HEAD                                                                         \
    PyObject_HEAD double *table;                                                               \
    PyObject *owner;                                                                           \
    char message[512];

typedef struct {
    EHSS_CORE_HEAD
} EhssCoreObject;

/* seq (a tuple of n floats) into values; -1 with an exception set (what: for the message). */
static int ehss_read_floats(PyObject *seq, double *values, Py_ssize_t n, const char *what) {
    if (!PyTuple_Check(seq) || PyTuple_Size(seq) != n) {
        PyErr_Format(PyExc_TypeError, "expected a tuple of %zd floats (%s)", n, what);
        return -1;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        values[i] = PyFloat_AsDouble(PyTuple_GetItem(seq, i));
        if (values[i] == -1.0 && PyErr_Occurred()) return -1;
    }
    return 0;
}

/* values[0 .. n) as a new tuple (as_list: a list), or NULL with an exception set. */
static PyObject *ehss_floats(const double *values, Py_ssize_t n, int as_list) {
    PyObject *out = as_list ? PyList_New(n) : PyTuple_New(n);
    if (out == NULL) return NULL;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *item = PyFloat_FromDouble(values[i]);
        if (item == NULL ||
            (as_list ? PyList_SetItem(out, i, item) : PyTuple_SetItem(out, i, item)) < 0) {
            Py_DECREF(out);
            return NULL;
        }
    }
    return out;
}

/* bind(address, owner): the exchange table at address, kept alive by owner. */
static PyObject *ehss_core_bind(PyObject *self, PyObject *args) {
    PyObject *address, *owner;
    EhssCoreObject *obj = (EhssCoreObject *)self;
    if (!PyArg_ParseTuple(args, "OO:bind", &address, &owner)) return NULL;
    void *table = PyLong_AsVoidPtr(address);
    if (table == NULL) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "bind(): address is 0");
        return NULL;
    }
    Py_INCREF(owner);
    Py_XDECREF(obj->owner);
    obj->owner = owner;
    obj->table = (double *)table;
    Py_RETURN_NONE;
}

/* The bound table, or NULL with RuntimeError naming the call. */
static double *ehss_core_table(PyObject *self, const char *call) {
    double *table = ((EhssCoreObject *)self)->table;
    if (table == NULL) PyErr_Format(PyExc_RuntimeError, "%s: no exchange table bound", call);
    return table;
}

/* Defines Prefix_outputs (outputs() -> the current outputs, a tuple) and Prefix_publish
 * (publish(): the current outputs into the bound table, after its n_in inputs) of a core
 * object of type Object whose core, its member field, gives its n_out outputs through
 * outputs_of(const Core *, double *). */
#define EHSS_OUTPUT_METHODS(Prefix, Object, field, outputs_of, n_in, n_out)                    \
    static PyObject *Prefix##_outputs(PyObject *self, PyObject *unused) {                      \
        (void)unused;                                                                          \
        double out[n_out];                                                                     \
        outputs_of(&((Object *)self)->field, out);                                             \
        return ehss_floats(out, n_out, 0);                                                     \
    }                                                                                          \
    static PyObject *Prefix##_publish(PyObject *self, PyObject *unused) {                      \
        (void)unused;                                                                          \
        double *table = ehss_core_table(self, "publish()");                                    \
        if (table == NULL) return NULL;                                                        \
        outputs_of(&((Object *)self)->field, table + (n_in));                                  \
        Py_RETURN_NONE;                                                                        \
    }

/* The method-table entries of the methods every core object has: bind (ehss_core_bind),
 * and the outputs and publish of EHSS_OUTPUT_METHODS(Prefix, ...). */
#define EHSS_CORE_METHODS(Prefix)                                                              \
    {"bind", ehss_core_bind, METH_VARARGS, "bind(address, owner): the exchange table"},        \
        {"outputs", Prefix##_outputs, METH_NOARGS, "outputs() -> the current outputs"},        \
        {"publish", Prefix##_publish, METH_NOARGS,                                             \
         "publish(): the current outputs into the table"}

/* Adds the new reference value (NULL: an exception is set) to module as name, released
 * on failure; 0, or -1 with an exception set. */
static int ehss_add_object(PyObject *module, const char *name, PyObject *value) {
    if (value == NULL || PyModule_AddObject(module, name, value) < 0) {
        Py_XDECREF(value);
        return -1;
    }
    return 0;
}

/* What every core module holds: its object type from spec, named type_name, and the
 * constants SOURCE_SHA256 (EHSS_SOURCE_SHA256, defined by the build), N_INPUTS and
 * N_OUTPUTS; 0, or -1 with an exception set. */
static int ehss_add_core(PyObject *module, const char *type_name, PyType_Spec *spec,
                         long n_inputs, long n_outputs) {
    if (ehss_add_object(module, type_name, PyType_FromSpec(spec)) < 0 ||
        PyModule_AddStringConstant(module, "SOURCE_SHA256", EHSS_SOURCE_SHA256) < 0 ||
        PyModule_AddIntConstant(module, "N_INPUTS", n_inputs) < 0 ||
        PyModule_AddIntConstant(module, "N_OUTPUTS", n_outputs) < 0)
        return -1;
    return 0;
}

/* The module name (a C identifier: _plant_core) with its docstring, methods and exec slot:
 * its slots, its definition and PyInit_<name>, multi-phase initialisation. */
#define EHSS_CORE_MODULE(name, doc, methods, exec)                                             \
    EHSS_SLOTS_BEGIN                                                                           \
    static PyModuleDef_Slot module_slots[] = {{Py_mod_exec, exec}, {0, NULL}};                 \
    EHSS_SLOTS_END                                                                             \
    static struct PyModuleDef module_def = {PyModuleDef_HEAD_INIT, #name, doc,  0,   methods,  \
                                            module_slots,          NULL,  NULL, NULL};         \
    PyMODINIT_FUNC PyInit_##name(void) { return PyModuleDef_Init(&module_def); }

/* The deallocator of a core object (a heap type). */
static void ehss_core_dealloc(PyObject *self) {
    PyTypeObject *type = Py_TYPE(self);
    Py_XDECREF(((EhssCoreObject *)self)->owner);
    EHSS_SLOTS_BEGIN
    freefunc release = (freefunc)PyType_GetSlot(type, Py_tp_free);
    EHSS_SLOTS_END
    release(self);
    Py_DECREF(type);
}

#endif
