/* Law plugins that are wrong in one way each (BAD_* below), for the loader's refusals
 * (tests/laws/test_plugin_law.cpp, e2e.laws.plugin_errors). A PD otherwise. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "armada/law_plugin.h"

typedef struct bad {
  unsigned dof;
  unsigned calls;
} bad;

static void* create(const char* config, const armada_law_arm* arm, char* error, size_t error_size) {
  bad* b;
  (void)config;
#ifdef BAD_REFUSE
  (void)arm;
  snprintf(error, error_size, "gain must be positive");
  return NULL;
#else
  (void)error;
  (void)error_size;
  b = calloc(1, sizeof *b);
  if (b) b->dof = arm->dof;
  return b;
#endif
}

static int compute(void* p, const armada_law_input* in, double* tau, char* error, size_t error_size) {
  bad* b = p;
  unsigned j;
  ++b->calls;
#ifdef BAD_COMPUTE_FAILS
  if (b->calls >= 100) {
    snprintf(error, error_size, "the sensor is on fire");
    return 1;
  }
#else
  (void)error;
  (void)error_size;
#endif
  for (j = 0; j < b->dof; ++j)
    tau[j] = -(20.0 * (in->jacobian[2 * j] * in->eps[0] + in->jacobian[2 * j + 1] * in->eps[1])) - 2.0 * in->qd[j];
#ifdef BAD_NAN
  if (b->calls >= 50) tau[b->dof - 1] = NAN;
#endif
  return 0;
}

static int advance(void* p, double dt, char* error, size_t error_size) {
  (void)p;
  (void)dt;
  (void)error;
  (void)error_size;
  return 0;
}
static void reset(void* p) { ((bad*)p)->calls = 0; }
static uint32_t num_parameters(const void* p) {
  (void)p;
  return 0;
}
static const char* parameter_name(const void* p, uint32_t k) {
  (void)p;
  (void)k;
  return NULL;
}
static void parameters(const void* p, double* v) {
  (void)p;
  (void)v;
}
static void destroy(void* p) { free(p); }

#ifdef BAD_ABI
#define ABI 99u
#else
#define ABI ARMADA_LAW_ABI_VERSION
#endif
#ifdef BAD_NULL_FN
#define COMPUTE NULL
#else
#define COMPUTE compute
#endif

static const armada_law_api api = {ABI, "bad-law", create, COMPUTE, advance, reset, num_parameters, parameter_name, parameters, destroy};

#ifdef BAD_NO_ENTRY
__attribute__((visibility("default"))) const armada_law_api* not_the_entry(void) { return &api; }
#else
__attribute__((visibility("default"))) const armada_law_api* armada_law_entry(void) { return &api; }
#endif
