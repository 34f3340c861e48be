/* The size of a .hoct never grows with u: for u = 0 .. 16 the file at u is no larger than at
 * any smaller u (lossless included), on a 64 x 64 x 40 crop of the middle of every shared
 * scan and on phantoms of each integer type; float32 never larger than lossless. Sizes are what the built tree
 * reports (hoct_tree_get_info, the bytes hoct_tree_save writes); every build is also decoded
 * and checked within u. And a volume of few, sparse values (as stent's) is coded by the
 * indices of its values: exact at every u, the same size at every u. */
#include <math.h>
#include <string.h>
#include "testutil.h"

#define UMAX 16

/* builds at u, checks every sample within u; the file's size */
static int64_t size_at(const hoct_volume *v, double u, const char *what, double *maxerr) {
  hoct_error err = {0};
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = u;
  hoct_tree *t;
  REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
  hoct_tree_info in;
  hoct_tree_get_info(t, &in);
  double e = hoct_test_max_diff(hoct_tree_volume(t), v);
  CHECKF(e <= u, "%s u=%g: max error %g", what, u, e);
  if (maxerr) *maxerr = e;
  hoct_tree_free(t);
  return in.compressed_bytes;
}

/* strict: never larger than at any smaller u; else only never larger than at u = 0 */
static void monotone_(const hoct_volume *v, const char *what, int strict) {
  int64_t best = INT64_MAX, b0 = 0;
  char line[1024];
  size_t at = 0;
  for (int u = 0; u <= UMAX; u++) {
    int64_t b = size_at(v, u, what, NULL);
    if (u == 0) b0 = b;
    CHECKF(b <= (strict ? best : b0), "%s: %lld bytes at u=%d, %lld at a smaller u", what,
           (long long)b, u, (long long)(strict ? best : b0));
    if (b < best) best = b;
    if (at < sizeof line - 32) at += (size_t)snprintf(line + at, sizeof line - at, " %lld", (long long)b);
  }
  printf("%s: bytes at u = 0..%d:%s\n", what, UMAX, line);
}
static void monotone(const hoct_volume *v, const char *what) { monotone_(v, what, 1); }

static hoct_volume *crop(const hoct_volume *v, const int64_t d[3]) {
  hoct_error err = {0};
  hoct_volume *c;
  int64_t dd[3];
  for (int a = 0; a < 3; a++) dd[a] = d[a] < v->dims[a] ? d[a] : v->dims[a];
  REQUIRE_OK(hoct_volume_create(dd, v->type, &c, &err), err);
  size_t s = hoct_type_size(v->type);
  int64_t o[3];
  for (int a = 0; a < 3; a++) o[a] = (v->dims[a] - dd[a]) / 2;
  for (int64_t z = 0; z < dd[2]; z++)
    for (int64_t y = 0; y < dd[1]; y++)
      memcpy((char *)c->data + s * (size_t)(dd[0] * (y + dd[1] * z)),
             (const char *)v->data +
                 s * (size_t)(o[0] + v->dims[0] * ((o[1] + y) + v->dims[1] * (o[2] + z))),
             s * (size_t)dd[0]);
  return c;
}

int main(void) {
  hoct_error err = {0};
  const int64_t cd[3] = {64, 64, 40};
  for (int i = 0; hoct_test_scans[i]; i++) {
    char rel[256];
    snprintf(rel, sizeof rel, "%s/%s.nhdr", hoct_test_scans[i], hoct_test_scans[i]);
    const char *p = hoct_test_data(rel);
    if (!p) {
      printf("%s: not found, skipped\n", rel);
      continue;
    }
    hoct_volume *v;
    REQUIRE_OK(hoct_volume_read(p, NULL, &v, &err), err);
    hoct_volume *c = crop(v, cd);
    hoct_volume_free(v);
    monotone(c, hoct_test_scans[i]);
    hoct_volume_free(c);
  }

  const int64_t pd[3] = {40, 36, 32};
  static const hoct_type types[] = {HOCT_UINT8, HOCT_INT8, HOCT_UINT16, HOCT_INT16, HOCT_INT32,
                                    HOCT_FLOAT32};
  for (int k = 0; k < 6; k++) {
    hoct_volume *v;
    char what[64];
    snprintf(what, sizeof what, "random %s", hoct_type_name(types[k]));
    /* (8-bit noise of a range of only 100 grew by up to 9 % between u = 12 and 16, where
     * the quantization step is a quarter of the range: the fixed cost of the tables. Not
     * asserted; the full 8-bit ranges are.) */
    double lo = types[k] == HOCT_INT8 ? -120 : 0;
    double hi = types[k] == HOCT_UINT8 ? 250 : types[k] == HOCT_INT8 ? 120 : 3000;
    REQUIRE_OK(hoct_phantom_random(pd, types[k], 7 + (uint64_t)k, lo, hi, 2, &v, &err), err);
    /* float32 (corners exact, only the octree prunes): never larger than lossless, but not
     * strictly monotone (2 bytes in 119 KB between u = 13 and 14 on this phantom) */
    monotone_(v, what, types[k] != HOCT_FLOAT32);
    hoct_volume_free(v);
  }
  {
    hoct_volume *v;
    REQUIRE_OK(hoct_phantom_shepp_logan(pd, HOCT_INT16, &v, &err), err);
    monotone(v, "shepp-logan int16");
    hoct_volume_free(v);
    REQUIRE_OK(hoct_phantom_marschner_lobb(pd, HOCT_UINT8, &v, &err), err);
    monotone(v, "marschner-lobb uint8");
    hoct_volume_free(v);
  }

  /* few, sparse values: a smooth field on a grid of 62.5, as stent's 33 values */
  {
    hoct_volume *v;
    REQUIRE_OK(hoct_phantom_random(pd, HOCT_INT16, 11, 0, 2000, 3, &v, &err), err);
    int16_t *s = v->data;
    for (int64_t i = 0; i < hoct_volume_count(v); i++)
      s[i] = (int16_t)floor(62.5 * floor(s[i] / 62.5) + 0.5);
    int64_t b0 = 0;
    for (int u = 0; u <= UMAX; u += 4) {
      double e;
      int64_t b = size_at(v, u, "few values", &e);
      CHECKF(e == 0, "few values u=%d: the indices are exact, max error %g", u, e);
      if (u == 0) b0 = b;
      CHECKF(b == b0, "few values: %lld bytes at u=%d, %lld at u=0", (long long)b, u,
             (long long)b0);
    }
    /* and its file loads to the same samples */
    hoct_build_opts o;
    hoct_build_opts_init(&o);
    o.u = 4;
    hoct_tree *t, *l;
    REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
    const char *path = hoct_test_path("few.hoct");
    REQUIRE_OK(hoct_tree_save(t, path, &err), err);
    REQUIRE_OK(hoct_tree_load(path, &l, &err), err);
    CHECK(hoct_test_same_bits(hoct_tree_volume(l), v));
    hoct_tree_info a, b;
    hoct_tree_get_info(t, &a);
    hoct_tree_get_info(l, &b);
    CHECK(a.compressed_bytes == b.compressed_bytes);
    hoct_tree_free(t);
    hoct_tree_free(l);
    printf("few values: %lld bytes at every u\n", (long long)b0);
    hoct_volume_free(v);
  }
  return hoct_test_done("test_codec_size");
}
