/* The Python module sixdof_id.kernels._native: an empty module whose shared library holds
 * the native kernels (native.h).  kernels/native.py imports it to find the library and
 * calls the kernels through ctypes, which releases the GIL for each call. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

static struct PyModuleDef native_module = {
    PyModuleDef_HEAD_INIT, "_native",
    "The native (C) kernels of sixdof-id; called through ctypes by sixdof_id.kernels.native.",
    -1, NULL, NULL, NULL, NULL, NULL,
};

#ifndef SX_SOURCE_HASH
#define SX_SOURCE_HASH "unknown"
#endif

/* the sha256 of the C sources this library was built from (kernels/source_hash.py) */
const char *sx_source_hash(void);
const char *sx_source_hash(void)
{
    return SX_SOURCE_HASH;
}

PyMODINIT_FUNC PyInit__native(void)
{
    return PyModule_Create(&native_module);
}
