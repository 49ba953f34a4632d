/*
 * The example of docs/c-api.md: a controller of your own in C. NMNPLV (preset "hahn-map")
 * follows a 10 mm step of the table height under a PD on the height error, the same command
 * to all six valves: u_i = kp (z_ref - z) + kd (zdot_ref - zdot) (V; z the table height).
 * Prints "height <height error at the end in m>".
 */
#include "servohex.h"
#include <stdio.h>

int main(void) {
    const char *signal = "kind = \"step\"\ndof = 2\nheight = 0.01\ntime = 0.1\nduration = 1.5";
    sx_simulation *sim = NULL;
    if (sx_simulation_new("hahn-map", "NMNPLV", "external", signal, 0.0, 0.0, &sim) != SX_OK) {
        fprintf(stderr, "%s\n", sx_last_error());
        return 1;
    }
    const double kp = 40.0, kd = 2.0; /* V/m, V s/m */
    int n = sx_simulation_n_legs(sim), status;
    double u[SX_MAX_LEGS], t, e = 0.0;
    sx_measurements y;
    sx_reference r;
    while ((status = sx_simulation_observe(sim, &y, &r, &t)) == SX_OK) {
        e = r.pose[2] - y.pose[2];
        double e_dot = r.velocity[2] - y.pose_rate[2];
        for (int i = 0; i < n; i++) u[i] = kp * e + kd * e_dot;
        if (sx_simulation_step(sim, u, (size_t)n) != SX_OK) break;
    }
    if (status != SX_ERR_ENDED) fprintf(stderr, "t = %g s: %s\n", t, sx_last_error());
    printf("height %.6g\n", e);
    sx_simulation_free(sim);
    return status == SX_ERR_ENDED ? 0 : 1;
}
