/* The extension's module object and its build stamp. The kernels are plain C functions in the
 * other files of this folder, called through ctypes (framework/native/__init__.py); the module
 * exists so that setuptools builds and installs the shared library like any extension. */
#include <Python.h>

#ifndef TP_SOURCE_HASH
#define TP_SOURCE_HASH "unknown"
#endif

const char *tp_source_hash(void) { return TP_SOURCE_HASH; }

static struct PyModuleDef tp_module = {PyModuleDef_HEAD_INIT, "_lib", "tripod's compiled kernels (C)",
                                       -1, NULL};

PyMODINIT_FUNC PyInit__lib(void) { return PyModule_Create(&tp_module); }
