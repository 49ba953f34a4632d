/*
 * A controller plugin in C: HOLD-C keeps every leg where it was at its first sample (after
 * create or reset), whatever the reference: u_i = kp (z0_i - z_i) - kd zdot_i (V), with the
 * gains of the hahn-map PD (kp = 10 V/m, kd = 3 V s/m). It fails, as a test of the error path,
 * when a leg has moved more than 50 mm from where it was held.
 *
 * Build: cc -shared -fPIC -I crates/servohex-c/include hold_plugin.c -o libhold_plugin.so
 * (-DHOLD_ABI_VERSION=N builds a table of another ABI version, for the loader's check).
 */
#include "servohex.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef HOLD_ABI_VERSION
#define HOLD_ABI_VERSION SX_PLUGIN_ABI_VERSION
#endif

typedef struct hold {
    size_t n_legs;
    int held; /* 0 until the first sample sets z0 */
    double z0[SX_MAX_LEGS];
} hold;

static void *hold_create(const char *config_toml, size_t n_legs, char *error, size_t error_capacity) {
    if (config_toml == NULL || strstr(config_toml, "[geometry]") == NULL) {
        snprintf(error, error_capacity, "config_toml is not a servohex parameter set");
        return NULL;
    }
    if (n_legs > SX_MAX_LEGS) {
        snprintf(error, error_capacity, "n_legs = %zu: expected at most %d", n_legs, SX_MAX_LEGS);
        return NULL;
    }
    hold *h = calloc(1, sizeof(hold));
    if (h == NULL) {
        snprintf(error, error_capacity, "out of memory");
        return NULL;
    }
    h->n_legs = n_legs;
    return h;
}

static int hold_step(void *controller, double t, const sx_measurements *y, const sx_reference *r, double *u, size_t n_legs, char *error,
                     size_t error_capacity) {
    hold *h = controller;
    (void)r;
    if (!h->held) {
        memcpy(h->z0, y->z, sizeof(h->z0));
        h->held = 1;
    }
    for (size_t i = 0; i < n_legs; i++) {
        if (fabs(y->z[i] - h->z0[i]) > 0.05) {
            snprintf(error, error_capacity, "leg %zu moved %g m from where it was held at t = %g s", i, y->z[i] - h->z0[i], t);
            return 1;
        }
        u[i] = 10.0 * (h->z0[i] - y->z[i]) - 3.0 * y->z_dot[i];
    }
    return 0;
}

static void hold_reset(void *controller) {
    ((hold *)controller)->held = 0;
}

static void *hold_clone(const void *controller) {
    hold *copy = malloc(sizeof(hold));
    if (copy != NULL) memcpy(copy, controller, sizeof(hold));
    return copy;
}

static void hold_destroy(void *controller) {
    free(controller);
}

static const sx_controller_plugin HOLD = {
    HOLD_ABI_VERSION,
    "HOLD-C",
    "holds every leg at its displacement of the first sample: PD on z0 - z",
    SX_SENSOR_Z | SX_SENSOR_Z_DOT,
    SX_COMMAND_VOLTAGE,
    hold_create,
    hold_step,
    hold_reset,
    hold_clone,
    hold_destroy,
};

const sx_controller_plugin *servohex_controller_plugin_v1(void) {
    return &HOLD;
}
