/*
 * NMNPLV (preset "hahn-map") under the built-in PD for 1 s on a circle, through the C API:
 *   1. the simulation's own PD steps the run; the recorded table pose is printed;
 *   2. the same run with controller "external", driven by the commands run 1 recorded,
 *      must give the same poses bit for bit;
 * plus what the API promises on the way (the layout of the structs, the sample times, unused
 * leg entries 0, SX_ERR_ENDED after the end, reset).
 *
 * Output on stdout, one record per line:
 *   layout <sizeof sx_measurements> <offsetof pose> <offsetof pose_acceleration> <sizeof sx_reference> <offsetof jerk>
 *   version <text>
 *   n_legs <n>
 *   ended <status> <message>
 *   pose <k> <x> <y> <z> <phi> <theta> <psi>     (%.17g: reads back to the same double)
 *   external_same <1|0>
 * Exit status 0 when every check passed; otherwise the failed check on stderr.
 */
#include "servohex.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *SIGNAL = "kind = \"circle\"\nradius = 0.03\nturns = 1.0\nperiod = 1.0\nramp = 0.3\napproach = 0.2";

static void fail(const char *what, int status) {
    fprintf(stderr, "%s: status %d: %s\n", what, status, sx_last_error());
    exit(1);
}

static void check(int ok, const char *what) {
    if (!ok) {
        fprintf(stderr, "check failed: %s\n", what);
        exit(1);
    }
}

static sx_simulation *create(const char *controller) {
    sx_simulation *sim = NULL;
    int s = sx_simulation_new("hahn-map", "NMNPLV", controller, SIGNAL, 1.0, 0.0, &sim);
    if (s != SX_OK) fail("sx_simulation_new", s);
    return sim;
}

/* the recorded series `name` in a new buffer of rows x cols doubles */
static double *recorded(const sx_simulation *sim, const char *name, size_t *rows, size_t *cols) {
    int s = sx_simulation_recorded(sim, name, NULL, 0, rows, cols);
    if (s != SX_OK) fail("sx_simulation_recorded (size)", s);
    double *out = malloc(*rows * *cols * sizeof(double));
    check(out != NULL, "malloc");
    s = sx_simulation_recorded(sim, name, out, *rows * *cols, rows, cols);
    if (s != SX_OK) fail("sx_simulation_recorded", s);
    return out;
}

int main(void) {
    printf("layout %zu %zu %zu %zu %zu\n", sizeof(sx_measurements), offsetof(sx_measurements, pose), offsetof(sx_measurements, pose_acceleration),
           sizeof(sx_reference), offsetof(sx_reference, jerk));
    printf("version %s\n", sx_version());

    /* 1. the simulation's own PD */
    sx_simulation *pd = create("PD");
    int n = sx_simulation_n_legs(pd);
    check(n == 6, "NMNPLV has 6 legs");
    printf("n_legs %d\n", n);
    double ts = sx_simulation_sample_time(pd);
    check(ts == 1e-3, "hahn-map samples at 1 ms");
    long k = 0;
    while (sx_simulation_ended(pd) == 0) {
        sx_measurements y;
        sx_reference r;
        double t;
        int s = sx_simulation_observe(pd, &y, &r, &t);
        if (s != SX_OK) fail("sx_simulation_observe", s);
        check(fabs(t - k * ts) < 1e-9 && t == sx_simulation_time(pd), "samples at k T_s");
        check(y.z[6] == 0.0 && y.z[7] == 0.0 && y.p_i[7] == 0.0, "leg entries past n are 0");
        check(y.z[0] > 0.0 && r.pose[2] > 0.0, "a piston inside its stroke, the table above the base");
        s = sx_simulation_step(pd, NULL, 0);
        if (s != SX_OK) fail("sx_simulation_step", s);
        k++;
    }
    check(k == 1001, "1001 samples from 0 to 1 s");
    double u_end[6] = {0};
    int s = sx_simulation_step(pd, u_end, 6);
    check(s == SX_ERR_ENDED && strstr(sx_last_error(), "ended") != NULL, "a step after the end is SX_ERR_ENDED");
    printf("ended %d %s\n", s, sx_last_error());

    size_t rows, cols, u_rows, u_cols;
    double *pose = recorded(pd, "pose", &rows, &cols);
    double *u = recorded(pd, "u", &u_rows, &u_cols);
    check(rows == 1001 && cols == 6 && u_rows == 1001 && u_cols == (size_t)n, "1001 recorded samples of 6 pose entries and n commands");
    for (size_t i = 0; i < rows; i++) {
        printf("pose %zu", i);
        for (size_t j = 0; j < cols; j++) printf(" %.17g", pose[i * cols + j]);
        printf("\n");
    }

    /* reset: the same run again from the start */
    s = sx_simulation_reset(pd);
    if (s != SX_OK) fail("sx_simulation_reset", s);
    check(sx_simulation_time(pd) == 0.0 && sx_simulation_ended(pd) == 0, "reset goes back to t = 0");
    s = sx_simulation_advance(pd, 1001);
    if (s != SX_OK) fail("sx_simulation_advance", s);
    size_t again_rows, again_cols;
    double *again = recorded(pd, "pose", &again_rows, &again_cols);
    check(again_rows == rows && memcmp(again, pose, rows * cols * sizeof(double)) == 0, "the reset run repeats the first bit for bit");

    /* 2. "external", driven by run 1's commands */
    sx_simulation *ext = create("external");
    check(sx_simulation_step(ext, NULL, 0) == SX_ERR_ARGUMENT && strstr(sx_last_error(), "no controller") != NULL, "external needs commands");
    for (size_t i = 0; i < u_rows; i++) {
        s = sx_simulation_step(ext, u + i * u_cols, u_cols);
        if (s != SX_OK) fail("sx_simulation_step (external)", s);
    }
    check(sx_simulation_ended(ext) == 1, "the external run ended with the last command");
    size_t ext_rows, ext_cols;
    double *ext_pose = recorded(ext, "pose", &ext_rows, &ext_cols);
    int same = ext_rows == rows && ext_cols == cols && memcmp(ext_pose, pose, rows * cols * sizeof(double)) == 0;
    printf("external_same %d\n", same);

    free(pose);
    free(u);
    free(again);
    free(ext_pose);
    sx_simulation_free(pd);
    sx_simulation_free(ext);
    return same ? 0 : 1;
}
