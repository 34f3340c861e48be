/* The in-memory volume: allocation, sample access, geometry. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "hoct/volume.h"
#include "util/alloc.h"
#include "util/util.h"

hoct_status hoct_volume_create(const int64_t dims[3], hoct_type type, hoct_volume **out,
                               hoct_error *err) {
  *out = NULL;
  size_t ts = hoct_type_size(type);
  if (!ts) return hoct_fail(err, HOCT_ERR_ARG, "unknown sample type %d", (int)type);
  for (int a = 0; a < 3; a++)
    if (dims[a] < 2)
      return hoct_fail(err, HOCT_ERR_ARG,
                       "dimensions %lld x %lld x %lld: every dimension must be at least 2",
                       (long long)dims[0], (long long)dims[1], (long long)dims[2]);
  int64_t n, bytes;
  if (!util_mul_ok(dims[0], dims[1], HOCT_MAX_SAMPLES, &n) ||
      !util_mul_ok(n, dims[2], HOCT_MAX_SAMPLES, &n) ||
      !util_mul_ok(n, (int64_t)ts, INT64_MAX, &bytes) || (uint64_t)bytes > SIZE_MAX)
    return hoct_fail(err, HOCT_ERR_ARG, "dimensions %lld x %lld x %lld: too many samples",
                     (long long)dims[0], (long long)dims[1], (long long)dims[2]);
  hoct_volume *v = util_calloc(1, sizeof *v);
  if (!v) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  v->data = util_big_calloc((size_t)n, ts); /* huge pages: decoding writes every sample */
  if (!v->data) {
    free(v);
    return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory for %lld samples", (long long)n);
  }
  memcpy(v->dims, dims, sizeof v->dims);
  v->type = type;
  for (int a = 0; a < 3; a++) {
    v->spacing[a] = 1;
    v->direction[a][a] = 1;
  }
  v->space = HOCT_SPACE_UNKNOWN;
  *out = v;
  return HOCT_OK;
}

void hoct_volume_free(hoct_volume *v) {
  if (!v) return;
  free(v->data);
  free(v);
}

int64_t hoct_volume_count(const hoct_volume *v) { return v->dims[0] * v->dims[1] * v->dims[2]; }

double hoct_volume_get(const hoct_volume *v, int64_t i, int64_t j, int64_t k) {
  int64_t idx = i + v->dims[0] * (j + v->dims[1] * k);
  switch (v->type) {
  case HOCT_UINT8: return ((const uint8_t *)v->data)[idx];
  case HOCT_INT8: return ((const int8_t *)v->data)[idx];
  case HOCT_UINT16: return ((const uint16_t *)v->data)[idx];
  case HOCT_INT16: return ((const int16_t *)v->data)[idx];
  case HOCT_INT32: return ((const int32_t *)v->data)[idx];
  case HOCT_FLOAT32: return ((const float *)v->data)[idx];
  }
  return 0;
}

/* range_T of each type (util/range_tmpl.h) */
#define UTIL_CAT_(a, b) a##_##b
#define UTIL_CAT(a, b) UTIL_CAT_(a, b)
#define NAME(f) UTIL_CAT(f, T)
#define T uint8_t
#include "util/range_tmpl.h"
#define T int8_t
#include "util/range_tmpl.h"
#define T uint16_t
#include "util/range_tmpl.h"
#define T int16_t
#include "util/range_tmpl.h"
#define T int32_t
#include "util/range_tmpl.h"
#define T float
#include "util/range_tmpl.h"
#undef NAME

void hoct_volume_range(const hoct_volume *v, double *min, double *max) {
  int64_t n = hoct_volume_count(v);
  switch (v->type) {
  case HOCT_UINT8: range_uint8_t((const uint8_t *)v->data, n, min, max); break;
  case HOCT_INT8: range_int8_t((const int8_t *)v->data, n, min, max); break;
  case HOCT_UINT16: range_uint16_t((const uint16_t *)v->data, n, min, max); break;
  case HOCT_INT16: range_int16_t((const int16_t *)v->data, n, min, max); break;
  case HOCT_INT32: range_int32_t((const int32_t *)v->data, n, min, max); break;
  case HOCT_FLOAT32: range_float((const float *)v->data, n, min, max); break;
  default: *min = *max = 0;
  }
}

void hoct_volume_world(const hoct_volume *v, const double idx[3], double w[3]) {
  for (int r = 0; r < 3; r++) {
    w[r] = v->origin[r];
    for (int c = 0; c < 3; c++) w[r] += v->direction[r][c] * idx[c] * v->spacing[c];
  }
}

void hoct_volume_copy_geometry(hoct_volume *dst, const hoct_volume *src) {
  memcpy(dst->spacing, src->spacing, sizeof dst->spacing);
  memcpy(dst->origin, src->origin, sizeof dst->origin);
  memcpy(dst->direction, src->direction, sizeof dst->direction);
  dst->space = src->space;
}

const char *hoct_space_name(hoct_space s) {
  switch (s) {
  case HOCT_SPACE_LPS: return "LPS";
  case HOCT_SPACE_RAS: return "RAS";
  case HOCT_SPACE_UNKNOWN: break;
  }
  return "unknown";
}
