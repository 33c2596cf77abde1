/* armada controller-law plugins: the C ABI, version 1.
 *
 * A plugin is a shared library that exports one function, `armada_law_entry`, returning a
 * table of functions (armada_law_api). armada loads it with dlopen for every follower whose
 * scenario says
 *
 *     controller: {law: plugin, library: path/to/liblaw.so, config: {...}}
 *
 * (a relative path is resolved against the scenario file's folder), checks the table's
 * `abi_version` against ARMADA_LAW_ABI_VERSION, and creates one instance per follower from
 * the `config` mapping (as YAML text) and the arm's geometry. Per exchange step k armada
 * calls `compute` with the follower's inputs at t_k (its joint state, its end-effector
 * state and Jacobian, the neighbourhood error of eq. (6), the leader sample and b_i, its
 * neighbours' states), applies the torque over [t_k, t_k+1) and then calls `advance(dt)`,
 * in which the law integrates its own state. A restart of the follower calls `reset`.
 *
 * Rules:
 *  - Only C types cross this boundary; every pointer armada passes is valid for the call
 *    only. Strings the plugin returns (name, parameter names, errors) stay valid until
 *    `destroy` (or for the library's lifetime).
 *  - A function that fails returns nonzero and writes a NUL-terminated message of at most
 *    `error_size` bytes to `error`: armada ends the run with an error naming the library,
 *    the follower and the message. A torque that is not finite ends it likewise.
 *  - The same inputs must give the same outputs (no clocks, no unseeded randomness, no
 *    threads): armada's runs are byte-identical in one process and over DDS.
 *  - Functions are called from one thread per instance; instances of one library may live
 *    in one process (every follower of `armada simulate`): keep no mutable globals.
 *
 * examples/laws/ is a plugin to copy; docs/laws.md describes the law interface.
 */
#ifndef ARMADA_LAW_PLUGIN_H
#define ARMADA_LAW_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define ARMADA_LAW_ABI_VERSION 1u
/* The one symbol a plugin exports. */
#define ARMADA_LAW_ENTRY_SYMBOL "armada_law_entry"

/* The arm a law instance controls (planar, revolute joints; docs/paper-errata.md). */
typedef struct armada_law_arm {
  uint32_t follower;           /* i, 1-based */
  uint32_t dof;                /* n, the number of joints */
  const double* link_lengths;  /* n [m] */
  double gravity[2];           /* [m/s^2], in the plane */
  uint32_t num_params;         /* p, the length of the paper's Theta (12 for n = 3) */
  const double* theta_nominal; /* p: the follower's initial.theta_hat, a nominal model */
} armada_law_arm;

typedef struct armada_law_neighbour {
  double weight;  /* a_ij */
  double x[2];    /* its end-effector position [m] */
  double xdot[2]; /* and velocity [m/s] */
} armada_law_neighbour;

/* What the law gets at t_k. */
typedef struct armada_law_input {
  const double* q;        /* n joint angles [rad] */
  const double* qd;       /* n joint velocities [rad/s] */
  double x[2];            /* own end-effector position f(q) [m] */
  double xdot[2];         /* J(q) qd [m/s] */
  const double* jacobian; /* 2 x n, column-major: J(q) */
  double eps[2];          /* the neighbourhood error of eq. (6) */
  double eps_dot[2];      /* its rate */
  double leader_weight;   /* b_i (0: this follower does not see the leader) */
  double x_d[2];          /* the leader sample as the law uses it (own estimate with the */
  double xd_d[2];         /*   observer); meaningful where b_i > 0 or with the observer */
  double xdd_d[2];
  uint32_t num_neighbours;
  const armada_law_neighbour* neighbours;
} armada_law_input;

typedef struct armada_law_api {
  uint32_t abi_version; /* ARMADA_LAW_ABI_VERSION of the header it was built with */
  const char* name;     /* the law's name, e.g. "task-pid" */
  /* A new instance from `config` (YAML text of the scenario's `config` mapping; "" if none)
   * for `arm`; NULL with a message in `error` if the config does not fit. */
  void* (*create)(const char* config, const armada_law_arm* arm, char* error, size_t error_size);
  /* Writes n torques [N m] for [t_k, t_k+1) to `tau`. It may keep what `advance` needs
   * (e.g. this step's error), but the law's state changes in `advance` only. */
  int (*compute)(void* law, const armada_law_input* in, double* tau, char* error, size_t error_size);
  /* Integrates the instance's state over dt [s] from the last compute. */
  int (*advance)(void* law, double dt, char* error, size_t error_size);
  /* Back to the state `create` made (a restart). */
  void (*reset)(void* law);
  /* Its internal parameters, by name, for the report and export (0 for none). */
  uint32_t (*num_parameters)(const void* law);
  const char* (*parameter_name)(const void* law, uint32_t k);
  void (*parameters)(const void* law, double* values); /* num_parameters values */
  void (*destroy)(void* law);
} armada_law_api;

/* The plugin's entry point: its table, which lives as long as the library. */
typedef const armada_law_api* (*armada_law_entry_fn)(void);

#ifdef __cplusplus
}
#endif

#endif /* ARMADA_LAW_PLUGIN_H */
