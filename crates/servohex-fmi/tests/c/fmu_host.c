/*
 * A minimal FMI 2.0 co-simulation importer in C: loads an FMU's binary with dlopen, with no
 * Python in the process, and runs it with a constant command.
 *
 *   fmu_host LIBRARY RESOURCE_URI GUID STEPS STEP_SIZE N_INPUTS U VR...
 *
 * Instantiates the FMU (fmi2CoSimulation), sets the first N_INPUTS inputs (value references
 * 0 .. N_INPUTS-1, the commands u[1..n] of a plant FMU) to U, runs STEPS steps of STEP_SIZE
 * seconds, then prints the real values of the value references VR. On the way it checks what
 * the standard promises a caller, and makes one bad call (a step that is not a multiple of the
 * sample time) whose status and logged message it prints.
 *
 * Output on stdout, one record per line:
 *   version <fmi2GetVersion> <fmi2GetTypesPlatform>
 *   python <1 if a libpython is mapped into this process, else 0>
 *   t <time after the steps, from fmi2GetRealStatus(fmi2LastSuccessfulTime)>
 *   y <vr> <value>        (%.17g: reads back to the same double)
 *   bad_step <status> <logged message>
 * Exit status 0 when every call that should succeed did.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <link.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Boolean;
typedef int fmi2Status;
typedef void (*fmi2Logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
typedef struct {
    fmi2Logger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

static char last_message[4096];

static void logger(void *env, const char *instance, fmi2Status status, const char *category, const char *message, ...) {
    (void)env;
    (void)instance;
    (void)status;
    (void)category;
    va_list args;
    va_start(args, message);
    vsnprintf(last_message, sizeof last_message, message, args);
    va_end(args);
}

static int python_mapped = 0;

static int look_for_python(struct dl_phdr_info *info, size_t size, void *data) {
    (void)size;
    (void)data;
    if (info->dlpi_name != NULL && strstr(info->dlpi_name, "libpython") != NULL) python_mapped = 1;
    return 0;
}

static void *symbol(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (f == NULL) {
        fprintf(stderr, "missing symbol %s\n", name);
        exit(1);
    }
    return f;
}

static void check(fmi2Status status, const char *what) {
    if (status != 0) {
        fprintf(stderr, "%s: status %d: %s\n", what, status, last_message);
        exit(1);
    }
}

int main(int argc, char **argv) {
    if (argc < 8) {
        fprintf(stderr, "usage: fmu_host LIBRARY RESOURCE_URI GUID STEPS STEP_SIZE N_INPUTS U VR...\n");
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 1;
    }
    const char *(*version)(void) = (const char *(*)(void))symbol(lib, "fmi2GetVersion");
    const char *(*platform)(void) = (const char *(*)(void))symbol(lib, "fmi2GetTypesPlatform");
    fmi2Component (*instantiate)(const char *, int, const char *, const char *, const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean) =
        (fmi2Component(*)(const char *, int, const char *, const char *, const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean))symbol(lib, "fmi2Instantiate");
    fmi2Status (*setup)(fmi2Component, fmi2Boolean, double, double, fmi2Boolean, double) =
        (fmi2Status(*)(fmi2Component, fmi2Boolean, double, double, fmi2Boolean, double))symbol(lib, "fmi2SetupExperiment");
    fmi2Status (*enter)(fmi2Component) = (fmi2Status(*)(fmi2Component))symbol(lib, "fmi2EnterInitializationMode");
    fmi2Status (*exit_init)(fmi2Component) = (fmi2Status(*)(fmi2Component))symbol(lib, "fmi2ExitInitializationMode");
    fmi2Status (*set_real)(fmi2Component, const fmi2ValueReference *, size_t, const double *) =
        (fmi2Status(*)(fmi2Component, const fmi2ValueReference *, size_t, const double *))symbol(lib, "fmi2SetReal");
    fmi2Status (*get_real)(fmi2Component, const fmi2ValueReference *, size_t, double *) =
        (fmi2Status(*)(fmi2Component, const fmi2ValueReference *, size_t, double *))symbol(lib, "fmi2GetReal");
    fmi2Status (*do_step)(fmi2Component, double, double, fmi2Boolean) = (fmi2Status(*)(fmi2Component, double, double, fmi2Boolean))symbol(lib, "fmi2DoStep");
    fmi2Status (*real_status)(fmi2Component, int, double *) = (fmi2Status(*)(fmi2Component, int, double *))symbol(lib, "fmi2GetRealStatus");
    fmi2Status (*reset)(fmi2Component) = (fmi2Status(*)(fmi2Component))symbol(lib, "fmi2Reset");
    fmi2Status (*terminate)(fmi2Component) = (fmi2Status(*)(fmi2Component))symbol(lib, "fmi2Terminate");
    void (*free_instance)(fmi2Component) = (void (*)(fmi2Component))symbol(lib, "fmi2FreeInstance");

    printf("version %s %s\n", version(), platform());
    dl_iterate_phdr(look_for_python, NULL);
    printf("python %d\n", python_mapped);

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("host", 1, argv[3], argv[2], &callbacks, 0, 0);
    if (c == NULL) {
        fprintf(stderr, "fmi2Instantiate failed: %s\n", last_message);
        return 1;
    }
    long steps = strtol(argv[4], NULL, 10);
    double h = strtod(argv[5], NULL);
    size_t n_inputs = (size_t)strtoul(argv[6], NULL, 10);
    double u = strtod(argv[7], NULL);
    check(setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    check(enter(c), "fmi2EnterInitializationMode");
    check(exit_init(c), "fmi2ExitInitializationMode");
    fmi2ValueReference inputs[16];
    double values[16];
    if (n_inputs > 16) return 2;
    for (size_t i = 0; i < n_inputs; i++) {
        inputs[i] = (fmi2ValueReference)i;
        values[i] = u;
    }
    double t = 0.0;
    for (long k = 0; k < steps; k++) {
        check(set_real(c, inputs, n_inputs, values), "fmi2SetReal");
        check(do_step(c, t, h, 1), "fmi2DoStep");
        t = (double)(k + 1) * h;
    }
    double reached = 0.0;
    check(real_status(c, 2, &reached), "fmi2GetRealStatus");
    printf("t %.17g\n", reached);
    for (int a = 8; a < argc; a++) {
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[a], NULL, 10);
        double y = 0.0;
        check(get_real(c, &vr, 1, &y), "fmi2GetReal");
        printf("y %u %.17g\n", vr, y);
    }
    fmi2Status bad = do_step(c, t, 0.37 * h, 1);
    printf("bad_step %d %s\n", bad, last_message);
    check(reset(c), "fmi2Reset");
    check(setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment after fmi2Reset");
    check(enter(c), "fmi2EnterInitializationMode after fmi2Reset");
    check(exit_init(c), "fmi2ExitInitializationMode after fmi2Reset");
    check(terminate(c), "fmi2Terminate");
    free_instance(c);
    dlclose(lib);
    return bad == 3 ? 0 : 1;
}
