/* The volume encoding: error bound on every sample, lossless at u = 0, error lists against
 * brute force, the cut, and the .hoct round trip. */
#include <math.h>
#include <string.h>
#include "testutil.h"

static uint64_t rng = 88172645463325252ull;
static uint64_t next(void) { return hoct_test_rand(&rng); }

/* a field with smooth parts, flat parts and noise, so that the cut has every kind of node */
static hoct_volume *make(const int64_t d[3], hoct_type type, int noise) {
  hoct_volume *v;
  hoct_error err;
  REQUIRE_OK(hoct_volume_create(d, type, &v, &err), err);
  double lo = hoct_type_min(type), hi = hoct_type_max(type);
  if (type == HOCT_FLOAT32 || type == HOCT_INT32) { lo = -5000; hi = 5000; }
  if (type == HOCT_UINT16) hi = 4000;
  for (int64_t k = 0; k < d[2]; k++)
    for (int64_t j = 0; j < d[1]; j++)
      for (int64_t i = 0; i < d[0]; i++) {
        double x = (double)i / d[0], y = (double)j / d[1], z = (double)k / d[2];
        double f = 0.5 + 0.4 * sin(3 * x + 2 * y) * cos(2 * z);
        if (x > 0.6) f = 0.3;                         /* flat */
        f += noise * ((double)(next() % 1000) / 1000 - 0.5) * 0.05;
        double val = lo + (hi - lo) * f;
        if (val < lo) val = lo;
        if (val > hi) val = hi;
        int64_t idx = i + d[0] * (j + d[1] * k);
        switch (type) {
        case HOCT_UINT8: ((uint8_t *)v->data)[idx] = (uint8_t)lround(val); break;
        case HOCT_INT8: ((int8_t *)v->data)[idx] = (int8_t)lround(val); break;
        case HOCT_UINT16: ((uint16_t *)v->data)[idx] = (uint16_t)lround(val); break;
        case HOCT_INT16: ((int16_t *)v->data)[idx] = (int16_t)lround(val); break;
        case HOCT_INT32: ((int32_t *)v->data)[idx] = (int32_t)lround(val); break;
        case HOCT_FLOAT32: ((float *)v->data)[idx] = (float)val; break;
        }
      }
  return v;
}

/* Independent nodal error: the interpolation written out per sample from the weights, exact
 * in long double (integers are small enough) and rounded half up. */
static double brute_e0(const hoct_volume *v, int64_t x0, int64_t y0, int64_t z0, int64_t x1,
                       int64_t y1, int64_t z1) {
  double e = 0;
  double c[8];
  for (int q = 0; q < 8; q++)
    c[q] = hoct_volume_get(v, q & 1 ? x1 : x0, q & 2 ? y1 : y0, q & 4 ? z1 : z0);
  long double sx = x1 - x0, sy = y1 - y0, sz = z1 - z0;
  for (int64_t z = z0; z <= z1; z++)
    for (int64_t y = y0; y <= y1; y++)
      for (int64_t x = x0; x <= x1; x++) {
        long double dx = x - x0, dy = y - y0, dz = z - z0, N = 0;
        for (int q = 0; q < 8; q++)
          N += (q & 1 ? dx : sx - dx) * (q & 2 ? dy : sy - dy) * (q & 4 ? dz : sz - dz) * c[q];
        long double D = sx * sy * sz;
        double val;
        if (v->type == HOCT_FLOAT32) val = (float)(N / D);
        else val = (double)floorl((2 * N + D) / (2 * D));
        double d = fabs(hoct_volume_get(v, x, y, z) - val);
        if (d > e) e = d;
      }
  return e;
}

static void check_bound(const hoct_volume *v, double u, const char *what) {
  hoct_error err;
  hoct_tree *t;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = u;
  REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
  hoct_volume *d;
  REQUIRE_OK(hoct_tree_decode(t, &d, &err), err);
  double m = hoct_test_max_diff(v, d);
  CHECKF(m <= u, "%s %s u=%g: max error %g", what, hoct_type_name(v->type), u, m);
  if (u == 0) CHECKF(hoct_test_same_bits(v, d), "%s %s: u = 0 is not bit-exact", what,
                     hoct_type_name(v->type));
  hoct_volume_free(d);
  hoct_tree_free(t);
}

/* every leaf cell has exactly one terminal ancestor-or-self; terminal nodes meet u, their
 * parents do not */
static void check_cut(const hoct_tree *t, double u) {
  hoct_tree_info in;
  hoct_tree_get_info(t, &in);
  int L = in.depth;
  int64_t n[3];
  hoct_tree_level_dims(t, L, n);
  for (int64_t k = 0; k < n[2]; k++)
    for (int64_t j = 0; j < n[1]; j++)
      for (int64_t i = 0; i < n[0]; i++) {
        int count = 0;
        for (int l = L; l >= 0; l--) {
          int s = L - l;
          count += hoct_tree_node_terminal(t, l, i >> s, j >> s, k >> s);
        }
        CHECKF(count == 1, "leaf cell (%lld %lld %lld) has %d terminal ancestors",
               (long long)i, (long long)j, (long long)k, count);
      }
  for (int l = 0; l < L; l++) {
    hoct_tree_level_dims(t, l, n);
    for (int64_t k = 0; k < n[2]; k++)
      for (int64_t j = 0; j < n[1]; j++)
        for (int64_t i = 0; i < n[0]; i++) {
          if (!hoct_tree_node_terminal(t, l, i, j, k)) continue;
          CHECKF(hoct_tree_node_error(t, l, i, j, k, 0) <= u, "terminal node above u");
          if (l > 0)
            CHECKF(hoct_tree_node_error(t, l - 1, i >> 1, j >> 1, k >> 1, 0) > u,
                   "terminal node at level %d whose parent meets u (cut not maximal)", l);
        }
  }
}

/* at u = 0 every stored e0 is the exact nodal error, and e_p the recurrence's value, which
 * is the largest e0 among the descendants p levels down */
static void check_errors(const hoct_volume *v) {
  hoct_error err;
  hoct_tree *t;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
  hoct_tree_info in;
  hoct_tree_get_info(t, &in);
  int L = in.depth;
  int64_t s0 = (int64_t)1 << L;
  for (int l = 0; l < L; l++) {
    int64_t n[3], s = s0 >> l;
    hoct_tree_level_dims(t, l, n);
    for (int64_t k = 0; k < n[2]; k++)
      for (int64_t j = 0; j < n[1]; j++)
        for (int64_t i = 0; i < n[0]; i++) {
          int64_t x1 = (i + 1) * s, y1 = (j + 1) * s, z1 = (k + 1) * s;
          if (x1 > v->dims[0] - 1) x1 = v->dims[0] - 1;
          if (y1 > v->dims[1] - 1) y1 = v->dims[1] - 1;
          if (z1 > v->dims[2] - 1) z1 = v->dims[2] - 1;
          double e = brute_e0(v, i * s, j * s, k * s, x1, y1, z1);
          double got = hoct_tree_node_error(t, l, i, j, k, 0);
          CHECKF(fabs(got - e) <= (v->type == HOCT_FLOAT32 ? 1e-6 * (1 + e) : 0),
                 "e0 of node %d:(%lld %lld %lld) is %g, brute force %g", l, (long long)i,
                 (long long)j, (long long)k, got, e);
          CHECK(hoct_tree_node_error(t, l, i, j, k, L - l) == 0);
          for (int p = 1; p < L - l; p++) {
            /* brute force: the largest e0 over all descendants p levels down */
            int64_t nd[3];
            hoct_tree_level_dims(t, l + p, nd);
            double m = 0;
            for (int64_t dk = k << p; dk < ((k + 1) << p) && dk < nd[2]; dk++)
              for (int64_t dj = j << p; dj < ((j + 1) << p) && dj < nd[1]; dj++)
                for (int64_t di = i << p; di < ((i + 1) << p) && di < nd[0]; di++) {
                  double x = hoct_tree_node_error(t, l + p, di, dj, dk, 0);
                  if (x > m) m = x;
                }
            CHECKF(hoct_tree_node_error(t, l, i, j, k, p) == m, "e_%d of node %d wrong", p, l);
          }
        }
  }
  hoct_tree_free(t);
}

static void check_same_tree(const hoct_tree *a, const hoct_tree *b) {
  hoct_tree_info ia, ib;
  hoct_tree_get_info(a, &ia);
  hoct_tree_get_info(b, &ib);
  CHECK(memcmp(ia.dims, ib.dims, sizeof ia.dims) == 0 && ia.type == ib.type);
  CHECK(ia.depth == ib.depth && ia.u == ib.u && ia.u_nodal == ib.u_nodal &&
        ia.u_quant == ib.u_quant && ia.stored_samples == ib.stored_samples);
  CHECK(memcmp(ia.spacing, ib.spacing, sizeof ia.spacing) == 0);
  CHECK(memcmp(ia.origin, ib.origin, sizeof ia.origin) == 0);
  CHECK(memcmp(ia.direction, ib.direction, sizeof ia.direction) == 0 && ia.space == ib.space);
  CHECK(ia.compressed_bytes == ib.compressed_bytes);
  int bad = 0;
  for (int l = 0; l <= ia.depth; l++) {
    int64_t n[3];
    hoct_tree_level_dims(a, l, n);
    for (int64_t k = 0; k < n[2]; k++)
      for (int64_t j = 0; j < n[1]; j++)
        for (int64_t i = 0; i < n[0]; i++) {
          bad += hoct_tree_node_min(a, l, i, j, k) != hoct_tree_node_min(b, l, i, j, k);
          bad += hoct_tree_node_max(a, l, i, j, k) != hoct_tree_node_max(b, l, i, j, k);
          bad += hoct_tree_node_terminal(a, l, i, j, k) != hoct_tree_node_terminal(b, l, i, j, k);
          for (int p = 0; p <= ia.depth - l; p++)
            bad += hoct_tree_node_error(a, l, i, j, k, p) != hoct_tree_node_error(b, l, i, j, k, p);
        }
  }
  CHECKF(bad == 0, "%d node fields differ after the round trip", bad);
  hoct_volume *da, *db;
  hoct_error err;
  REQUIRE_OK(hoct_tree_decode(a, &da, &err), err);
  REQUIRE_OK(hoct_tree_decode(b, &db, &err), err);
  CHECK(hoct_test_same_bits(da, db));
  hoct_volume_free(da);
  hoct_volume_free(db);
}

static void check_roundtrip(const hoct_volume *v, double u) {
  hoct_error err;
  hoct_tree *t, *t2;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = u;
  REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
  const char *path = hoct_test_path("rt.hoct");
  REQUIRE_OK(hoct_tree_save(t, path, &err), err);
  REQUIRE_OK(hoct_tree_load(path, &t2, &err), err);
  check_same_tree(t, t2);
  check_cut(t2, u);
  hoct_tree_free(t);
  hoct_tree_free(t2);
}

int main(void) {
  static const int64_t shapes[][3] = {{2, 2, 2}, {3, 2, 2}, {17, 9, 5}, {33, 33, 33},
                                      {20, 31, 12}, {2, 40, 3}, {65, 18, 9}};
  static const hoct_type types[] = {HOCT_UINT8, HOCT_INT8, HOCT_UINT16, HOCT_INT16,
                                    HOCT_INT32, HOCT_FLOAT32};
  static const double us[] = {0, 1, 4, 16, 64};
  for (size_t s = 0; s < sizeof shapes / sizeof shapes[0]; s++)
    for (size_t ty = 0; ty < 6; ty++)
      for (int noise = 0; noise <= 1; noise++) {
        hoct_volume *v = make(shapes[s], types[ty], noise);
        for (size_t ui = 0; ui < 5; ui++) {
          check_bound(v, us[ui], "generated");
          hoct_error err;
          hoct_tree *t;
          hoct_build_opts o;
          hoct_build_opts_init(&o);
          o.u = us[ui];
          REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
          check_cut(t, us[ui]);
          hoct_tree_free(t);
        }
        if (shapes[s][0] * shapes[s][1] * shapes[s][2] <= 40000) check_errors(v);
        check_roundtrip(v, noise ? 4 : 0);
        hoct_volume_free(v);
      }

  /* bad arguments */
  {
    int64_t d[3] = {5, 5, 5};
    hoct_volume *v = make(d, HOCT_UINT8, 1);
    hoct_error err;
    hoct_tree *t;
    hoct_build_opts o;
    hoct_build_opts_init(&o);
    o.u = -1;
    CHECK(hoct_tree_build(v, &o, &t, &err) == HOCT_ERR_ARG && t == NULL);
    o.u = NAN;
    CHECK(hoct_tree_build(v, &o, &t, &err) == HOCT_ERR_ARG && strstr(err.msg, "u ="));
    hoct_volume_free(v);
    d[0] = 3; d[1] = 3; d[2] = 3;
    v = make(d, HOCT_FLOAT32, 0);
    ((float *)v->data)[5] = NAN;
    o.u = 1;
    CHECK(hoct_tree_build(v, &o, &t, &err) == HOCT_ERR_DATA && strstr(err.msg, "(2, 1, 0)"));
    hoct_volume_free(v);
  }

  /* the shared scans: the bound on every sample, in the scan's own type */
  for (int s = 0; hoct_test_scans[s]; s++) {
    char rel[64];
    snprintf(rel, sizeof rel, "%s/%s.nhdr", hoct_test_scans[s], hoct_test_scans[s]);
    const char *path = hoct_test_data(rel);
    if (!path) continue;
    hoct_error err;
    hoct_volume *v;
    REQUIRE_OK(hoct_volume_read(path, NULL, &v, &err), err);
    for (size_t ui = 0; ui < 5; ui++) check_bound(v, us[ui], hoct_test_scans[s]);
    hoct_volume_free(v);
  }
  return hoct_test_done("test_tree");
}
