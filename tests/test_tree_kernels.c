/* The encoder's specialised kernels against plain formulas: nodal errors (size-2, vector,
 * clipped and wide paths) against the exact 128-bit interpolation sample by sample, the int32
 * size-2 kernel against the int64 one, and per-node min/max of built trees against a scan of
 * the decoded volume, on every integer type, odd and even dimensions, extreme values. */
#include <string.h>
#include "testutil.h"
#include "tree/tree_internal.h"

static uint64_t rng = 88172645463325252ull;
static uint64_t next(void) { return hoct_test_rand(&rng); }


static const hoct_type types[] = {HOCT_UINT8, HOCT_INT8, HOCT_UINT16, HOCT_INT16, HOCT_INT32};

static void fill_random(hoct_volume *v, int mode) {
  int64_t n = hoct_volume_count(v);
  double lo = hoct_type_min(v->type), hi = hoct_type_max(v->type);
  int64_t nx = v->dims[0], ny = v->dims[1];
  for (int64_t i = 0; i < n; i++) {
    double x;
    if (mode == 0) x = lo + (double)(next() % 1000001) / 1e6 * (hi - lo); /* anything */
    else if (mode == 1) x = next() % 2 ? lo : hi;                          /* extremes */
    else /* smooth with a little noise: small errors, near-trilinear nodes */
      x = (lo + hi) / 2 + (double)(i % nx) * 3 - (double)(i / nx % ny) * 2 +
          (double)(next() % 5);
    if (x < lo) x = lo;
    if (x > hi) x = hi;
    int64_t q = (int64_t)x;
    switch (v->type) {
    case HOCT_UINT8: ((uint8_t *)v->data)[i] = (uint8_t)q; break;
    case HOCT_INT8: ((int8_t *)v->data)[i] = (int8_t)q; break;
    case HOCT_UINT16: ((uint16_t *)v->data)[i] = (uint16_t)q; break;
    case HOCT_INT16: ((int16_t *)v->data)[i] = (int16_t)q; break;
    default: ((int32_t *)v->data)[i] = (int32_t)q; break;
    }
  }
}

static double brute_e0(const hoct_volume *v, const tree_box *b) {
  int64_t c[8];
  for (int q = 0; q < 8; q++)
    c[q] = (int64_t)hoct_volume_get(v, q & 1 ? b->x1 : b->x0, q & 2 ? b->y1 : b->y0,
                                    q & 4 ? b->z1 : b->z0);
  double e = 0;
  for (int64_t z = b->z0; z <= b->z1; z++)
    for (int64_t y = b->y0; y <= b->y1; y++)
      for (int64_t x = b->x0; x <= b->x1; x++) {
        double d = hoct_volume_get(v, x, y, z) - (double)hoct_test_exact_interp(b, c, x, y, z);
        if (d < 0) d = -d;
        if (d > e) e = d;
      }
  return e;
}

static void test_e0(void) {
  hoct_error err;
  int bad = 0, boxes = 0;
  for (int ti = 0; ti < 5; ti++)
    for (int mode = 0; mode < 3; mode++) {
      int64_t dims[3] = {70, 69, 67};
      hoct_volume *v;
      REQUIRE_OK(hoct_volume_create(dims, types[ti], &v, &err), err);
      fill_random(v, mode);
      for (int trial = 0; trial < 150; trial++) {
        tree_box b;
        int64_t s[3];
        int pow2 = trial % 3 != 0;
        int lg = 1 + (int)(next() % 6); /* 2 .. 64 */
        for (int a = 0; a < 3; a++) {
          s[a] = pow2 ? (int64_t)1 << lg : 1 + (int64_t)(next() % 40);
          if (!pow2 && trial % 6 == 1) s[a] = (int64_t)1 << (1 + next() % 5);
          if (s[a] > dims[a] - 1) s[a] = dims[a] - 1;
        }
        if (!pow2 && trial % 5 == 0) s[(trial / 5) % 3] = 1; /* a flat clipped box */
        b.x0 = (int64_t)(next() % (uint64_t)(dims[0] - s[0]));
        b.y0 = (int64_t)(next() % (uint64_t)(dims[1] - s[1]));
        b.z0 = (int64_t)(next() % (uint64_t)(dims[2] - s[2]));
        b.x1 = b.x0 + s[0];
        b.y1 = b.y0 + s[1];
        b.z1 = b.z0 + s[2];
        double got = tree_node_e0(v, &b), want = brute_e0(v, &b);
        if (got != want && bad++ < 5)
          fprintf(stderr, "type %d mode %d box %lldx%lldx%lld: e0 %g, exact %g\n", ti, mode,
                  (long long)s[0], (long long)s[1], (long long)s[2], got, want);
        boxes++;
      }
      hoct_volume_free(v);
    }
  CHECKF(bad == 0, "%d of %d nodal errors differ from the exact formula", bad, boxes);
}

/* the row kernel for size-2 nodes, on every row start and length, against brute force */
static void test_s2_rows(void) {
  hoct_error err;
  int bad = 0, nodes = 0;
  for (int ti = 0; ti < 4; ti++)
    for (int mode = 0; mode < 3; mode++)
      for (int nxi = 0; nxi < 2; nxi++) {
        int64_t dims[3] = {nxi ? 41 : 600, 7, 6}; /* odd and even nx; rows longer than a pass */
        hoct_volume *v;
        REQUIRE_OK(hoct_volume_create(dims, types[ti], &v, &err), err);
        fill_random(v, mode);
        int64_t nfull = (dims[0] - 1) / 2;
        uint32_t out[300];
        for (int trial = 0; trial < 12; trial++) {
          int64_t i0 = (int64_t)(next() % (uint64_t)nfull);
          int64_t cnt = 1 + (int64_t)(next() % (uint64_t)(nfull - i0));
          if (trial == 0) { i0 = 0; cnt = nfull; }
          int64_t j = (int64_t)(next() % 3), k = (int64_t)(next() % 2);
          CHECK(tree_e0_s2_row(v, i0, cnt, j, k, out) == 1);
          for (int64_t n = 0; n < cnt; n++) {
            tree_box b = {2 * (i0 + n), 2 * j, 2 * k, 2 * (i0 + n) + 2, 2 * j + 2, 2 * k + 2};
            bad += out[n] != brute_e0(v, &b);
            nodes++;
          }
        }
        hoct_volume_free(v);
      }
  CHECKF(bad == 0, "%d of %d size-2 row errors differ from the exact formula", bad, nodes);
}

static void test_s2(void) {
  int bad = 0;
  for (int trial = 0; trial < 20000; trial++) {
    int64_t c[8], o64[27];
    int32_t c32[8], o32[27];
    for (int q = 0; q < 8; q++) {
      int64_t r = (int64_t)(next() % 131072) - 65536; /* 16-bit signed and unsigned ranges */
      if (trial % 4 == 0) r = next() % 2 ? 65535 : -32768;
      c[q] = r;
      c32[q] = (int32_t)r;
    }
    tree_interp_s2_i(c, o64);
    tree_interp_s2_i32(c32, o32);
    for (int p = 0; p < 27; p++) bad += o64[p] != o32[p];
  }
  CHECKF(bad == 0, "%d values of the int32 size-2 kernel differ", bad);
}

/* Built trees: every node's min/max is its box's range in the decoded volume. */
static void test_minmax(void) {
  hoct_error err;
  static const int64_t shapes[][3] = {{9, 8, 7}, {17, 5, 12}, {2, 33, 4}, {20, 21, 22}};
  int bad = 0;
  for (int ti = 0; ti < 5; ti++)
    for (int si = 0; si < 4; si++)
      for (int ui = 0; ui < 2; ui++) {
        hoct_volume *v;
        REQUIRE_OK(hoct_volume_create(shapes[si], types[ti], &v, &err), err);
        fill_random(v, (ti + si) % 3);
        hoct_build_opts o;
        hoct_build_opts_init(&o);
        o.u = ui ? 3 : 0;
        hoct_tree *t;
        REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
        hoct_volume *d;
        REQUIRE_OK(hoct_tree_decode(t, &d, &err), err);
        if (ui == 0) CHECK(memcmp(d->data, v->data, (size_t)hoct_volume_count(v) *
                                                        hoct_type_size(v->type)) == 0);
        hoct_tree_info in;
        hoct_tree_get_info(t, &in);
        for (int l = 0; l < in.depth; l++) {
          int64_t n[3];
          hoct_tree_level_dims(t, l, n);
          for (int64_t k = 0; k < n[2]; k++)
            for (int64_t j = 0; j < n[1]; j++)
              for (int64_t i = 0; i < n[0]; i++) {
                tree_box b;
                tree_node_box(t, l, i, j, k, &b);
                double lo = 1e300, hi = -1e300;
                for (int64_t z = b.z0; z <= b.z1; z++)
                  for (int64_t y = b.y0; y <= b.y1; y++)
                    for (int64_t x = b.x0; x <= b.x1; x++) {
                      double s = hoct_volume_get(d, x, y, z);
                      lo = s < lo ? s : lo;
                      hi = s > hi ? s : hi;
                    }
                double rlo, rhi;
                hoct_tree_node_range(t, l, i, j, k, &rlo, &rhi);
                bad += hoct_tree_node_min(t, l, i, j, k) != lo ||
                       hoct_tree_node_max(t, l, i, j, k) != hi || rlo != lo || rhi != hi;
              }
        }
        double vlo, vhi;
        hoct_volume_range(v, &vlo, &vhi);
        CHECK(in.value_min == vlo && in.value_max == vhi);
        hoct_volume_free(d);
        hoct_tree_free(t);
        hoct_volume_free(v);
      }
  CHECKF(bad == 0, "%d node ranges differ from the decoded volume's", bad);
}

int main(void) {
  test_s2();
  test_s2_rows();
  test_e0();
  test_minmax();
  return hoct_test_done("test_tree_kernels");
}
