/* og5_pythonfmu_shim.c: a thin FMI 2.0 co-simulation binary in front of pythonfmu's.
 *
 * pythonfmu 0.7's fmi2Instantiate passes neither fmuType nor fmuGUID to Python, so the
 * Python adapter cannot refuse a wrong GUID or a Model Exchange instantiation. This shim is
 * the FMU's binaries/<platform>/<id>.so|.dll; pythonfmu's binary ships beside it as
 * <id>_pythonfmu.so|.dll. fmi2Instantiate checks the type and the GUID first (logging an
 * error through the importer's callbacks and returning NULL, the inner library untouched);
 * every other function is forwarded through a function pointer, with pythonfmu's component
 * inside the shim's own (Og5Shim: the importer's callbacks, for the shim's own refusals).
 *
 * Two more pythonfmu 0.7 defects are closed here, both host crashes:
 * - its fmi2Instantiate turns only "%20" of the resources URI into a space and then uses the
 *   rest as a path, so a folder with any other percent-encoded character (non-ASCII, '%',
 *   '#', ';', ...) is not found and the instantiation crashes. The shim decodes the URI and
 *   passes file://<decoded path>; a path that itself holds "%20" (which pythonfmu would turn
 *   into a space) is passed as /proc/self/fd/<n> of the opened folder (Linux; refused in
 *   one line on Windows, where pythonfmu's DLL also reads only ASCII paths). A location
 *   that is no file URI, or whose folder has no slavemodule.txt, is refused before
 *   pythonfmu runs.
 * - its FMU state functions dereference the state (pointer) unchecked, and an exception in
 *   Python then frees the instance's objects: a NULL state, NULL pointer or short buffer is
 *   refused here with a log line (fmi2FreeFMUstate of a NULL state does nothing, as FMI 2.0
 *   says), and a freed state is set to NULL.
 *
 * Compiled by og5_fmi.fmi.pythonfmu_shim with -DOG5_GUID="..." (the FMU's final guid) and
 * -DOG5_INNER="<id>_pythonfmu.so|.dll" (the inner file name, in the shim's own folder).
 */
#ifndef _WIN32
#define _GNU_SOURCE /* dladdr */
#include <dlfcn.h>
#include <fcntl.h>
#include <pthread.h>
#include <unistd.h>
#else
#include <windows.h>
#endif
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#if !defined(OG5_GUID) || !defined(OG5_INNER)
#error "compile with -DOG5_GUID=\"<guid>\" -DOG5_INNER=\"<inner library file name>\""
#endif

#ifdef _WIN32
#define OG5_EXPORT __declspec(dllexport)
#else
#define OG5_EXPORT __attribute__((visibility("default")))
#endif

/* X(name, parameters, arguments): the fmi2Status functions pythonfmu exports, forwarded
 * with pythonfmu's component (OG5_IN(c)). fmi2Instantiate, fmi2FreeInstance and the FMU state
 * functions (OG5_STATE_FUNCTIONS) are written out below; fmi2GetTypesPlatform and
 * fmi2GetVersion are answered here (constants). */
#define OG5_FORWARDED(X) \
    X(fmi2SetDebugLogging, (fmi2Component c, fmi2Boolean on, size_t n, \
      const fmi2String cat[]), (OG5_IN(c), on, n, cat)) \
    X(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean td, fmi2Real tol, \
      fmi2Real t0, fmi2Boolean sd, fmi2Real t1), (OG5_IN(c), td, tol, t0, sd, t1)) \
    X(fmi2EnterInitializationMode, (fmi2Component c), (OG5_IN(c))) \
    X(fmi2ExitInitializationMode, (fmi2Component c), (OG5_IN(c))) \
    X(fmi2Terminate, (fmi2Component c), (OG5_IN(c))) \
    X(fmi2Reset, (fmi2Component c), (OG5_IN(c))) \
    X(fmi2GetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, \
      fmi2Real v[]), (OG5_IN(c), vr, n, v)) \
    X(fmi2GetInteger, (fmi2Component c, const fmi2ValueReference vr[], \
      size_t n, fmi2Integer v[]), (OG5_IN(c), vr, n, v)) \
    X(fmi2GetBoolean, (fmi2Component c, const fmi2ValueReference vr[], \
      size_t n, fmi2Boolean v[]), (OG5_IN(c), vr, n, v)) \
    X(fmi2GetString, (fmi2Component c, const fmi2ValueReference vr[], \
      size_t n, fmi2String v[]), (OG5_IN(c), vr, n, v)) \
    X(fmi2SetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, \
      const fmi2Real v[]), (OG5_IN(c), vr, n, v)) \
    X(fmi2SetInteger, (fmi2Component c, const fmi2ValueReference vr[], \
      size_t n, const fmi2Integer v[]), (OG5_IN(c), vr, n, v)) \
    X(fmi2SetBoolean, (fmi2Component c, const fmi2ValueReference vr[], \
      size_t n, const fmi2Boolean v[]), (OG5_IN(c), vr, n, v)) \
    X(fmi2SetString, (fmi2Component c, const fmi2ValueReference vr[], \
      size_t n, const fmi2String v[]), (OG5_IN(c), vr, n, v)) \
    X(fmi2GetDirectionalDerivative, (fmi2Component c, \
      const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[], size_t nz, \
      const fmi2Real dv[], fmi2Real dz[]), (OG5_IN(c), u, nu, z, nz, dv, dz)) \
    X(fmi2SetRealInputDerivatives, (fmi2Component c, \
      const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]), \
      (OG5_IN(c), vr, n, o, v)) \
    X(fmi2GetRealOutputDerivatives, (fmi2Component c, \
      const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]), \
      (OG5_IN(c), vr, n, o, v)) \
    X(fmi2DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean nsp), \
      (OG5_IN(c), t, h, nsp)) \
    X(fmi2CancelStep, (fmi2Component c), (OG5_IN(c))) \
    X(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind k, \
      fmi2Status *v), (OG5_IN(c), k, v)) \
    X(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind k, \
      fmi2Real *v), (OG5_IN(c), k, v)) \
    X(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind k, \
      fmi2Integer *v), (OG5_IN(c), k, v)) \
    X(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind k, \
      fmi2Boolean *v), (OG5_IN(c), k, v)) \
    X(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind k, \
      fmi2String *v), (OG5_IN(c), k, v))

#define OG5_STATE_FUNCTIONS(X) \
    X(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (OG5_IN(c), s)) \
    X(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate s), (OG5_IN(c), s)) \
    X(fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (OG5_IN(c), s)) \
    X(fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, \
      size_t *n), (OG5_IN(c), s, n)) \
    X(fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, \
      fmi2Byte b[], size_t n), (OG5_IN(c), s, b, n)) \
    X(fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], \
      size_t n, fmi2FMUstate *s), (OG5_IN(c), b, n, s))

/* The inner library's entry points, filled once (og5_load); they never change after. */
static struct {
#define OG5_POINTER(name, params, args) fmi2Status (*name) params;
    OG5_FORWARDED(OG5_POINTER)
    OG5_STATE_FUNCTIONS(OG5_POINTER)
    fmi2InstantiateTYPE *fmi2Instantiate;
    fmi2FreeInstanceTYPE *fmi2FreeInstance;
    void (*finalizePythonInterpreter)(void);
    int ok;
} inner;

/* Open <this binary's folder>/OG5_INNER and look up every forwarded function. Never closed:
 * pythonfmu's library cannot be unloaded anyway (STB_GNU_UNIQUE symbols). */
static void og5_load(void) {
    char path[4096];
    size_t dir;
#ifndef _WIN32
    Dl_info info;
    void *lib;
    if (!dladdr((void *)&og5_load, &info) || !info.dli_fname) return;
    snprintf(path, sizeof path, "%s", info.dli_fname);
#define OG5_SYM(lib, name) dlsym(lib, name)
#else
    HMODULE self, lib;
    if (!GetModuleHandleExA(GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS |
                            GET_MODULE_HANDLE_EX_FLAG_UNCHANGED_REFCOUNT,
                            (LPCSTR)&og5_load, &self)) return;
    if (!GetModuleFileNameA(self, path, sizeof path)) return;
#define OG5_SYM(lib, name) (void *)GetProcAddress(lib, name)
#endif
    dir = strlen(path);
    while (dir > 0 && path[dir - 1] != '/' && path[dir - 1] != '\\') dir--;
    if (dir + strlen(OG5_INNER) + 1 > sizeof path) return;
    strcpy(path + dir, OG5_INNER);
#ifndef _WIN32
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
#else
    /* altered search path: the inner DLL's own dependencies are looked up beside it first */
    lib = LoadLibraryExA(path, NULL, LOAD_WITH_ALTERED_SEARCH_PATH);
#endif
    if (!lib) return;
    inner.ok = 1;
#define OG5_LOOKUP(name, params, args) \
    *(void **)&inner.name = OG5_SYM(lib, #name); \
    if (!inner.name) inner.ok = 0;
    OG5_FORWARDED(OG5_LOOKUP)
    OG5_STATE_FUNCTIONS(OG5_LOOKUP)
    OG5_LOOKUP(fmi2Instantiate, _, _)
    OG5_LOOKUP(fmi2FreeInstance, _, _)
    *(void **)&inner.finalizePythonInterpreter = OG5_SYM(lib, "finalizePythonInterpreter");
}

#ifndef _WIN32
static pthread_once_t og5_once = PTHREAD_ONCE_INIT;
static int og5_loaded(void) { pthread_once(&og5_once, og5_load); return inner.ok; }
#else
static INIT_ONCE og5_once = INIT_ONCE_STATIC_INIT;
static BOOL CALLBACK og5_load_once(PINIT_ONCE once, PVOID arg, PVOID *ctx) {
    (void)once; (void)arg; (void)ctx;
    og5_load();
    return TRUE;
}
static int og5_loaded(void) {
    InitOnceExecuteOnce(&og5_once, og5_load_once, NULL, NULL);
    return inner.ok;
}
#endif

/* One instance: pythonfmu's component and what the shim needs to refuse calls itself. */
typedef struct {
    fmi2Component inner;
    fmi2CallbackFunctions f; /* the importer's (a copy) */
    char name[256];
    int fd; /* the resources folder held open for a /proc/self/fd path, or -1 */
} Og5Shim;

#define OG5_IN(c) (((Og5Shim *)(c))->inner)

/* Log an error through the importer's callbacks (if it gave a logger). */
static void og5_log(const fmi2CallbackFunctions *f, fmi2String name, const char *text) {
    if (f && f->logger)
        f->logger(f->componentEnvironment, name ? name : "", fmi2Error, "logStatusError",
                  "%s", text);
}

/* Log an fmi2Instantiate error through the importer's callbacks (if it gave a logger). */
static void og5_refuse(fmi2String name, const fmi2CallbackFunctions *f, const char *what,
                       const char *got, const char *expected) {
    char text[1024];
    snprintf(text, sizeof text, "fmi2Instantiate: %s %s refused, this FMU expects %s", what,
             got, expected);
    og5_log(f, name, text);
}

static int og5_hex(int ch) {
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

/* The folder of a file URI (file:///p, file:/p, file://localhost/p) percent-decoded into
 * out (Windows: "/C:/..."); NULL, or why it cannot be used. */
static const char *og5_uri_path(const char *uri, char *out, size_t size) {
    const char *p;
    size_t n = 0;
    if (!uri) return "is NULL";
    if (strncmp(uri, "file:", 5) != 0) return "is not a file: URI";
    p = uri + 5;
    if (strncmp(p, "//", 2) == 0) {
        p += 2;
        if (strncmp(p, "localhost/", 10) == 0) p += 9;
    }
    if (*p != '/') return "names a host or no absolute path";
    for (; *p; ++p) {
        int ch = (unsigned char)*p;
        if (ch == '%') {
            int hi = og5_hex(p[1]), lo = hi < 0 ? -1 : og5_hex(p[2]);
            if (lo < 0) return "has a '%' that is no %XX escape";
            ch = hi * 16 + lo;
            p += 2;
            if (ch == 0) return "encodes a NUL character";
        }
        if (n + 2 > size) return "is too long";
        out[n++] = (char)ch;
    }
    out[n] = '\0';
    return NULL;
}

/* The location passed to pythonfmu for the folder `path` (decoded) into uri; NULL, or why
 * pythonfmu cannot use it. *fd: a folder opened for /proc/self/fd (else -1). */
static const char *og5_inner_uri(const char *path, char *uri, size_t size, int *fd) {
    char file[4200];
    FILE *fh;
    const char *native = path;
    *fd = -1;
#ifdef _WIN32
    if (path[0] == '/' && path[1] && path[2] == ':') native = path + 1; /* /C:/... */
    for (const char *q = path; *q; ++q)
        if ((unsigned char)*q >= 0x80)
            return "has a non-ASCII character (pythonfmu's DLL reads ANSI paths)";
    if (strstr(path, "%20")) return "holds \"%20\", which pythonfmu reads as a space";
#endif
    snprintf(file, sizeof file, "%s/slavemodule.txt", native);
    fh = fopen(file, "rb");
    if (!fh) return "has no readable slavemodule.txt (not this FMU's resources folder)";
    fclose(fh);
#ifndef _WIN32
    if (strstr(path, "%20")) { /* pythonfmu would read it as a space: the folder's fd */
        *fd = open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (*fd < 0) return "holds \"%20\" and cannot be opened as a folder";
        snprintf(uri, size, "file:///proc/self/fd/%d", *fd);
        return NULL;
    }
#endif
    if ((size_t)snprintf(uri, size, "file://%s", path) >= size) return "is too long";
    return NULL;
}

FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

/* Check what pythonfmu does not pass to Python, then load and call the inner library. */
FMI2_Export fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                          fmi2String resources,
                                          const fmi2CallbackFunctions *f,
                                          fmi2Boolean visible, fmi2Boolean logging) {
    char path[4096], uri[4200], text[4400];
    const char *why;
    Og5Shim *shim;
    int fd;
    if (type != fmi2CoSimulation) {
        og5_refuse(name, f, "FMU type", type == fmi2ModelExchange ? "fmi2ModelExchange"
                   : "(unknown)", "fmi2CoSimulation");
        return NULL;
    }
    if (!guid || strcmp(guid, OG5_GUID) != 0) {
        og5_refuse(name, f, "GUID", guid ? guid : "(null)", OG5_GUID);
        return NULL;
    }
    if (!f || !f->logger) return NULL; /* pythonfmu logs through it unchecked */
    why = og5_uri_path(resources, path, sizeof path);
    if (!why) why = og5_inner_uri(path, uri, sizeof uri, &fd);
    if (why) {
        snprintf(text, sizeof text, "fmi2Instantiate: resource location %.4000s %s",
                 resources ? resources : "(null)", why);
        og5_log(f, name, text);
        return NULL;
    }
    if (!og5_loaded()) {
        og5_log(f, name, "fmi2Instantiate: cannot load pythonfmu's binary " OG5_INNER
                " beside this one (or it lacks an fmi2 function)");
    } else if ((shim = calloc(1, sizeof *shim)) != NULL) {
        shim->f = *f;
        shim->fd = fd;
        snprintf(shim->name, sizeof shim->name, "%s", name ? name : "");
        shim->inner = inner.fmi2Instantiate(name, type, guid, uri, f, visible, logging);
        if (shim->inner) return shim;
        free(shim);
    }
#ifndef _WIN32
    if (fd >= 0) close(fd);
#endif
    return NULL;
}

/* The rest: only valid with a component fmi2Instantiate returned, so the inner library is
 * loaded (NULL: fmi2Error, and fmi2FreeInstance does nothing). */
FMI2_Export void fmi2FreeInstance(fmi2Component c) {
    Og5Shim *shim = c;
    if (!shim) return;
    inner.fmi2FreeInstance(shim->inner);
#ifndef _WIN32
    if (shim->fd >= 0) close(shim->fd);
#endif
    free(shim);
}

#define OG5_FORWARD(name, params, args) \
    FMI2_Export fmi2Status name params { return c ? inner.name args : fmi2Error; }
OG5_FORWARDED(OG5_FORWARD)

/* An FMU state call the shim refuses: the reason in the instance's log, fmi2Error. */
static fmi2Status og5_bad_state(fmi2Component c, const char *fn, const char *why) {
    char text[512];
    snprintf(text, sizeof text, "%s: %s", fn, why);
    og5_log(&((Og5Shim *)c)->f, ((Og5Shim *)c)->name, text);
    return fmi2Error;
}

FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    fmi2Status status;
    if (!c) return fmi2Error;
    if (!s || !*s) return fmi2OK; /* FMI 2.0: a NULL state is ignored */
    status = inner.fmi2FreeFMUstate(OG5_IN(c), s);
    *s = NULL;
    return status;
}

/* Get and deserialize into a state the caller already holds: pythonfmu would drop it
 * without freeing it, so it is freed first (FMI 2.0 lets the FMU reuse it). */
FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    if (!c) return fmi2Error;
    if (!s) return og5_bad_state(c, "fmi2GetFMUstate", "the pointer to the state is NULL");
    fmi2FreeFMUstate(c, s);
    return inner.fmi2GetFMUstate(OG5_IN(c), s);
}

FMI2_Export fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                               fmi2FMUstate *s) {
    if (!c) return fmi2Error;
    if (!s || (!b && n))
        return og5_bad_state(c, "fmi2DeSerializeFMUstate", "the bytes or the pointer to the "
                             "state are NULL");
    fmi2FreeFMUstate(c, s);
    return inner.fmi2DeSerializeFMUstate(OG5_IN(c), b ? b : "", n, s);
}

FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    if (!c) return fmi2Error;
    if (!s) return og5_bad_state(c, "fmi2SetFMUstate", "the state is NULL");
    return inner.fmi2SetFMUstate(OG5_IN(c), s);
}

FMI2_Export fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    if (!c) return fmi2Error;
    if (!s || !n)
        return og5_bad_state(c, "fmi2SerializedFMUstateSize", "the state or the size is NULL");
    return inner.fmi2SerializedFMUstateSize(OG5_IN(c), s, n);
}

/* pythonfmu copies `n` bytes whatever the state's size: it gets the state's own size. */
FMI2_Export fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[],
                                             size_t n) {
    size_t need = 0;
    fmi2Status status;
    if (!c) return fmi2Error;
    if (!s || !b) return og5_bad_state(c, "fmi2SerializeFMUstate", "the state or the buffer "
                                       "is NULL");
    status = inner.fmi2SerializedFMUstateSize(OG5_IN(c), s, &need);
    if (status != fmi2OK) return status;
    if (n < need) return og5_bad_state(c, "fmi2SerializeFMUstate", "buffer too small");
    return inner.fmi2SerializeFMUstate(OG5_IN(c), s, b, need);
}

/* pythonfmu's extern "C" release of its interpreter guard (og5_fmi.fmi.pythonfmu_exit
 * looks it up in binaries/linux64/<id>.so, this shim): a no-op before the first load. */
OG5_EXPORT void finalizePythonInterpreter(void) {
    if (inner.ok && inner.finalizePythonInterpreter) inner.finalizePythonInterpreter();
}
