/* Generated volumes (phantoms) for tests and the demo: 3D Shepp-Logan (Kak and Slaney),
 * Marschner-Lobb, analytic sphere and torus fields, and a seeded random field.
 *
 * Every generator samples a function of the grid position and converts it to the sample type
 * by one rule (store_value): integers are rounded half away from zero and clamped to the
 * type's range; float32 is the nearest float, clamped to +-FLT_MAX. Geometry is the default
 * of hoct_volume_create (unit spacing, zero origin, identity direction, unknown space). */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "hoct/volume.h"
#include "util/alloc.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- shared pieces ------------------------------------------------------------------- */

static int type_known(hoct_type t) { return hoct_type_size(t) != 0; }

static hoct_status check_dims(const char *what, const int64_t dims[3], hoct_error *err) {
  if (!dims) return hoct_fail(err, HOCT_ERR_ARG, "%s phantom: no dimensions given", what);
  for (int a = 0; a < 3; a++)
    if (dims[a] < 2)
      return hoct_fail(err, HOCT_ERR_ARG,
                       "%s phantom: dimensions %lld x %lld x %lld: every dimension must be at "
                       "least 2",
                       what, (long long)dims[0], (long long)dims[1], (long long)dims[2]);
  return HOCT_OK;
}

static hoct_status check_type(const char *what, hoct_type t, hoct_error *err) {
  if (!type_known(t))
    return hoct_fail(err, HOCT_ERR_ARG, "%s phantom: unknown sample type %d", what, (int)t);
  return HOCT_OK;
}

/* Converts v to the volume's type at index idx (rounding and clamping as described above). */
static void store_value(hoct_volume *vol, int64_t idx, double v) {
  if (vol->type == HOCT_FLOAT32) {
    if (v > FLT_MAX) v = FLT_MAX;
    if (v < -FLT_MAX) v = -FLT_MAX;
    ((float *)vol->data)[idx] = (float)v;
    return;
  }
  double lo = hoct_type_min(vol->type), hi = hoct_type_max(vol->type);
  double r = v < 0 ? -floor(-v + 0.5) : floor(v + 0.5);
  if (r < lo) r = lo;
  if (r > hi) r = hi;
  switch (vol->type) {
  case HOCT_UINT8: ((uint8_t *)vol->data)[idx] = (uint8_t)r; break;
  case HOCT_INT8: ((int8_t *)vol->data)[idx] = (int8_t)r; break;
  case HOCT_UINT16: ((uint16_t *)vol->data)[idx] = (uint16_t)r; break;
  case HOCT_INT16: ((int16_t *)vol->data)[idx] = (int16_t)r; break;
  case HOCT_INT32: ((int32_t *)vol->data)[idx] = (int32_t)r; break;
  default: break;
  }
}

/* Grid coordinate in [-1, 1] of index i along an axis of n samples. */
static double unit_coord(int64_t i, int64_t n) { return -1.0 + 2.0 * (double)i / (double)(n - 1); }

/* ---- 3D Shepp-Logan ------------------------------------------------------------------ */

/* Kak and Slaney, Principles of Computerized Tomographic Imaging (1988), table 3.2 with the
 * published errata: semi-axes (a, b, c), centre, rotation phi (degrees) about the z axis of the
 * a axis from x toward y, and the additive density, here times 1000 (CT-like numbers; integers,
 * so that sums are exact: air 0, brain 2000 - 980 = 1020, skull 2000). A point is inside when
 * (u/a)^2 + (v/b)^2 + (w/c)^2 <= 1 in the ellipsoid's rotated frame. */
static const struct {
  double a, b, c, x, y, z, phi, rho;
} shepp_logan_ellipsoids[10] = {
    {0.6900, 0.920, 0.900, 0.00, 0.000, 0.000, 0, 2000},   /* skull */
    {0.6624, 0.874, 0.880, 0.00, 0.000, 0.000, 0, -980},   /* brain */
    {0.4100, 0.160, 0.210, -0.22, 0.000, -0.250, 108, -20},
    {0.3100, 0.110, 0.220, 0.22, 0.000, -0.250, 72, -20},
    {0.2100, 0.250, 0.500, 0.00, 0.350, -0.250, 0, 20},
    {0.0460, 0.046, 0.046, 0.00, 0.100, -0.250, 0, 20},
    {0.0460, 0.023, 0.020, -0.08, -0.650, -0.250, 0, 10},
    {0.0460, 0.023, 0.020, 0.06, -0.650, -0.250, 90, 10},
    {0.0560, 0.040, 0.100, 0.06, -0.105, 0.625, 90, 20},
    {0.0560, 0.056, 0.100, 0.00, 0.100, 0.625, 0, -20},
};

hoct_status hoct_phantom_shepp_logan(const int64_t dims[3], hoct_type type, hoct_volume **out,
                                     hoct_error *err) {
  *out = NULL;
  hoct_status st = check_dims("Shepp-Logan", dims, err);
  if (st) return st;
  if (type != HOCT_UINT16 && type != HOCT_INT16 && type != HOCT_FLOAT32)
    return hoct_fail(err, HOCT_ERR_ARG,
                     "Shepp-Logan phantom: type %s not supported (uint16, int16 or float32)",
                     hoct_type_name(type));
  hoct_volume *vol;
  if ((st = hoct_volume_create(dims, type, &vol, err))) return st;
  double cs[10], sn[10];
  for (int e = 0; e < 10; e++) {
    double p = shepp_logan_ellipsoids[e].phi * M_PI / 180.0;
    cs[e] = cos(p);
    sn[e] = sin(p);
  }
  /* int16 shifts air to -1000 (Hounsfield-like) */
  double offset = type == HOCT_INT16 ? -1000.0 : 0.0;
  int64_t nx = dims[0], ny = dims[1], nz = dims[2];
  for (int64_t k = 0; k < nz; k++) {
    double z = unit_coord(k, nz);
    for (int64_t j = 0; j < ny; j++) {
      double y = unit_coord(j, ny);
      for (int64_t i = 0; i < nx; i++) {
        double x = unit_coord(i, nx), rho = 0;
        for (int e = 0; e < 10; e++) {
          double dx = x - shepp_logan_ellipsoids[e].x, dy = y - shepp_logan_ellipsoids[e].y;
          double dz = z - shepp_logan_ellipsoids[e].z;
          double u = (dx * cs[e] + dy * sn[e]) / shepp_logan_ellipsoids[e].a;
          double v = (-dx * sn[e] + dy * cs[e]) / shepp_logan_ellipsoids[e].b;
          double w = dz / shepp_logan_ellipsoids[e].c;
          if (u * u + v * v + w * w <= 1.0) rho += shepp_logan_ellipsoids[e].rho;
        }
        store_value(vol, i + nx * (j + ny * k), rho + offset);
      }
    }
  }
  *out = vol;
  return HOCT_OK;
}

/* ---- Marschner-Lobb ------------------------------------------------------------------ */

/* Marschner and Lobb, "An evaluation of reconstruction filters for volume rendering" (1994):
 * rho(x,y,z) = (1 - sin(pi z / 2) + alpha (1 + rho_r(sqrt(x^2 + y^2)))) / (2 (1 + alpha)),
 * rho_r(r) = cos(2 pi f_M cos(pi r / 2)), with f_M = 6 and alpha = 0.25; values in [0, 1]. */
static double marschner_lobb(double x, double y, double z) {
  const double fm = 6.0, alpha = 0.25;
  double r = sqrt(x * x + y * y);
  double rr = cos(2.0 * M_PI * fm * cos(M_PI * r / 2.0));
  return (1.0 - sin(M_PI * z / 2.0) + alpha * (1.0 + rr)) / (2.0 * (1.0 + alpha));
}

hoct_status hoct_phantom_marschner_lobb(const int64_t dims[3], hoct_type type,
                                        hoct_volume **out, hoct_error *err) {
  *out = NULL;
  hoct_status st = check_dims("Marschner-Lobb", dims, err);
  if (st || (st = check_type("Marschner-Lobb", type, err))) return st;
  hoct_volume *vol;
  if ((st = hoct_volume_create(dims, type, &vol, err))) return st;
  double scale = type == HOCT_FLOAT32 ? 1.0 : 255.0;
  int64_t nx = dims[0], ny = dims[1], nz = dims[2];
  for (int64_t k = 0; k < nz; k++)
    for (int64_t j = 0; j < ny; j++)
      for (int64_t i = 0; i < nx; i++)
        store_value(vol, i + nx * (j + ny * k),
                    scale * marschner_lobb(unit_coord(i, nx), unit_coord(j, ny),
                                           unit_coord(k, nz)));
  *out = vol;
  return HOCT_OK;
}

/* ---- sphere and torus ---------------------------------------------------------------- */

/* Stores 1000 - 10 d for a signed distance d (positive outside), keeping the iso-1000 set
 * exact after conversion: a sample is >= 1000 exactly when d <= 0. Rounding would otherwise
 * move points with 0 < d <= 0.05 inside. */
static void store_distance(hoct_volume *vol, int64_t idx, double d) {
  double v = 1000.0 - 10.0 * d;
  store_value(vol, idx, v);
  if (d > 0) {
    if (vol->type == HOCT_FLOAT32) {
      float *p = (float *)vol->data + idx;
      if (*p >= 1000.0f) *p = nextafterf(1000.0f, 0.0f);
    } else if (hoct_volume_get(vol, idx, 0, 0) >= 1000.0 &&
               hoct_type_max(vol->type) >= 1000.0) {
      store_value(vol, idx, 999.0);
    }
  }
}

static void grid_centre(const int64_t dims[3], double c[3]) {
  for (int a = 0; a < 3; a++) c[a] = 0.5 * (double)(dims[a] - 1);
}

hoct_status hoct_phantom_sphere(const int64_t dims[3], hoct_type type, double r,
                                hoct_volume **out, hoct_error *err) {
  *out = NULL;
  hoct_status st = check_dims("sphere", dims, err);
  if (st || (st = check_type("sphere", type, err))) return st;
  if (!isfinite(r) || r < 0)
    return hoct_fail(err, HOCT_ERR_ARG, "sphere phantom: radius %g must be finite and >= 0", r);
  hoct_volume *vol;
  if ((st = hoct_volume_create(dims, type, &vol, err))) return st;
  double c[3];
  grid_centre(dims, c);
  int64_t nx = dims[0], ny = dims[1], nz = dims[2];
  for (int64_t k = 0; k < nz; k++)
    for (int64_t j = 0; j < ny; j++)
      for (int64_t i = 0; i < nx; i++) {
        double dx = (double)i - c[0], dy = (double)j - c[1], dz = (double)k - c[2];
        store_distance(vol, i + nx * (j + ny * k), sqrt(dx * dx + dy * dy + dz * dz) - r);
      }
  *out = vol;
  return HOCT_OK;
}

hoct_status hoct_phantom_torus(const int64_t dims[3], hoct_type type, double R, double r,
                               hoct_volume **out, hoct_error *err) {
  *out = NULL;
  hoct_status st = check_dims("torus", dims, err);
  if (st || (st = check_type("torus", type, err))) return st;
  if (!isfinite(R) || !isfinite(r) || R < 0 || r < 0)
    return hoct_fail(err, HOCT_ERR_ARG,
                     "torus phantom: radii R = %g, r = %g must be finite and >= 0", R, r);
  hoct_volume *vol;
  if ((st = hoct_volume_create(dims, type, &vol, err))) return st;
  double c[3];
  grid_centre(dims, c);
  int64_t nx = dims[0], ny = dims[1], nz = dims[2];
  for (int64_t k = 0; k < nz; k++)
    for (int64_t j = 0; j < ny; j++)
      for (int64_t i = 0; i < nx; i++) {
        double dx = (double)i - c[0], dy = (double)j - c[1], dz = (double)k - c[2];
        double ring = sqrt(dx * dx + dy * dy) - R;
        store_distance(vol, i + nx * (j + ny * k), sqrt(ring * ring + dz * dz) - r);
      }
  *out = vol;
  return HOCT_OK;
}

/* ---- seeded random field ------------------------------------------------------------- */

/* splitmix64 expands the seed into the state of xoshiro256** (Blackman and Vigna); both are
 * written out here so that the sequence is the same on every platform and libc. */
static uint64_t splitmix64(uint64_t *s) {
  uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

static uint64_t rotl64(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

typedef struct { uint64_t s[4]; } rng_state;

static uint64_t rng_next(rng_state *g) {
  uint64_t *s = g->s;
  uint64_t result = rotl64(s[1] * 5, 7) * 9;
  uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl64(s[3], 45);
  return result;
}

/* Uniform in [0, 1] with 53 random bits (both ends reachable so that [lo, hi] is closed). */
static double rng_unit(rng_state *g) {
  return (double)(rng_next(g) >> 11) / 9007199254740991.0; /* 2^53 - 1 */
}

/* One pass of the 3-tap box filter along axis a, edges clamped (replicated). */
static void box_pass(double *dst, const double *src, const int64_t n[3], int a) {
  int64_t stride = a == 0 ? 1 : a == 1 ? n[0] : n[0] * n[1];
  for (int64_t k = 0; k < n[2]; k++)
    for (int64_t j = 0; j < n[1]; j++)
      for (int64_t i = 0; i < n[0]; i++) {
        int64_t idx = i + n[0] * (j + n[1] * k);
        int64_t pos = a == 0 ? i : a == 1 ? j : k;
        double m = src[idx];
        double l = pos > 0 ? src[idx - stride] : m;
        double r = pos < n[a] - 1 ? src[idx + stride] : m;
        dst[idx] = (l + m + r) / 3.0;
      }
}

hoct_status hoct_phantom_random(const int64_t dims[3], hoct_type type, uint64_t seed,
                                double lo, double hi, int smooth, hoct_volume **out,
                                hoct_error *err) {
  *out = NULL;
  hoct_status st = check_dims("random", dims, err);
  if (st || (st = check_type("random", type, err))) return st;
  if (!isfinite(lo) || !isfinite(hi))
    return hoct_fail(err, HOCT_ERR_ARG, "random phantom: range [%g, %g] must be finite", lo, hi);
  if (lo > hi)
    return hoct_fail(err, HOCT_ERR_ARG, "random phantom: lo %g is above hi %g", lo, hi);
  if (smooth < 0)
    return hoct_fail(err, HOCT_ERR_ARG, "random phantom: smooth %d must be >= 0", smooth);
  hoct_volume *vol;
  if ((st = hoct_volume_create(dims, type, &vol, err))) return st;
  int64_t n = hoct_volume_count(vol);
  double *a = util_malloc((size_t)n * sizeof *a);
  double *b = smooth > 0 ? util_malloc((size_t)n * sizeof *b) : NULL;
  if (!a || (smooth > 0 && !b)) {
    free(a);
    free(b);
    hoct_volume_free(vol);
    return hoct_fail(err, HOCT_ERR_NOMEM, "random phantom: out of memory for %lld samples",
                     (long long)n);
  }
  rng_state g;
  uint64_t sm = seed;
  for (int q = 0; q < 4; q++) g.s[q] = splitmix64(&sm);
  for (int64_t idx = 0; idx < n; idx++) a[idx] = lo + (hi - lo) * rng_unit(&g);
  for (int p = 0; p < smooth; p++) {
    box_pass(b, a, dims, 0);
    box_pass(a, b, dims, 1);
    box_pass(b, a, dims, 2);
    double *t = a;
    a = b;
    b = t;
  }
  for (int64_t idx = 0; idx < n; idx++) {
    double v = a[idx];
    if (v < lo) v = lo; /* guard against rounding outside the range */
    if (v > hi) v = hi;
    store_value(vol, idx, v);
  }
  free(a);
  free(b);
  *out = vol;
  return HOCT_OK;
}
