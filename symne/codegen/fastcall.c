/* Fast calls: one state from Python into a compiled kernel, with no cffi in between.
 *
 * Part of symne (the same for every robot), copied into every generated package with a C target,
 * whose build.py builds it once per interpreter (fastcall()).  make(address, arity, n, rows, cols,
 * fallback) returns a callable.  Called with `arity` positional float64 arrays of shape (n,), C
 * contiguous, it allocates the output (n,), (rows, cols) or so, calls the kernel at `address`,
 *     int kernel(const double *a1, ..., const double *a_arity, double *out),
 * and returns the output.  Anything else (other types or shapes, a batch, keywords, a non-zero
 * status such as the NaN check's) is handed to `fallback(*args)`, the Python path that converts,
 * loops or raises the one-line error; so this file decides nothing the Python code does not.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <stddef.h>
#include <stdint.h>

typedef int (*kernel1)(const double *, double *);
typedef int (*kernel2)(const double *, const double *, double *);
typedef int (*kernel3)(const double *, const double *, const double *, double *);
typedef int (*kernel4)(const double *, const double *, const double *, const double *, double *);

typedef struct {
    PyObject_HEAD
    vectorcallfunc vectorcall;
    void *kernel;
    int arity;
    npy_intp n;
    int out_ndim;
    npy_intp out_dims[2];
    PyObject *fallback;
    PyObject *dict; /* __name__, __doc__: a method's own documentation */
} FastCall;

static int is_state(PyObject *a, npy_intp n) {
    if (!PyArray_CheckExact(a)) return 0;
    PyArrayObject *arr = (PyArrayObject *)a;
    return PyArray_TYPE(arr) == NPY_DOUBLE && PyArray_NDIM(arr) == 1 && PyArray_DIM(arr, 0) == n &&
           PyArray_IS_C_CONTIGUOUS(arr) && PyArray_ISNOTSWAPPED(arr) && PyArray_ISALIGNED(arr);
}

static PyObject *fast_vectorcall(PyObject *self_obj, PyObject *const *args, size_t nargsf, PyObject *kwnames) {
    FastCall *self = (FastCall *)self_obj;
    Py_ssize_t nargs = PyVectorcall_NARGS(nargsf);
    const double *in[4];
    int i, status;
    if (kwnames != NULL || nargs != self->arity) goto general;
    for (i = 0; i < self->arity; i++) {
        if (!is_state(args[i], self->n)) goto general;
        in[i] = (const double *)PyArray_DATA((PyArrayObject *)args[i]);
    }
    {
        PyObject *out = PyArray_SimpleNew(self->out_ndim, self->out_dims, NPY_DOUBLE);
        double *o;
        if (out == NULL) return NULL;
        o = (double *)PyArray_DATA((PyArrayObject *)out);
        switch (self->arity) {
        case 1: status = ((kernel1)self->kernel)(in[0], o); break;
        case 2: status = ((kernel2)self->kernel)(in[0], in[1], o); break;
        case 3: status = ((kernel3)self->kernel)(in[0], in[1], in[2], o); break;
        default: status = ((kernel4)self->kernel)(in[0], in[1], in[2], in[3], o); break;
        }
        if (status == 0) return out;
        Py_DECREF(out); /* the Python path says which argument is not finite */
    }
general:
    return PyObject_Vectorcall(self->fallback, args, nargsf, kwnames);
}

static void fast_dealloc(PyObject *self_obj) {
    FastCall *self = (FastCall *)self_obj;
    PyObject_GC_UnTrack(self_obj);
    Py_CLEAR(self->fallback);
    Py_CLEAR(self->dict);
    PyObject_GC_Del(self_obj);
}

static int fast_traverse(PyObject *self_obj, visitproc visit, void *arg) {
    Py_VISIT(((FastCall *)self_obj)->fallback);
    Py_VISIT(((FastCall *)self_obj)->dict);
    return 0;
}

static int fast_clear(PyObject *self_obj) {
    Py_CLEAR(((FastCall *)self_obj)->fallback);
    Py_CLEAR(((FastCall *)self_obj)->dict);
    return 0;
}

static PyObject *fast_get_fallback(PyObject *self_obj, void *closure) {
    (void)closure;
    return Py_NewRef(((FastCall *)self_obj)->fallback);
}

static PyGetSetDef fast_getset[] = {
    {"fallback", fast_get_fallback, NULL, "The Python function every other call goes to.", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject FastCallType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "symne_fastcall.FastCall",
    .tp_basicsize = sizeof(FastCall),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC | Py_TPFLAGS_HAVE_VECTORCALL,
    .tp_doc = "A compiled kernel called with one state; any other call goes to its fallback.",
    .tp_call = PyVectorcall_Call,
    .tp_vectorcall_offset = offsetof(FastCall, vectorcall),
    .tp_dealloc = fast_dealloc,
    .tp_traverse = fast_traverse,
    .tp_clear = fast_clear,
    .tp_getset = fast_getset,
    .tp_dictoffset = offsetof(FastCall, dict),
};

static PyObject *make(PyObject *module, PyObject *args) {
    unsigned long long address;
    int arity, rows, cols;
    Py_ssize_t n;
    PyObject *fallback;
    FastCall *self;
    (void)module;
    if (!PyArg_ParseTuple(args, "KinniO", &address, &arity, &n, &rows, &cols, &fallback)) return NULL;
    if (arity < 1 || arity > 4 || n < 1 || rows < 0 || cols < 0 || !PyCallable_Check(fallback)) {
        PyErr_SetString(PyExc_ValueError, "make: expected arity 1-4, n >= 1, rows, cols >= 0, a callable");
        return NULL;
    }
    self = PyObject_GC_New(FastCall, &FastCallType);
    if (self == NULL) return NULL;
    self->vectorcall = fast_vectorcall;
    self->kernel = (void *)(uintptr_t)address;
    self->arity = arity;
    self->n = n;
    /* rows == 0: a vector (n,); else (rows, cols). */
    self->out_ndim = rows == 0 ? 1 : 2;
    self->out_dims[0] = rows == 0 ? n : rows;
    self->out_dims[1] = cols;
    self->fallback = Py_NewRef(fallback);
    self->dict = NULL;
    PyObject_GC_Track((PyObject *)self);
    return (PyObject *)self;
}

static PyMethodDef methods[] = {
    {"make", make, METH_VARARGS, "make(address, arity, n, rows, cols, fallback) -> FastCall"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module_def = {PyModuleDef_HEAD_INIT, "symne_fastcall", NULL, -1, methods,
                                        NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit_symne_fastcall(void) {
    PyObject *m;
    import_array();
    if (PyType_Ready(&FastCallType) < 0) return NULL;
    m = PyModule_Create(&module_def);
    if (m == NULL) return NULL;
    Py_INCREF(&FastCallType);
    if (PyModule_AddObject(m, "FastCall", (PyObject *)&FastCallType) < 0) {
        Py_DECREF(&FastCallType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
