/* A minimal FMI 2.0 Co-Simulation master, compiled natively (against the
 * linux64 binary) and with MinGW-w64 (against the win64 DLL, run under Wine)
 * by tests/python/test_platforms.py, so the two platforms' binaries run the
 * same scenario through the same code and their traces can be compared.
 *
 * It couples MRBrakeDriver's pedal_displacement into MRBrakePedal's input at
 * every step of H seconds up to STOP and prints, per step, the time, the
 * displacement and the pedal's outputs VRS as %.17g (exact doubles).
 * At STATE_T it serializes the pedal's FMU state into STATE_OUT and, if
 * STATE_IN is given, replaces the state with the one deserialized from it.
 *
 *   fmu_master PEDAL_LIB PEDAL_GUID DRIVER_LIB DRIVER_GUID SCENARIO MODE
 *              H STOP VRS STATE_T STATE_OUT [STATE_IN]
 *
 * VRS is a comma-separated list of Real value references. Exit status: 0
 * when every call answered fmi2OK, 1 otherwise (the failing call on stderr). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE lib_t;
static lib_t lib_open(const char *path) { return LoadLibraryA(path); }
static void *lib_sym(lib_t lib, const char *name) { return (void *)GetProcAddress(lib, name); }
static const char *lib_error(void) {
    static char text[64];
    snprintf(text, sizeof text, "Windows error %lu", (unsigned long)GetLastError());
    return text;
}
#else
#include <dlfcn.h>
typedef void *lib_t;
static lib_t lib_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(lib_t lib, const char *name) { return dlsym(lib, name); }
static const char *lib_error(void) { return dlerror(); }
#endif

/* fmi2TypesPlatform.h and fmi2FunctionTypes.h, as far as used here. */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Byte;
typedef const char *fmi2String;
typedef int fmi2Status; /* fmi2OK = 0 */
typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(fmi2String, int, fmi2String, fmi2String,
                                     const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef void (*FreeInstance)(fmi2Component);
typedef fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
typedef fmi2Status (*Component)(fmi2Component);
typedef fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
typedef fmi2Status (*SetInteger)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Integer *);
typedef fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*GetFMUstate)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*SetFMUstate)(fmi2Component, fmi2FMUstate);
typedef fmi2Status (*FreeFMUstate)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*SerializedSize)(fmi2Component, fmi2FMUstate, size_t *);
typedef fmi2Status (*Serialize)(fmi2Component, fmi2FMUstate, fmi2Byte *, size_t);
typedef fmi2Status (*DeSerialize)(fmi2Component, const fmi2Byte *, size_t, fmi2FMUstate *);

typedef struct {
    Instantiate instantiate;
    FreeInstance free_instance;
    SetupExperiment setup;
    Component enter_init, exit_init, terminate;
    GetReal get_real;
    SetReal set_real;
    SetInteger set_integer;
    DoStep do_step;
    GetFMUstate get_state;
    SetFMUstate set_state;
    FreeFMUstate free_state;
    SerializedSize serialized_size;
    Serialize serialize;
    DeSerialize deserialize;
} Fmu;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s %d %s] ", name ? name : "?", status, category ? category : "");
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static void fail(const char *what) {
    fprintf(stderr, "fmu_master: %s\n", what);
    exit(1);
}

static void check(fmi2Status status, const char *call) {
    if (status != 0) {
        fprintf(stderr, "fmu_master: %s answered status %d\n", call, status);
        exit(1);
    }
}

static void *symbol(lib_t lib, const char *name) {
    void *f = lib_sym(lib, name);
    if (!f) {
        fprintf(stderr, "fmu_master: %s not exported\n", name);
        exit(1);
    }
    return f;
}

static Fmu load(const char *path) {
    lib_t lib = lib_open(path);
    if (!lib) {
        fprintf(stderr, "fmu_master: cannot load %s: %s\n", path, lib_error());
        exit(1);
    }
    Fmu f;
    f.instantiate = (Instantiate)symbol(lib, "fmi2Instantiate");
    f.free_instance = (FreeInstance)symbol(lib, "fmi2FreeInstance");
    f.setup = (SetupExperiment)symbol(lib, "fmi2SetupExperiment");
    f.enter_init = (Component)symbol(lib, "fmi2EnterInitializationMode");
    f.exit_init = (Component)symbol(lib, "fmi2ExitInitializationMode");
    f.terminate = (Component)symbol(lib, "fmi2Terminate");
    f.get_real = (GetReal)symbol(lib, "fmi2GetReal");
    f.set_real = (SetReal)symbol(lib, "fmi2SetReal");
    f.set_integer = (SetInteger)symbol(lib, "fmi2SetInteger");
    f.do_step = (DoStep)symbol(lib, "fmi2DoStep");
    f.get_state = (GetFMUstate)symbol(lib, "fmi2GetFMUstate");
    f.set_state = (SetFMUstate)symbol(lib, "fmi2SetFMUstate");
    f.free_state = (FreeFMUstate)symbol(lib, "fmi2FreeFMUstate");
    f.serialized_size = (SerializedSize)symbol(lib, "fmi2SerializedFMUstateSize");
    f.serialize = (Serialize)symbol(lib, "fmi2SerializeFMUstate");
    f.deserialize = (DeSerialize)symbol(lib, "fmi2DeSerializeFMUstate");
    return f;
}

static fmi2Component start(const Fmu *f, const char *name, const char *guid,
                           const fmi2CallbackFunctions *callbacks, double stop,
                           fmi2ValueReference vr, fmi2Integer value) {
    fmi2Component c = f->instantiate(name, 1 /* fmi2CoSimulation */, guid, NULL, callbacks, 0, 0);
    if (!c) fail("fmi2Instantiate returned NULL");
    check(f->setup(c, 0, 0.0, 0.0, 1, stop), "fmi2SetupExperiment");
    check(f->enter_init(c), "fmi2EnterInitializationMode");
    check(f->set_integer(c, &vr, 1, &value), "fmi2SetInteger");
    check(f->exit_init(c), "fmi2ExitInitializationMode");
    return c;
}

/* Serializes the current state of `c` into `path`. */
static void save_state(const Fmu *f, fmi2Component c, const char *path) {
    fmi2FMUstate state = NULL;
    size_t size = 0;
    check(f->get_state(c, &state), "fmi2GetFMUstate");
    check(f->serialized_size(c, state, &size), "fmi2SerializedFMUstateSize");
    fmi2Byte *bytes = malloc(size ? size : 1);
    if (!bytes) fail("out of memory");
    check(f->serialize(c, state, bytes, size), "fmi2SerializeFMUstate");
    FILE *out = fopen(path, "wb");
    if (!out || fwrite(bytes, 1, size, out) != size || fclose(out) != 0) fail("cannot write the state file");
    free(bytes);
    check(f->free_state(c, &state), "fmi2FreeFMUstate");
}

/* Replaces the state of `c` with the one serialized in `path`. */
static void load_state(const Fmu *f, fmi2Component c, const char *path) {
    FILE *in = fopen(path, "rb");
    if (!in) fail("cannot open the state file");
    static fmi2Byte bytes[1 << 20];
    size_t size = fread(bytes, 1, sizeof bytes, in);
    if (ferror(in) || !feof(in)) fail("cannot read the state file (or it is over 1 MiB)");
    fclose(in);
    fmi2FMUstate state = NULL;
    check(f->deserialize(c, bytes, size, &state), "fmi2DeSerializeFMUstate");
    check(f->set_state(c, state), "fmi2SetFMUstate");
    check(f->free_state(c, &state), "fmi2FreeFMUstate");
}

int main(int argc, char **argv) {
    if (argc != 12 && argc != 13) {
        fprintf(stderr, "usage: %s PEDAL_LIB PEDAL_GUID DRIVER_LIB DRIVER_GUID SCENARIO MODE H STOP VRS "
                        "STATE_T STATE_OUT [STATE_IN]\n", argv[0]);
        return 2;
    }
    const double h = atof(argv[7]), stop = atof(argv[8]), state_t = atof(argv[10]);
    fmi2ValueReference vrs[64];
    size_t n = 0;
    for (char *p = strtok(argv[9], ","); p && n < 64; p = strtok(NULL, ",")) vrs[n++] = (fmi2ValueReference)atoi(p);
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    Fmu pedal = load(argv[1]), driver = load(argv[3]);
    /* The driver's `scenario` is value reference 1, the pedal's `controller_mode` 12. */
    fmi2Component d = start(&driver, "driver", argv[4], &callbacks, stop, 1, atoi(argv[5]));
    fmi2Component p = start(&pedal, "pedal", argv[2], &callbacks, stop, 12, atoi(argv[6]));
    const fmi2ValueReference displacement = 0;
    fmi2Real out[64], s = 0.0;
    long steps = (long)(stop / h + 0.5);
    int saved = 0;
    for (long k = 0; k <= steps; k++) {
        double t = k * h;
        if (!saved && t >= state_t - 1e-12) {
            save_state(&pedal, p, argv[11]);
            if (argc == 13) load_state(&pedal, p, argv[12]);
            saved = 1;
        }
        check(driver.get_real(d, &displacement, 1, &s), "fmi2GetReal (driver)");
        check(pedal.set_real(p, &displacement, 1, &s), "fmi2SetReal (pedal)");
        check(pedal.get_real(p, vrs, n, out), "fmi2GetReal (pedal)");
        printf("%.17g,%.17g", t, s);
        for (size_t i = 0; i < n; i++) printf(",%.17g", out[i]);
        putchar('\n');
        if (k == steps) break;
        check(driver.do_step(d, t, h, 1), "fmi2DoStep (driver)");
        check(pedal.do_step(p, t, h, 1), "fmi2DoStep (pedal)");
    }
    check(pedal.terminate(p), "fmi2Terminate (pedal)");
    check(driver.terminate(d), "fmi2Terminate (driver)");
    pedal.free_instance(p);
    driver.free_instance(d);
    return fflush(stdout) == 0 ? 0 : 1;
}
