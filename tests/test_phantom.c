/* The phantoms: analytic surfaces where they should be, known values of Shepp-Logan, the
 * Marschner-Lobb formula, reproducible random fields, bad arguments refused. */
#include <math.h>
#include <string.h>
#include "testutil.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static int64_t idx_of(int64_t n, double x) { return (int64_t)floor((x + 1) * (double)(n - 1) / 2 + 0.5); }

/* Value at the grid point nearest to (x, y, z) in [-1, 1]^3. */
static double at_unit(const hoct_volume *v, double x, double y, double z) {
  return hoct_volume_get(v, idx_of(v->dims[0], x), idx_of(v->dims[1], y), idx_of(v->dims[2], z));
}

static void test_shepp_logan(void) {
  hoct_error err;
  hoct_volume *v;
  int64_t dims[3] = {81, 81, 81};
  static const struct { double x, y, z, value; const char *what; } pts[] = {
      {0, 0, 0, 1020, "brain at the centre"},
      {0, 0.9, 0, 2000, "skull"},
      {1, 1, 1, 0, "air in the corner"},
      {-1, 0, 0, 0, "air beside the head"},
      {0, 0.35, -0.25, 1040, "centre of ellipsoid 5"},
      {0.22, 0, -0.25, 1000, "centre of ellipsoid 4"},
      {-0.22, 0, -0.25, 1000, "centre of ellipsoid 3"},
      {0, 0.1, 0.625, 1000, "centre of ellipsoid 10"},
      {0.06, -0.105, 0.625, 1040, "centre of ellipsoid 9"},
  };
  hoct_type types[3] = {HOCT_UINT16, HOCT_INT16, HOCT_FLOAT32};
  for (int t = 0; t < 3; t++) {
    REQUIRE_OK(hoct_phantom_shepp_logan(dims, types[t], &v, &err), err);
    CHECK(v->type == types[t]);
    CHECK(v->dims[0] == 81 && v->dims[1] == 81 && v->dims[2] == 81);
    double off = types[t] == HOCT_INT16 ? -1000 : 0;
    for (size_t p = 0; p < sizeof pts / sizeof pts[0]; p++) {
      double got = at_unit(v, pts[p].x, pts[p].y, pts[p].z);
      CHECKF(got == pts[p].value + off, "%s %s: got %.9g, want %g",
             hoct_type_name(types[t]), pts[p].what, got, pts[p].value + off);
    }
    double lo, hi;
    hoct_volume_range(v, &lo, &hi);
    CHECKF(lo == 0 + off && hi == 2000 + off, "range %g .. %g", lo, hi);
    /* every sample is one of the sums of the ellipsoids' integer densities */
    int64_t n = hoct_volume_count(v), odd = 0;
    for (int64_t i = 0; i < n; i++) {
      double x = hoct_volume_get(v, i, 0, 0);
      if (x != floor(x) || fmod(x - off, 10) != 0) odd++;
    }
    CHECKF(odd == 0, "%s: %lld samples are not multiples of 10", hoct_type_name(types[t]),
           (long long)odd);
    hoct_volume_free(v);
  }
  /* symmetric about x = 0 except for ellipsoids 3/4, 7/8 and 9: check a slice that avoids
   * them (z = 0 holds only the skull and the brain) */
  REQUIRE_OK(hoct_phantom_shepp_logan(dims, HOCT_UINT16, &v, &err), err);
  int64_t k = idx_of(81, 0);
  int asym = 0;
  for (int64_t j = 0; j < 81; j++)
    for (int64_t i = 0; i < 81; i++)
      if (hoct_volume_get(v, i, j, k) != hoct_volume_get(v, 80 - i, j, k)) asym++;
  CHECKF(asym == 0, "%d asymmetric samples in the z = 0 slice", asym);
  hoct_volume_free(v);

  CHECK(hoct_phantom_shepp_logan(dims, HOCT_UINT8, &v, &err) == HOCT_ERR_ARG && v == NULL);
  CHECK(strstr(err.msg, "uint8") != NULL);
}

static double ml_formula(double x, double y, double z) {
  double r = sqrt(x * x + y * y);
  double rr = cos(2 * M_PI * 6 * cos(M_PI * r / 2));
  return (1 - sin(M_PI * z / 2) + 0.25 * (1 + rr)) / (2 * 1.25);
}

static void test_marschner_lobb(void) {
  hoct_error err;
  hoct_volume *f, *u;
  int64_t dims[3] = {41, 41, 41};
  REQUIRE_OK(hoct_phantom_marschner_lobb(dims, HOCT_FLOAT32, &f, &err), err);
  REQUIRE_OK(hoct_phantom_marschner_lobb(dims, HOCT_UINT8, &u, &err), err);
  int bad_f = 0, bad_u = 0;
  for (int64_t k = 0; k < 41; k += 3)
    for (int64_t j = 0; j < 41; j += 5)
      for (int64_t i = 0; i < 41; i += 7) {
        double x = -1 + i / 20.0, y = -1 + j / 20.0, z = -1 + k / 20.0, want = ml_formula(x, y, z);
        if (fabs(hoct_volume_get(f, i, j, k) - want) > 1e-6) bad_f++;
        if (fabs(hoct_volume_get(u, i, j, k) - 255 * want) > 0.5 + 1e-9) bad_u++;
      }
  CHECKF(bad_f == 0, "%d float32 samples differ from the formula", bad_f);
  CHECKF(bad_u == 0, "%d uint8 samples differ from 255 * formula", bad_u);
  double lo, hi;
  hoct_volume_range(f, &lo, &hi);
  CHECKF(lo >= 0 && hi <= 1 && lo < 0.05 && hi > 0.95, "float range %g .. %g", lo, hi);
  hoct_volume_range(u, &lo, &hi);
  CHECKF(lo >= 0 && hi <= 255 && lo < 13 && hi > 242, "uint8 range %g .. %g", lo, hi);
  /* the top corner z = 1 at r = 0: (1 - 1 + 0.25 (1 + cos(12 pi))) / 2.5 = 0.2 */
  CHECK(fabs(hoct_volume_get(f, 20, 20, 40) - 0.2) < 1e-6);
  hoct_volume_free(f);
  hoct_volume_free(u);
}

/* Every edge between neighbouring samples: the sign of (v >= 1000) changes exactly where the
 * exact signed distance changes sign (inside meaning d <= 0), and every sample next to a
 * change lies within one cell of the surface. */
static void check_iso_edges(const hoct_volume *v, double (*dist)(double, double, double,
                                                                  const double *),
                            const double *par, const char *what) {
  int64_t n[3] = {v->dims[0], v->dims[1], v->dims[2]};
  double c[3] = {(n[0] - 1) / 2.0, (n[1] - 1) / 2.0, (n[2] - 1) / 2.0};
  int64_t wrong = 0, far = 0, crossings = 0;
  for (int64_t k = 0; k < n[2]; k++)
    for (int64_t j = 0; j < n[1]; j++)
      for (int64_t i = 0; i < n[0]; i++) {
        double d0 = dist(i - c[0], j - c[1], k - c[2], par);
        int in0 = hoct_volume_get(v, i, j, k) >= 1000;
        if (in0 != (d0 <= 0)) wrong++;
        for (int a = 0; a < 3; a++) {
          int64_t p[3] = {i, j, k};
          p[a]++;
          if (p[a] >= n[a]) continue;
          double d1 = dist(p[0] - c[0], p[1] - c[1], p[2] - c[2], par);
          int in1 = hoct_volume_get(v, p[0], p[1], p[2]) >= 1000;
          if (in0 != in1) {
            crossings++;
            if (!((d0 <= 0) != (d1 <= 0))) wrong++;
            if (fabs(d0) > 1 || fabs(d1) > 1) far++;
          } else if ((d0 <= 0) != (d1 <= 0)) {
            wrong++;
          }
        }
      }
  CHECKF(wrong == 0, "%s (%s): %lld samples or edges disagree with the analytic surface", what,
         hoct_type_name(v->type), (long long)wrong);
  CHECKF(far == 0, "%s (%s): %lld crossing edges farther than one cell", what,
         hoct_type_name(v->type), (long long)far);
  CHECKF(crossings > 100, "%s: only %lld crossings", what, (long long)crossings);
}

static double sphere_dist(double x, double y, double z, const double *p) {
  return sqrt(x * x + y * y + z * z) - p[0];
}
static double torus_dist(double x, double y, double z, const double *p) {
  double ring = sqrt(x * x + y * y) - p[0];
  return sqrt(ring * ring + z * z) - p[1];
}

static void test_sphere_torus(void) {
  hoct_error err;
  hoct_volume *v;
  int64_t dims[3] = {33, 30, 27};
  hoct_type types[4] = {HOCT_UINT16, HOCT_INT16, HOCT_INT32, HOCT_FLOAT32};
  for (int t = 0; t < 4; t++) {
    double r = 10.3;
    REQUIRE_OK(hoct_phantom_sphere(dims, types[t], r, &v, &err), err);
    check_iso_edges(v, sphere_dist, &r, "sphere");
    /* value 1000 - 10 d, within rounding, at the centre sample nearest (16, 14.5, 13) */
    double d = sqrt(0 + 0.25 + 0) - r, want = 1000 - 10 * d;
    double got = hoct_volume_get(v, 16, 14, 13);
    CHECKF(fabs(got - want) <= 0.5 + 1e-3, "sphere value %g, want %g", got, want);
    hoct_volume_free(v);
    double rr[2] = {8.5, 3.25};
    REQUIRE_OK(hoct_phantom_torus(dims, types[t], rr[0], rr[1], &v, &err), err);
    check_iso_edges(v, torus_dist, rr, "torus");
    hoct_volume_free(v);
  }
  /* uint8 cannot hold 1000: clamped to 255 everywhere inside and near */
  REQUIRE_OK(hoct_phantom_sphere(dims, HOCT_UINT8, 5, &v, &err), err);
  CHECK(hoct_volume_get(v, 16, 15, 13) == 255);
  hoct_volume_free(v);
}

static void test_random(void) {
  hoct_error err;
  hoct_volume *a, *b, *c;
  int64_t dims[3] = {17, 19, 23};
  REQUIRE_OK(hoct_phantom_random(dims, HOCT_INT16, 42, -500, 1500, 0, &a, &err), err);
  REQUIRE_OK(hoct_phantom_random(dims, HOCT_INT16, 42, -500, 1500, 0, &b, &err), err);
  REQUIRE_OK(hoct_phantom_random(dims, HOCT_INT16, 43, -500, 1500, 0, &c, &err), err);
  CHECK(hoct_test_same_bits(a, b));
  CHECK(!hoct_test_same_bits(a, c));
  double lo, hi;
  hoct_volume_range(a, &lo, &hi);
  CHECKF(lo >= -500 && hi <= 1500 && lo < -400 && hi > 1400, "range %g .. %g", lo, hi);
  /* mean of uniform noise near the middle of the range */
  double sum = 0;
  int64_t n = hoct_volume_count(a);
  for (int64_t i = 0; i < n; i++) sum += ((const int16_t *)a->data)[i];
  CHECKF(fabs(sum / n - 500) < 40, "mean %g", sum / n);
  /* portability: the first samples of seed 42 are fixed forever */
  int16_t first[4];
  memcpy(first, a->data, sizeof first);
  CHECKF(first[0] == -332 && first[1] == 258 && first[2] == 860 && first[3] == 1349,
         "seed 42 first samples %d %d %d %d, want -332 258 860 1349", first[0], first[1],
         first[2], first[3]);
  hoct_volume_free(a);
  hoct_volume_free(b);
  hoct_volume_free(c);

  /* smoothing lowers the spread and keeps the range */
  hoct_volume *s, *f;
  REQUIRE_OK(hoct_phantom_random(dims, HOCT_FLOAT32, 7, 0, 1, 3, &s, &err), err);
  REQUIRE_OK(hoct_phantom_random(dims, HOCT_FLOAT32, 7, 0, 1, 3, &f, &err), err);
  CHECK(hoct_test_same_bits(s, f));
  hoct_volume_range(s, &lo, &hi);
  CHECKF(lo >= 0 && hi <= 1 && hi - lo < 0.8, "smoothed range %g .. %g", lo, hi);
  hoct_volume_free(s);
  hoct_volume_free(f);
  /* lo == hi gives a constant volume */
  REQUIRE_OK(hoct_phantom_random(dims, HOCT_UINT8, 1, 9, 9, 1, &s, &err), err);
  hoct_volume_range(s, &lo, &hi);
  CHECK(lo == 9 && hi == 9);
  hoct_volume_free(s);
}

static void test_bad_args(void) {
  hoct_error err;
  hoct_volume *v = (hoct_volume *)&err; /* must be reset to NULL */
  int64_t small[3] = {2, 1, 5}, ok[3] = {4, 4, 4};
#define REFUSED(call, word)                                                              \
  do {                                                                                   \
    v = (hoct_volume *)&err;                                                             \
    memset(&err, 0, sizeof err);                                                         \
    hoct_status s_ = (call);                                                             \
    CHECKF(s_ == HOCT_ERR_ARG && v == NULL && err.status == HOCT_ERR_ARG &&              \
               strstr(err.msg, word) != NULL,                                            \
           "%s: status %d, message \"%s\"", #call, (int)s_, err.msg);                    \
  } while (0)
  REFUSED(hoct_phantom_shepp_logan(small, HOCT_INT16, &v, &err), "at least 2");
  REFUSED(hoct_phantom_marschner_lobb(small, HOCT_UINT8, &v, &err), "at least 2");
  REFUSED(hoct_phantom_sphere(small, HOCT_UINT8, 1, &v, &err), "at least 2");
  REFUSED(hoct_phantom_torus(small, HOCT_UINT8, 1, 1, &v, &err), "at least 2");
  REFUSED(hoct_phantom_random(small, HOCT_UINT8, 1, 0, 1, 0, &v, &err), "at least 2");
  REFUSED(hoct_phantom_marschner_lobb(ok, (hoct_type)99, &v, &err), "type");
  REFUSED(hoct_phantom_sphere(ok, (hoct_type)0, 1, &v, &err), "type");
  REFUSED(hoct_phantom_torus(ok, (hoct_type)7, 1, 1, &v, &err), "type");
  REFUSED(hoct_phantom_random(ok, (hoct_type)-1, 1, 0, 1, 0, &v, &err), "type");
  REFUSED(hoct_phantom_shepp_logan(ok, (hoct_type)42, &v, &err), "not supported");
  REFUSED(hoct_phantom_sphere(ok, HOCT_UINT8, NAN, &v, &err), "radius");
  REFUSED(hoct_phantom_sphere(ok, HOCT_UINT8, INFINITY, &v, &err), "radius");
  REFUSED(hoct_phantom_sphere(ok, HOCT_UINT8, -1, &v, &err), "radius");
  REFUSED(hoct_phantom_torus(ok, HOCT_UINT8, NAN, 1, &v, &err), "radii");
  REFUSED(hoct_phantom_torus(ok, HOCT_UINT8, 3, -INFINITY, &v, &err), "radii");
  REFUSED(hoct_phantom_random(ok, HOCT_UINT8, 1, 5, 4, 0, &v, &err), "above");
  REFUSED(hoct_phantom_random(ok, HOCT_UINT8, 1, NAN, 4, 0, &v, &err), "finite");
  REFUSED(hoct_phantom_random(ok, HOCT_UINT8, 1, 0, INFINITY, 0, &v, &err), "finite");
  REFUSED(hoct_phantom_random(ok, HOCT_UINT8, 1, 0, 1, -1, &v, &err), "smooth");
}

int main(void) {
  test_shepp_logan();
  test_marschner_lobb();
  test_sphere_torus();
  test_random();
  test_bad_args();
  return hoct_test_done("test_phantom");
}
