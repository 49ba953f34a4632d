/*
 * servohex.h: the C interface of servohex (C99; usable from C++).
 *
 * A simulation is one run of a parallel robot (plant) under a controller following a signal,
 * stepped sample by sample: at the sample t_k = k T_s, sx_simulation_observe gives what the
 * sensors measure and the reference; sx_simulation_step applies a command (the simulation's
 * own controller, or yours) and integrates the plant to t_{k+1} with the command held. The
 * run ends after the sample at t_end. Everything is computed by the Rust core; this interface
 * only converts.
 *
 * Units: SI throughout (m, rad, s, Pa, N). Poses are (x, y, z, phi, theta, psi): the position
 * of the table's reference point in the base frame and Bryant angles (rotation x, then y',
 * then z''). Commands are per leg in the unit of the plant's valve: V for the pneumatic
 * plants (NMNPLV, RMNP, ...), A for the hydraulic servovalve, m for the hydraulic spool.
 *
 * Errors: every function that can fail returns an int: SX_OK (0) or a negative sx_status.
 * The message of the last failing call of the calling thread is sx_last_error(): it names
 * the quantity, the value and what was expected. Nothing aborts: bad pointers that are NULL,
 * text that is not UTF-8, wrong lengths, unknown names and values out of range are errors.
 *
 * Ownership: a simulation comes from sx_simulation_new and is released with
 * sx_simulation_free, once. Every buffer and struct passed in belongs to the caller and is
 * only read or written during the call. Strings returned (sx_last_error, sx_version) belong
 * to the library.
 *
 * Threads: a simulation may be used from any thread, but by one thread at a time (lock it
 * yourself if threads share it). Different simulations run in parallel on different threads.
 * sx_last_error is per thread.
 *
 * Controller plugins (end of this file): a controller of your own in a shared library that
 * sx_controller_plugin_load registers by name, for this process's runs.
 */
#ifndef SERVOHEX_H
#define SERVOHEX_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Most legs of a platform: the length of every per-leg array. */
#define SX_MAX_LEGS 8

/* What a call returns. */
typedef enum sx_status {
    SX_OK = 0,
    /* a NULL pointer, text that is not UTF-8, a wrong length, an unknown name (the message
       lists the known ones), a value out of range */
    SX_ERR_ARGUMENT = -1,
    /* the parameter set (preset name or TOML text) is malformed or a value is out of range */
    SX_ERR_CONFIG = -2,
    /* a pose is not admissible (stroke limits, singular angles) */
    SX_ERR_POSE = -3,
    /* forward kinematics did not converge */
    SX_ERR_FORWARD_KINEMATICS = -4,
    /* a linear system of the mechanics is singular */
    SX_ERR_MECHANICS = -5,
    /* the run stopped (non-finite state, piston or pressure out of range, controller
       failure): the message gives the time and the quantity; the run has ended */
    SX_ERR_SIMULATION = -6,
    /* a file cannot be read */
    SX_ERR_FILE = -7,
    /* the run has ended (its last sample is done, or it failed): sx_simulation_reset starts
       it again */
    SX_ERR_ENDED = -8,
    /* a defect inside servohex (please report the message): free the simulation */
    SX_ERR_INTERNAL = -9
} sx_status;

/*
 * What the sensors give at one sample (ideal sensors: the plant's values). For a plant of
 * n legs (sx_simulation_n_legs) entries 0..n-1 of each leg array are legs 1..n; entries n..7
 * are 0 and mean nothing. Pose arrays have 6 entries x, y, z, phi, theta, psi.
 */
typedef struct sx_measurements {
    double z[SX_MAX_LEGS];       /* actuator displacements from the lower end stop (m) */
    double z_dot[SX_MAX_LEGS];   /* their velocities (m/s) */
    double z_ddot[SX_MAX_LEGS];  /* their accelerations (m/s^2) */
    double p_i[SX_MAX_LEGS];     /* chamber I pressures, absolute (Pa) */
    double p_ii[SX_MAX_LEGS];    /* chamber II pressures, absolute (Pa) */
    double spool[SX_MAX_LEGS];   /* valve spool positions (m) */
    double pose[6];              /* table pose p0 (m, rad) */
    double velocity[6];          /* v0: translational velocity in the base frame (m/s), angular
                                    velocity in the table frame (rad/s) */
    double pose_rate[6];         /* time derivative of the pose (m/s, rad/s) */
    double velocity_rate[6];     /* time derivative of v0 (m/s^2, rad/s^2) */
    double pose_acceleration[6]; /* second time derivative of the pose (m/s^2, rad/s^2) */
} sx_measurements;

/* The reference at one sample: the pose to follow and its first three time derivatives. */
typedef struct sx_reference {
    double pose[6];         /* m, rad */
    double velocity[6];     /* m/s, rad/s */
    double acceleration[6]; /* m/s^2, rad/s^2 */
    double jerk[6];         /* m/s^3, rad/s^3 */
} sx_reference;

/* A simulation (opaque). */
typedef struct sx_simulation sx_simulation;

/*
 * Creates a simulation at its first sample, the plant at rest at the signal's start pose, and
 * writes it to *out (NULL on failure).
 *   config       a preset name (text without '=' or a line break: "hahn-map",
 *                "nanua-hydraulic") or a whole TOML parameter set
 *   plant        plant name ("NMNPLV", "RMNP", "NMHY", ...); NULL: the config's default
 *   controller   controller name ("PD", "FL-RMNP", ...); NULL: the config's default;
 *                "external": no controller, every sx_simulation_step needs your command
 *                (the plant is the one the default controller would drive)
 *   signal       TOML text: kind = "circle" | "ball" | "cylinder" | "cube_corners" |
 *                "sine_sweep" | "step" | "earthquake", then that kind's parameters (the
 *                fields of the core's CircleParams, ... listed in docs/c-api.md; absent ones
 *                take their defaults) and optionally home = [x, y, z, phi, theta, psi]
 *                (default: the config's geometry.home_pose);
 *                e.g. "kind = \"circle\"\nradius = 0.03\nturns = 1"
 *   t_end        end time (s); <= 0: the signal's duration
 *   sample_time  controller sample time T_s (s); <= 0: the config's
 * Returns SX_OK, or SX_ERR_ARGUMENT / SX_ERR_CONFIG / ... with the reason in sx_last_error.
 */
int sx_simulation_new(const char *config, const char *plant, const char *controller, const char *signal, double t_end, double sample_time,
                      sx_simulation **out);

/* Releases a simulation; NULL is ignored. */
void sx_simulation_free(sx_simulation *sim);

/*
 * The measurements *y, the reference *r and the time *t (s) of the next sample. Asking again
 * before stepping gives the same values (no new sensor noise). SX_ERR_ENDED after the end.
 */
int sx_simulation_observe(sx_simulation *sim, sx_measurements *y, sx_reference *r, double *t);

/*
 * One sample: u NULL runs the simulation's controller; otherwise u holds n_u = n legs
 * commands (V, A or m, see Units), held until the next sample. A non-finite command or a
 * wrong n_u is SX_ERR_ARGUMENT and the run stays at this sample. SX_ERR_SIMULATION when the
 * run fails at this sample; SX_ERR_ENDED for a step after the last sample (t_end).
 */
int sx_simulation_step(sx_simulation *sim, const double *u, size_t n_u);

/* n samples under the simulation's controller; more than remain is SX_ERR_ARGUMENT before any
   sample is run. */
int sx_simulation_advance(sx_simulation *sim, size_t n);

/* Back to the first sample: the plant at rest again, the controller reset, nothing recorded. */
int sx_simulation_reset(sx_simulation *sim);

/* Time of the next sample (s); NaN on error (NULL sim). */
double sx_simulation_time(const sx_simulation *sim);

/* The controller sample time T_s (s); NaN on error. */
double sx_simulation_sample_time(const sx_simulation *sim);

/* 1 when the run has ended (last sample done, or a failure), 0 while it runs; negative
   sx_status on error. */
int sx_simulation_ended(const sx_simulation *sim);

/* Number of legs n (1..SX_MAX_LEGS); negative sx_status on error. */
int sx_simulation_n_legs(const sx_simulation *sim);

/*
 * A recorded series as a row-major table of *rows samples x *cols entries, written to out
 * (cap doubles). Names and columns:
 *   "t"                                             1       sample times (s)
 *   "pose", "pose_ref", "velocity", "velocity_ref",
 *   "acceleration", "acceleration_ref", "jerk_ref"  6       table pose and its derivatives,
 *                                                           the "_ref" ones of the reference
 *   "u"                                             n legs  commands held from each sample
 *   "z", "p_i", "p_ii", "spool", "force"            n legs  m, Pa, Pa, m, N (leg force on
 *                                                           the table along the leg)
 *   "supply_flow"                                   n legs  kg/s (air) or m^3/s (oil); NaN
 *                                                           where the plant has no supply model
 * out NULL with cap 0 only sets *rows and *cols. cap < rows x cols is SX_ERR_ARGUMENT (rows
 * and cols still set). Copies the whole recording: call it after the run, not every sample.
 */
int sx_simulation_recorded(const sx_simulation *sim, const char *name, double *out, size_t cap, size_t *rows, size_t *cols);

/*
 * Controller plugins: a controller in a shared library, loaded by path and registered under its
 * name for every later sx_simulation_new of the process. Loading runs the library's code:
 * load only libraries you trust. A plugin stays loaded until the process ends.
 */
int sx_controller_plugin_load(const char *path);

/* The version of sx_controller_plugin described here. */
#define SX_PLUGIN_ABI_VERSION 1u

/* Bits of sx_controller_plugin.sensors: what the controller reads of sx_measurements. */
#define SX_SENSOR_Z (1u << 0)            /* z */
#define SX_SENSOR_Z_DOT (1u << 1)        /* z_dot */
#define SX_SENSOR_Z_DDOT (1u << 2)       /* z_ddot */
#define SX_SENSOR_PRESSURE (1u << 3)     /* p_i, p_ii */
#define SX_SENSOR_SPOOL (1u << 4)        /* spool */
#define SX_SENSOR_POSE (1u << 5)         /* pose (measured directly) */
#define SX_SENSOR_VELOCITY (1u << 6)     /* velocity, pose_rate */
#define SX_SENSOR_ACCELERATION (1u << 7) /* velocity_rate, pose_acceleration */

/* What sx_controller_plugin.command says the controller writes. */
typedef enum sx_command_kind {
    SX_COMMAND_VOLTAGE = 0,       /* valve voltage (V): pneumatic plants */
    SX_COMMAND_CURRENT = 1,       /* servovalve current (A): hydraulic plants, servovalve */
    SX_COMMAND_SPOOL_POSITION = 2 /* spool position (m): hydraulic plants, proportional valve */
} sx_command_kind;

/*
 * The table a plugin exports through
 *     const sx_controller_plugin *servohex_controller_plugin_v1(void);
 * (the table and its strings live as long as the library). The loader calls the functions
 * from any thread, one controller from one thread at a time. error / error_capacity: a buffer
 * for a NUL-terminated message on failure (write at most error_capacity bytes).
 */
typedef struct sx_controller_plugin {
    uint32_t abi_version; /* SX_PLUGIN_ABI_VERSION */
    const char *name;     /* the name runs use: 1 to 32 letters, digits, '-' and '_', new in the process */
    const char *model;    /* its law in words */
    uint32_t sensors;     /* SX_SENSOR_* bits: a plant that lacks one is an error before the run */
    int32_t command;      /* sx_command_kind: checked against the plant's */
    /* one controller for a parameter set (config_toml: the whole validated set as TOML) and
       n_legs legs; NULL on failure */
    void *(*create)(const char *config_toml, size_t n_legs, char *error, size_t error_capacity);
    /* one sample at time t (s): writes n_legs commands to u; 0 on success, nonzero on failure
       (the run stops with the message) */
    int (*step)(void *controller, double t, const sx_measurements *y, const sx_reference *r, double *u, size_t n_legs, char *error,
                size_t error_capacity);
    /* back to the state create gave it */
    void (*reset)(void *controller);
    /* a copy with the same state, or NULL; the member may be NULL (not copyable) */
    void *(*clone)(const void *controller);
    /* releases a controller of create or clone */
    void (*destroy)(void *controller);
} sx_controller_plugin;

/* The entry point a plugin defines (declared here so that its definition is checked). */
const sx_controller_plugin *servohex_controller_plugin_v1(void);

/* The message of the last failing call of this thread ("" before any). Valid until the next
   failing call on the same thread; successful calls leave it unchanged. */
const char *sx_last_error(void);

/* The servohex version, e.g. "0.1.0". */
const char *sx_version(void);

#ifdef __cplusplus
}
#endif

#endif /* SERVOHEX_H */
