/* Every small shape, 2..6 samples per axis, for every sample type at u = 0 and u = 1, and
 * every shape up to 12 per axis for uint8, int16 and int32 at u = 0, 1 and 4, and int32 and
 * float32 noise over their whole range: build, save, load and decode, and every decoded
 * sample is within u of the original (bit-exact at u = 0). Small shapes are where the
 * octree's first levels are also its last: a 3x3x3 volume has a single level, whose nodes
 * have no parent (this once crashed in select_cut). */
#include <float.h>
#include <math.h>
#include <string.h>
#include "testutil.h"

static uint64_t rng = 0x2545f4914f6cdd1dull;

/* pattern 0: noise over a range of the type; 1: a ball (high inside, low outside), as
 * `hoct phantom sphere` makes; 2: a linear ramp (exactly trilinear: one terminal root);
 * 3: noise over the type's whole range (float32: +-FLT_MAX) */
static hoct_volume *make(const int64_t d[3], hoct_type type, int pattern) {
  hoct_volume *v;
  hoct_error err;
  REQUIRE_OK(hoct_volume_create(d, type, &v, &err), err);
  double lo = hoct_type_min(type), hi = hoct_type_max(type);
  if (pattern == 3 && type == HOCT_FLOAT32) { lo = -FLT_MAX; hi = FLT_MAX; }
  else if (pattern != 3 && (type == HOCT_FLOAT32 || type == HOCT_INT32)) { lo = -5000; hi = 5000; }
  for (int64_t k = 0; k < d[2]; k++)
    for (int64_t j = 0; j < d[1]; j++)
      for (int64_t i = 0; i < d[0]; i++) {
        double f;
        if (pattern == 0 || pattern == 3) f = (double)(hoct_test_rand(&rng) % 1001) / 1000;
        else if (pattern == 1) {
          double x = i - (d[0] - 1) / 2.0, y = j - (d[1] - 1) / 2.0, z = k - (d[2] - 1) / 2.0;
          f = x * x + y * y + z * z <= 1.0 ? 0.9 : 0.1;
        } else f = (double)(i + j + k) / (double)(d[0] + d[1] + d[2]);
        double val = lo + (hi - lo) * f;
        if (type != HOCT_FLOAT32) val = floor(val);
        int64_t idx = i + d[0] * (j + d[1] * k);
        switch (type) {
        case HOCT_UINT8: ((uint8_t *)v->data)[idx] = (uint8_t)val; break;
        case HOCT_INT8: ((int8_t *)v->data)[idx] = (int8_t)val; break;
        case HOCT_UINT16: ((uint16_t *)v->data)[idx] = (uint16_t)val; break;
        case HOCT_INT16: ((int16_t *)v->data)[idx] = (int16_t)val; break;
        case HOCT_INT32: ((int32_t *)v->data)[idx] = (int32_t)val; break;
        case HOCT_FLOAT32: ((float *)v->data)[idx] = (float)val; break;
        }
      }
  return v;
}

static void round_trip(const hoct_volume *v, double u, int pattern) {
  hoct_error err = {0};
  hoct_tree *t = NULL, *back = NULL;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = u;
  char what[96];
  snprintf(what, sizeof what, "%lldx%lldx%lld %s pattern %d u=%g", (long long)v->dims[0],
           (long long)v->dims[1], (long long)v->dims[2], hoct_type_name(v->type), pattern, u);
  if (hoct_tree_build(v, &o, &t, &err) != HOCT_OK) {
    CHECKF(0, "%s: build failed: %s", what, err.msg);
    return;
  }
  const char *path = hoct_test_path("small.hoct");
  hoct_status st = hoct_tree_save(t, path, &err);
  CHECKF(st == HOCT_OK, "%s: save failed: %s", what, err.msg);
  hoct_tree_free(t);
  if (st) return;
  if (hoct_tree_load(path, &back, &err) != HOCT_OK) {
    CHECKF(0, "%s: load failed: %s", what, err.msg);
    return;
  }
  hoct_volume *d = NULL;
  if (hoct_tree_decode(back, &d, &err) != HOCT_OK) {
    CHECKF(0, "%s: decode failed: %s", what, err.msg);
    hoct_tree_free(back);
    return;
  }
  double m = hoct_test_max_diff(v, d);
  CHECKF(m <= u, "%s: max error %g", what, m);
  if (u == 0) CHECKF(hoct_test_same_bits(v, d), "%s: not bit-exact", what);
  hoct_volume_free(d);
  hoct_tree_free(back);
}

int main(void) {
  static const hoct_type types[] = {HOCT_UINT8, HOCT_INT8,  HOCT_UINT16,
                                    HOCT_INT16, HOCT_INT32, HOCT_FLOAT32};
  int runs = 0;
  for (size_t ti = 0; ti < sizeof types / sizeof types[0]; ti++)
    for (int64_t z = 2; z <= 6; z++)
      for (int64_t y = 2; y <= 6; y++)
        for (int64_t x = 2; x <= 6; x++)
          for (int pattern = 0; pattern < 3; pattern++) {
            int64_t d[3] = {x, y, z};
            hoct_volume *v = make(d, types[ti], pattern);
            for (int u = 0; u <= 1; u++, runs++) round_trip(v, u, pattern);
            hoct_volume_free(v);
          }
  /* Shapes up to 12 per axis, noise, for a few integer types: the node clipped to one cell at
   * the far border of the level above the leaves (n - 1 = 2 mod 4 on every axis: 3, 7, 11)
   * once decoded from the file in another order than the encoder had coded it. */
  static const hoct_type wide[] = {HOCT_UINT8, HOCT_INT16, HOCT_INT32};
  static const int us[] = {0, 1, 4};
  for (size_t ti = 0; ti < sizeof wide / sizeof wide[0]; ti++)
    for (int64_t z = 2; z <= 12; z++)
      for (int64_t y = 2; y <= 12; y++)
        for (int64_t x = 2; x <= 12; x++) {
          if (x <= 6 && y <= 6 && z <= 6) continue; /* done above */
          int64_t d[3] = {x, y, z};
          hoct_volume *v = make(d, wide[ti], 0);
          for (size_t ui = 0; ui < sizeof us / sizeof us[0]; ui++, runs++)
            round_trip(v, us[ui], 0);
          hoct_volume_free(v);
        }
  /* The whole range of int32 and float32: the decoder once predicted int32 corners through a
   * float (a ?: of a float and an int32 call), so beyond 2^24 a loaded file decoded to other
   * samples than the tree held; a float32 node spanning more than FLT_MAX has an infinite
   * nodal error, which the loader once refused in a file the encoder had written. */
  static const hoct_type full[] = {HOCT_INT32, HOCT_FLOAT32};
  static const int64_t shapes[][3] = {{6, 12, 10}, {9, 9, 9}, {17, 5, 3}, {4, 6, 3}};
  for (size_t ti = 0; ti < 2; ti++)
    for (size_t si = 0; si < sizeof shapes / sizeof shapes[0]; si++) {
      hoct_volume *v = make(shapes[si], full[ti], 3);
      for (size_t ui = 0; ui < sizeof us / sizeof us[0]; ui++, runs++)
        round_trip(v, full[ti] == HOCT_FLOAT32 ? us[ui] * 1e30 : us[ui] * 1000.0, 3);
      hoct_volume_free(v);
    }
  printf("%d small round trips\n", runs);
  return hoct_test_done("tree_small");
}
