/* geom.c: the 13 DiscMC directions, oriented planes and exact rational points.
 *
 * Self-contained (no other hoct file): the build-time table generator links it too, so the
 * generator and the library agree on direction ids by construction. */
#include "hoct/surface.h"

#include "surface/surface_internal.h"

const int surf_dir_vec[HOCT_DIR_COUNT][3] = {
    {1, 0, 0}, {0, 1, 0}, {0, 0, 1},                                       /* axis */
    {1, 1, 0}, {1, -1, 0}, {1, 0, 1}, {1, 0, -1}, {0, 1, 1}, {0, 1, -1},   /* face diagonal */
    {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {1, -1, -1},                        /* body diagonal */
};

void hoct_dir_vector(int dir, int u[3]) {
  for (int a = 0; a < 3; a++) u[a] = (dir >= 0 && dir < HOCT_DIR_COUNT) ? surf_dir_vec[dir][a] : 0;
}

int hoct_dir_of(const int64_t n[3], int *sign) {
  int64_t g = util_gcd64(util_gcd64(n[0], n[1]), n[2]);
  if (g == 0) return -1;
  int64_t r[3] = {n[0] / g, n[1] / g, n[2] / g};
  int s = 1;
  for (int a = 0; a < 3; a++) {
    if (r[a] != 0) {
      s = r[a] > 0 ? 1 : -1;
      break;
    }
  }
  for (int dir = 0; dir < HOCT_DIR_COUNT; dir++) {
    if (r[0] == s * surf_dir_vec[dir][0] && r[1] == s * surf_dir_vec[dir][1] &&
        r[2] == s * surf_dir_vec[dir][2]) {
      if (sign) *sign = s;
      return dir;
    }
  }
  return -1;
}

int hoct_plane_cmp(const hoct_plane *a, const hoct_plane *b) {
  if (a->dir != b->dir) return a->dir < b->dir ? -1 : 1;
  if (a->d != b->d) return a->d < b->d ? -1 : 1;
  if (a->sign != b->sign) return a->sign < b->sign ? -1 : 1;
  return 0;
}

hoct_plane hoct_plane_translate(hoct_plane p, const int64_t t[3]) { return surf_translate(p, t); }

hoct_xpoint hoct_xpoint_int(int64_t x, int64_t y, int64_t z) {
  hoct_xpoint p = {{x, y, z}, 1};
  return p;
}

int hoct_xpoint_eq(const hoct_xpoint *a, const hoct_xpoint *b) {
  return a->w == b->w && a->x[0] == b->x[0] && a->x[1] == b->x[1] && a->x[2] == b->x[2];
}

/* ---- configuration metadata --------------------------------------------------------- */

const char *hoct_config_name(int config) {
  static const char *const names[HOCT_CONFIG_COUNT] = {"none", "F",  "E",  "DE", "B2",
                                                       "B3",   "B4", "B*", "T"};
  return config >= 0 && config < HOCT_CONFIG_COUNT ? names[config] : "unknown";
}

const int surf_config_nplanes[HOCT_CONFIG_COUNT] = {0, 1, 2, 3, 2, 3, 4, 3, 4};

int hoct_config_planes(int config) { return surf_nplanes(config); }

int hoct_config_creases(int config, int pairs[HOCT_SURFACE_MAX_CREASES][2]) {
  int n = 0, first = 0;
  switch (config) {
    case HOCT_CONFIG_E: n = 1; break;
    case HOCT_CONFIG_DE: n = 2; break;
    case HOCT_CONFIG_T: n = 3; break;
    case HOCT_CONFIG_BSTAR: n = 1, first = 1; break;
    default: return 0;
  }
  if (pairs) /* E, DE, T: P0 with each of the others; B*: P1-P2 */
    for (int k = 0; k < n; k++) pairs[k][0] = first, pairs[k][1] = first + k + 1;
  return n;
}
