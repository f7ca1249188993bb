/* libcosim (the C API of libcosimc, as shipped in libcosimpy) driving one FMU from a C program: an
 * FMI host that is not a Python process and that extracts and loads the FMU with its own code
 * (FMI Library). Used by tests/test_fmu_host_c.py.
 *
 * Usage: cosim_host FMU STEP_NS N_STEPS VR [VR ...]
 * Prints "getr 0 v1 v2 ..." (%.17g) after every step; exit status 0, or 2 with libcosim's message.
 * The declarations follow libcosimc's cosim.h (and libcosimpy's ctypes signatures).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

typedef struct cosim_execution_s cosim_execution;
typedef struct cosim_slave_s cosim_slave;
typedef struct cosim_observer_s cosim_observer;

cosim_execution *cosim_execution_create(int64_t start_time, int64_t step_size);
cosim_slave *cosim_local_slave_create(const char *fmu_path, const char *instance_name);
int cosim_execution_add_slave(cosim_execution *execution, cosim_slave *slave);
cosim_observer *cosim_last_value_observer_create(void);
int cosim_execution_add_observer(cosim_execution *execution, cosim_observer *observer);
int cosim_execution_step(cosim_execution *execution, int64_t num_steps);
int cosim_observer_slave_get_real(cosim_observer *observer, int slave, const uint32_t variables[], size_t nv,
                                  double values[]);
const char *cosim_last_error_message(void);

static int fail(const char *what) {
    printf("error %s: %s\n", what, cosim_last_error_message());
    return 2;
}

int main(int argc, char **argv) {
    if (argc < 5) { fprintf(stderr, "usage: cosim_host FMU STEP_NS N_STEPS VR...\n"); return 5; }
    int64_t step_ns = strtoll(argv[2], NULL, 10);
    long n_steps = strtol(argv[3], NULL, 10);
    size_t nv = (size_t)(argc - 4);
    uint32_t *vr = calloc(nv, sizeof *vr);
    double *values = calloc(nv, sizeof *values);
    for (size_t i = 0; i < nv; i++) vr[i] = (uint32_t)strtoul(argv[4 + i], NULL, 10);

    cosim_execution *execution = cosim_execution_create(0, step_ns);
    if (!execution) return fail("cosim_execution_create");
    cosim_slave *slave = cosim_local_slave_create(argv[1], "fmu");
    if (!slave) return fail("cosim_local_slave_create");
    int index = cosim_execution_add_slave(execution, slave);
    if (index < 0) return fail("cosim_execution_add_slave");
    cosim_observer *observer = cosim_last_value_observer_create();
    if (!observer || cosim_execution_add_observer(execution, observer) != 0) return fail("observer");
    for (long k = 0; k < n_steps; k++) {
        if (cosim_execution_step(execution, 1) != 0) return fail("cosim_execution_step");
        if (cosim_observer_slave_get_real(observer, index, vr, nv, values) != 0) return fail("get_real");
        printf("getr 0");
        for (size_t i = 0; i < nv; i++) printf(" %.17g", values[i]);
        printf("\n");
    }
    fflush(stdout);
    /* Like many hosts, leave the execution to process exit: this also exercises the shim's exit path. */
    return 0;
}
