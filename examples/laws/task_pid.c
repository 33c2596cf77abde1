/* An example controller-law plugin for armada: a task-space PID on the neighbourhood error.
 *
 *   tau = -J(q)^T (kp eps + kd eps_dot + ki z) - joint_damping qd,    z' = eps,
 *
 * with eps the neighbourhood error of eq. (6) (armada computes it) and z clamped to
 * |z_a| <= integral_limit (anti-windup). Its parameters, shown in the report and export, are
 * the integral state z ("integral_x", "integral_y").
 *
 * Scenario:
 *   controller: {law: plugin, library: path/to/libtask_pid.so,
 *                config: {kp: 400, kd: 40, ki: 200, joint_damping: 2, integral_limit: 1}}
 *
 * Copy this folder to start your own law: keep the function table, change the arithmetic.
 * The rules of the ABI are in include/armada/law_plugin.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "armada/law_plugin.h"

#define MAX_JOINTS 16

typedef struct task_pid {
  double kp, kd, ki, joint_damping, integral_limit;
  unsigned dof;
  double z[2];        /* the integral of eps */
  double last_eps[2]; /* eps at the last compute: what advance integrates */
} task_pid;

static void say(char* error, size_t size, const char* text) {
  if (size > 0) snprintf(error, size, "%s", text);
}

/* config: "key: value" lines (the YAML text of the scenario's config mapping). */
static int parse_config(task_pid* law, const char* config, char* error, size_t error_size) {
  static const char* const keys[] = {"kp", "kd", "ki", "joint_damping", "integral_limit"};
  double* const slots[] = {&law->kp, &law->kd, &law->ki, &law->joint_damping, &law->integral_limit};
  const char* line = config;
  while (line && *line) {
    const char* end = strchr(line, '\n');
    size_t len = end ? (size_t)(end - line) : strlen(line);
    char buf[256], key[64];
    double value;
    char rest;
    if (len >= sizeof buf) {
      say(error, error_size, "config: a line is too long");
      return -1;
    }
    memcpy(buf, line, len);
    buf[len] = '\0';
    if (len > 0 && strcmp(buf, "{}") != 0) {
      size_t k;
      if (sscanf(buf, " %63[^: ] : %lf %c", key, &value, &rest) != 2) {
        snprintf(error, error_size, "config: '%s' is not 'key: number'", buf);
        return -1;
      }
      for (k = 0; k < sizeof keys / sizeof keys[0]; ++k)
        if (strcmp(key, keys[k]) == 0) break;
      if (k == sizeof keys / sizeof keys[0]) {
        snprintf(error, error_size, "config: unknown key '%s' (task-pid takes kp, kd, ki, joint_damping, integral_limit)", key);
        return -1;
      }
      if (!isfinite(value) || value < 0.0) {
        snprintf(error, error_size, "config: %s must be finite and >= 0, got %g", key, value);
        return -1;
      }
      *slots[k] = value;
    }
    line = end ? end + 1 : NULL;
  }
  return 0;
}

static void* create(const char* config, const armada_law_arm* arm, char* error, size_t error_size) {
  task_pid* law;
  if (arm->dof == 0 || arm->dof > MAX_JOINTS) {
    say(error, error_size, "task-pid handles arms of 1 to 16 joints");
    return NULL;
  }
  law = calloc(1, sizeof *law);
  if (!law) {
    say(error, error_size, "out of memory");
    return NULL;
  }
  law->kp = 400.0;
  law->kd = 40.0;
  law->ki = 200.0;
  law->joint_damping = 2.0;
  law->integral_limit = 1.0;
  law->dof = arm->dof;
  if (parse_config(law, config, error, error_size) != 0) {
    free(law);
    return NULL;
  }
  return law;
}

static int compute(void* p, const armada_law_input* in, double* tau, char* error, size_t error_size) {
  task_pid* law = p;
  double f[2];
  unsigned a, j;
  (void)error;
  (void)error_size;
  for (a = 0; a < 2; ++a) f[a] = -(law->kp * in->eps[a] + law->kd * in->eps_dot[a] + law->ki * law->z[a]);
  for (j = 0; j < law->dof; ++j) /* J is 2 x n, column-major: J(a, j) = jacobian[2 j + a] */
    tau[j] = in->jacobian[2 * j] * f[0] + in->jacobian[2 * j + 1] * f[1] - law->joint_damping * in->qd[j];
  law->last_eps[0] = in->eps[0]; /* what advance integrates (not the law's state: z is) */
  law->last_eps[1] = in->eps[1];
  return 0;
}

static int advance(void* p, double dt, char* error, size_t error_size) {
  task_pid* law = p;
  unsigned a;
  if (!(dt > 0.0)) {
    say(error, error_size, "advance: dt must be > 0");
    return -1;
  }
  for (a = 0; a < 2; ++a) {
    double z = law->z[a] + dt * law->last_eps[a];
    law->z[a] = z > law->integral_limit ? law->integral_limit : z < -law->integral_limit ? -law->integral_limit : z;
  }
  return 0;
}

static void reset(void* p) {
  task_pid* law = p;
  law->z[0] = law->z[1] = 0.0;
  law->last_eps[0] = law->last_eps[1] = 0.0;
}

static uint32_t num_parameters(const void* p) {
  (void)p;
  return 2;
}

static const char* parameter_name(const void* p, uint32_t k) {
  (void)p;
  return k == 0 ? "integral_x" : k == 1 ? "integral_y" : NULL;
}

static void parameters(const void* p, double* values) {
  const task_pid* law = p;
  values[0] = law->z[0];
  values[1] = law->z[1];
}

static void destroy(void* p) { free(p); }

static const armada_law_api api = {ARMADA_LAW_ABI_VERSION, "task-pid", create, compute, advance, reset,
                                   num_parameters, parameter_name, parameters, destroy};

__attribute__((visibility("default"))) const armada_law_api* armada_law_entry(void) { return &api; }
