/* A minimal FMI 2.0 co-simulation host for the tests (tests/test_fmu_host_c.py).
 *
 * Usage: fmi2_host SCRIPT. Each line of SCRIPT is one command; the first token after the command is
 * the FMU slot (0..7):
 *   load S PATH_TO_SO                 dlopen (RTLD_NOW | RTLD_LOCAL) and resolve the functions
 *   instantiate S NAME GUID URI LOG   fmi2Instantiate (co-simulation, LOG = 0 or 1)
 *   setup S T0                        fmi2SetupExperiment (no tolerance, no stop time)
 *   enter S / exit S / terminate S / free S
 *   unload S                          dlclose
 *   setr S VR VALUE [VR VALUE ...]    fmi2SetReal;  seti: fmi2SetInteger
 *   sets S VR TEXT                    fmi2SetString (TEXT without spaces)
 *   step S T H                        fmi2DoStep
 *   getr S VR [VR ...]                fmi2GetReal, printed as "getr S v1 v2 ..." (%.17g)
 * Logger messages are printed as "log STATUS CATEGORY MESSAGE" (newlines as " | ").
 * Exit status: 0 done; 2 a call returned fmi2Error or worse; 3 fmi2Instantiate returned NULL;
 * 4 dlopen or dlsym failed; 5 a bad script line.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define SLOTS 8
#define MAXV 1024

typedef struct {
    void *handle;
    fmi2Component c;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetStringTYPE *set_string;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
} slot_t;

static slot_t slots[SLOTS];

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    (void)instance;
    char text[16384];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    for (char *p = text; *p; p++)
        if (*p == '\n') *p = '|';
    printf("log %d %s %s\n", (int)status, category ? category : "-", text);
    fflush(stdout);
}

static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static void check(const char *what, fmi2Status status) {
    if (status > fmi2Warning) {
        printf("status %s %d\n", what, (int)status);
        fflush(stdout);
        exit(2);
    }
}

#define RESOLVE(field, name) \
    if (!(s->field = (name##TYPE *)dlsym(s->handle, #name))) { printf("dlsym %s failed\n", #name); exit(4); }

int main(int argc, char **argv) {
    if (argc != 2) { fprintf(stderr, "usage: fmi2_host SCRIPT\n"); return 5; }
    FILE *script = fopen(argv[1], "r");
    if (!script) { perror(argv[1]); return 5; }
    static char line[1 << 16];
    fmi2ValueReference vr[MAXV];
    fmi2Real real[MAXV];
    fmi2Integer integer[MAXV];
    while (fgets(line, sizeof line, script)) {
        char *save = NULL;
        char *cmd = strtok_r(line, " \n", &save);
        if (!cmd) continue;
        char *slot_text = strtok_r(NULL, " \n", &save);
        int k = slot_text ? atoi(slot_text) : -1;
        if (k < 0 || k >= SLOTS) { printf("bad slot in %s\n", cmd); return 5; }
        slot_t *s = &slots[k];
        if (!strcmp(cmd, "load")) {
            char *path = strtok_r(NULL, " \n", &save);
            s->handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
            if (!s->handle) { printf("dlopen failed: %s\n", dlerror()); return 4; }
            RESOLVE(instantiate, fmi2Instantiate) RESOLVE(free_instance, fmi2FreeInstance)
            RESOLVE(setup, fmi2SetupExperiment) RESOLVE(enter, fmi2EnterInitializationMode)
            RESOLVE(exit_init, fmi2ExitInitializationMode) RESOLVE(terminate, fmi2Terminate)
            RESOLVE(set_real, fmi2SetReal) RESOLVE(set_integer, fmi2SetInteger)
            RESOLVE(set_string, fmi2SetString) RESOLVE(get_real, fmi2GetReal) RESOLVE(do_step, fmi2DoStep)
        } else if (!strcmp(cmd, "unload")) {
            if (dlclose(s->handle) != 0) { printf("dlclose failed: %s\n", dlerror()); return 4; }
            s->handle = NULL;
        } else if (!strcmp(cmd, "instantiate")) {
            char *name = strtok_r(NULL, " \n", &save), *guid = strtok_r(NULL, " \n", &save);
            char *uri = strtok_r(NULL, " \n", &save), *log = strtok_r(NULL, " \n", &save);
            s->c = s->instantiate(name, fmi2CoSimulation, guid, uri, &callbacks, fmi2False,
                                  log && atoi(log) ? fmi2True : fmi2False);
            if (!s->c) { printf("instantiate NULL\n"); return 3; }
        } else if (!strcmp(cmd, "setup")) {
            check("setup", s->setup(s->c, fmi2False, 0.0, atof(strtok_r(NULL, " \n", &save)), fmi2False, 0.0));
        } else if (!strcmp(cmd, "enter")) {
            check("enter", s->enter(s->c));
        } else if (!strcmp(cmd, "exit")) {
            check("exit", s->exit_init(s->c));
        } else if (!strcmp(cmd, "terminate")) {
            check("terminate", s->terminate(s->c));
        } else if (!strcmp(cmd, "free")) {
            s->free_instance(s->c);
            s->c = NULL;
        } else if (!strcmp(cmd, "setr") || !strcmp(cmd, "seti")) {
            size_t n = 0;
            for (char *t; (t = strtok_r(NULL, " \n", &save)) && n < MAXV; n++) {
                vr[n] = (fmi2ValueReference)strtoul(t, NULL, 10);
                char *v = strtok_r(NULL, " \n", &save);
                if (!v) { printf("setr/seti: a value reference without a value\n"); return 5; }
                char *end = NULL;
                real[n] = strtod(v, &end);
                if (*end) { printf("setr/seti: %s is not a number\n", v); return 5; }
                integer[n] = (fmi2Integer)real[n];
            }
            if (cmd[3] == 'r') check("setr", s->set_real(s->c, vr, n, real));
            else check("seti", s->set_integer(s->c, vr, n, integer));
        } else if (!strcmp(cmd, "sets")) {
            vr[0] = (fmi2ValueReference)strtoul(strtok_r(NULL, " \n", &save), NULL, 10);
            fmi2String text = strtok_r(NULL, "\n", &save);
            check("sets", s->set_string(s->c, vr, 1, &text));
        } else if (!strcmp(cmd, "step")) {
            double t = atof(strtok_r(NULL, " \n", &save));
            double h = atof(strtok_r(NULL, " \n", &save));
            check("step", s->do_step(s->c, t, h, fmi2True));
        } else if (!strcmp(cmd, "getr")) {
            size_t n = 0;
            for (char *t; (t = strtok_r(NULL, " \n", &save)) && n < MAXV; n++)
                vr[n] = (fmi2ValueReference)strtoul(t, NULL, 10);
            check("getr", s->get_real(s->c, vr, n, real));
            printf("getr %d", k);
            for (size_t i = 0; i < n; i++) printf(" %.17g", real[i]);
            printf("\n");
        } else {
            printf("unknown command %s\n", cmd);
            return 5;
        }
    }
    fflush(stdout);
    return 0;
}
