/* The shared interpolation: the row routine, the point routine and the size-2 kernel agree
 * with each other and with the exact formula written out per sample, on power-of-two and
 * clipped boxes, small and huge, every integer range, and float32 returns corners exactly. */
#include <math.h>
#include <string.h>
#include "testutil.h"
#include "tree/interp.h"

static uint64_t rng = 1234567;
static uint64_t next(void) { return hoct_test_rand(&rng); }


int main(void) {
  static const int bits[] = {8, 16, 32};
  int bad = 0;
  for (int trial = 0; trial < 4000; trial++) {
    int cb = bits[trial % 3];
    int64_t lim = (int64_t)1 << (cb - 1);
    int64_t c[8];
    for (int q = 0; q < 8; q++) c[q] = (int64_t)(next() % (uint64_t)(2 * lim)) - lim;
    tree_box b;
    int big = trial % 7 == 0;
    int64_t s[3];
    for (int a = 0; a < 3; a++) {
      s[a] = big ? 1 + (int64_t)(next() % 5000) : 1 + (int64_t)(next() % 40);
      if (trial % 2) s[a] = (int64_t)1 << (next() % (big ? 13 : 6)); /* power of two */
    }
    b.x0 = (int64_t)(next() % 100); b.x1 = b.x0 + s[0];
    b.y0 = (int64_t)(next() % 100); b.y1 = b.y0 + s[1];
    b.z0 = (int64_t)(next() % 100); b.z1 = b.z0 + s[2];
    tree_corners_i k;
    tree_interp_setup_i(&k, &b, c, cb);
    for (int p = 0; p < 20; p++) {
      int64_t y = b.y0 + (int64_t)(next() % (uint64_t)(s[1] + 1));
      int64_t z = b.z0 + (int64_t)(next() % (uint64_t)(s[2] + 1));
      int64_t xa = b.x0 + (int64_t)(next() % (uint64_t)(s[0] + 1));
      int64_t xb = xa + (int64_t)(next() % 16);
      if (xb > b.x1) xb = b.x1;
      int32_t row[16];
      tree_interp_row_i(&k, &b, y, z, xa, xb, row);
      for (int64_t x = xa; x <= xb; x++) {
        int64_t e = hoct_test_exact_interp(&b, c, x, y, z);
        bad += row[x - xa] != e;
        bad += tree_interp_point_i(&k, &b, x, y, z) != e;
        if (e < -lim || e >= lim) bad++; /* a convex combination stays in range */
      }
    }
    /* corners come back exactly */
    for (int q = 0; q < 8; q++)
      bad += tree_interp_point_i(&k, &b, q & 1 ? b.x1 : b.x0, q & 2 ? b.y1 : b.y0,
                                 q & 4 ? b.z1 : b.z0) != c[q];
    /* the size-2 kernel */
    tree_box b2 = {0, 0, 0, 2, 2, 2};
    tree_interp_setup_i(&k, &b2, c, cb);
    int64_t out[27];
    tree_interp_s2_i(c, out);
    for (int z = 0; z <= 2; z++)
      for (int y = 0; y <= 2; y++)
        for (int x = 0; x <= 2; x++) bad += out[x + 3 * y + 9 * z] != hoct_test_exact_interp(&b2, c, x, y, z);
  }
  CHECKF(bad == 0, "%d interpolated values differ from the exact formula", bad);

  /* float32: corners exact (including -0), values inside the corner range */
  int fbad = 0;
  for (int trial = 0; trial < 2000; trial++) {
    double c[8];
    for (int q = 0; q < 8; q++) c[q] = (float)(((double)(next() % 2000001) - 1e6) * 1e-3);
    if (trial % 5 == 0) c[trial % 8] = -0.0;
    tree_box b = {0, 0, 0, 1 + (int64_t)(next() % 33), 1 + (int64_t)(next() % 33),
                  1 + (int64_t)(next() % 33)};
    tree_corners_f k;
    tree_interp_setup_f(&k, &b, c);
    double lo = c[0], hi = c[0];
    for (int q = 0; q < 8; q++) {
      float f = tree_interp_point_f(&k, &b, q & 1 ? b.x1 : b.x0, q & 2 ? b.y1 : b.y0,
                                    q & 4 ? b.z1 : b.z0);
      float want = (float)c[q];
      fbad += memcmp(&f, &want, 4) != 0 && !(want == 0 && f == 0);
      if (c[q] < lo) lo = c[q];
      if (c[q] > hi) hi = c[q];
    }
    float f = tree_interp_point_f(&k, &b, (b.x1 + b.x0) / 2, b.y1 / 3, b.z1 / 2);
    fbad += f < (float)lo || f > (float)hi;
  }
  CHECKF(fbad == 0, "%d float interpolations wrong", fbad);
  return hoct_test_done("test_interp");
}
