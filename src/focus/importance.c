/* Focus resolution against the tree's geometry (world to index, clamping, checks) and the
 * importance Imp(n, f).
 *
 * Imp (see include/hoct/focus.h): box part 1 inside, 1 / (1 + d / falloff) outside, d the
 * Euclidean gap in index units between the node's box and the focus box; range part 1 when
 * the node's decoded [min, max] meets [lo, hi], else the floor; Imp = max(floor, product).
 * Because a parent's box contains its children's and its [min, max] theirs, d(parent) <=
 * d(child) and a child that meets the range has a parent that does: Imp never grows down
 * the tree, which the selection relies on for nothing but is nice to know.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "focus/focus_internal.h"

/* The index-space bounding box of a world box: index = D^-1 (w - origin) / spacing at the
 * 8 corners (D orthonormal in practice; a general inverse is used). */
static int world_to_index(const hoct_tree_info *in, const double wb[6], double ib[6]) {
  const double (*D)[3] = in->direction;
  double det = D[0][0] * (D[1][1] * D[2][2] - D[1][2] * D[2][1]) -
               D[0][1] * (D[1][0] * D[2][2] - D[1][2] * D[2][0]) +
               D[0][2] * (D[1][0] * D[2][1] - D[1][1] * D[2][0]);
  if (!(fabs(det) > 1e-12)) return 0;
  double I[3][3];
  I[0][0] = (D[1][1] * D[2][2] - D[1][2] * D[2][1]) / det;
  I[0][1] = (D[0][2] * D[2][1] - D[0][1] * D[2][2]) / det;
  I[0][2] = (D[0][1] * D[1][2] - D[0][2] * D[1][1]) / det;
  I[1][0] = (D[1][2] * D[2][0] - D[1][0] * D[2][2]) / det;
  I[1][1] = (D[0][0] * D[2][2] - D[0][2] * D[2][0]) / det;
  I[1][2] = (D[0][2] * D[1][0] - D[0][0] * D[1][2]) / det;
  I[2][0] = (D[1][0] * D[2][1] - D[1][1] * D[2][0]) / det;
  I[2][1] = (D[0][1] * D[2][0] - D[0][0] * D[2][1]) / det;
  I[2][2] = (D[0][0] * D[1][1] - D[0][1] * D[1][0]) / det;
  for (int a = 0; a < 3; a++) {
    ib[a] = INFINITY;
    ib[a + 3] = -INFINITY;
  }
  for (int q = 0; q < 8; q++) {
    double w[3] = {wb[q & 1 ? 3 : 0] - in->origin[0], wb[q & 2 ? 4 : 1] - in->origin[1],
                   wb[q & 4 ? 5 : 2] - in->origin[2]};
    for (int a = 0; a < 3; a++) {
      double x = (I[a][0] * w[0] + I[a][1] * w[1] + I[a][2] * w[2]) / in->spacing[a];
      if (x < ib[a]) ib[a] = x;
      if (x > ib[a + 3]) ib[a + 3] = x;
    }
  }
  return 1;
}

static void base(focus_ctx *r, const hoct_tree *t, int depth) {
  memset(r, 0, sizeof *r);
  r->t = t;
  r->L = depth;
  memcpy(r->dims, hoct_tree_volume(t)->dims, sizeof r->dims);
}

hoct_status focus_resolve(focus_ctx *r, const hoct_tree *t, const hoct_tree_info *in,
                          const hoct_focus *f, char note[256], hoct_error *err) {
  base(r, t, in->depth);
  note[0] = 0;
  r->floor = f->floor > 0 ? f->floor : 1.0 / 64;
  if (!(r->floor <= 1))
    return hoct_fail(err, HOCT_ERR_ARG, "importance floor %g: want (0, 1]", f->floor);
  if (f->has_box) {
    double ib[6];
    for (int a = 0; a < 6; a++)
      if (!isfinite(f->box[a])) return hoct_fail(err, HOCT_ERR_ARG, "focus box: not finite");
    for (int a = 0; a < 3; a++)
      if (f->box[a] > f->box[a + 3])
        return hoct_fail(err, HOCT_ERR_ARG, "focus box inverted on axis %c (%g > %g)",
                         "xyz"[a], f->box[a], f->box[a + 3]);
    if (f->world) {
      if (!world_to_index(in, f->box, ib))
        return hoct_fail(err, HOCT_ERR_ARG, "the volume's direction matrix is singular");
    } else {
      memcpy(ib, f->box, sizeof ib);
    }
    for (int a = 0; a < 6; a++)
      if (isnan(ib[a]))
        return hoct_fail(err, HOCT_ERR_ARG, "focus box: not representable in index units");
    int clamped = 0;
    for (int a = 0; a < 3; a++) {
      double hi = (double)(in->dims[a] - 1);
      if (ib[a + 3] < 0 || ib[a] > hi)
        return hoct_fail(err, HOCT_ERR_ARG,
                         "focus box [%g, %g] on axis %c (index units%s) lies outside the "
                         "volume's samples [0, %g]", ib[a], ib[a + 3], "xyz"[a],
                         f->world ? ", from world coordinates" : "", hi);
      if (ib[a] < 0) { ib[a] = 0; clamped = 1; }
      if (ib[a + 3] > hi) { ib[a + 3] = hi; clamped = 1; }
    }
    if (clamped)
      snprintf(note, 256, "focus box clamped to the volume: index %g,%g,%g,%g,%g,%g",
               ib[0], ib[1], ib[2], ib[3], ib[4], ib[5]);
    memcpy(r->fb, ib, sizeof ib);
    r->has_box = 1;
    double side = 1;
    for (int a = 0; a < 3; a++)
      if (ib[a + 3] - ib[a] > side) side = ib[a + 3] - ib[a];
    r->falloff = f->falloff > 0 ? f->falloff : side;
    if (!isfinite(r->falloff)) return hoct_fail(err, HOCT_ERR_ARG, "falloff: not finite");
  }
  if (f->has_range) {
    if (!(f->lo <= f->hi) || !isfinite(f->lo) || !isfinite(f->hi))
      return hoct_fail(err, HOCT_ERR_ARG, "value range [%g, %g] is empty", f->lo, f->hi);
    r->has_range = 1;
    r->lo = f->lo;
    r->hi = f->hi;
  }
  r->have_focus = r->has_box || r->has_range;
  return HOCT_OK;
}

hoct_focus focus_to_index(const focus_ctx *r, const hoct_focus *f) {
  hoct_focus g = *f;
  g.world = 0;
  if (r->has_box) memcpy(g.box, r->fb, sizeof r->fb);
  g.falloff = r->falloff;
  g.floor = r->floor;
  return g;
}

void focus_from_index(focus_ctx *r, const hoct_tree *t, int depth, const hoct_focus *f,
                      int have_focus) {
  base(r, t, depth);
  r->floor = f->floor > 0 ? f->floor : 1.0 / 64;
  r->has_box = f->has_box;
  r->has_range = f->has_range;
  r->have_focus = have_focus;
  memcpy(r->fb, f->box, sizeof r->fb);
  r->falloff = f->falloff;
  r->lo = f->lo;
  r->hi = f->hi;
}

double focus_imp(const focus_ctx *r, int level, int64_t i, int64_t j, int64_t k) {
  if (!r->have_focus) return 1;
  double imp = 1;
  if (r->has_box) {
    int64_t s = (int64_t)1 << (r->L - level), q[3] = {i, j, k};
    double d2 = 0;
    for (int a = 0; a < 3; a++) {
      int64_t lo = q[a] * s, hi = lo + s < r->dims[a] - 1 ? lo + s : r->dims[a] - 1;
      double g = 0;
      if (r->fb[a] > (double)hi) g = r->fb[a] - (double)hi;
      else if ((double)lo > r->fb[a + 3]) g = (double)lo - r->fb[a + 3];
      d2 += g * g;
    }
    if (d2 > 0) imp = 1 / (1 + sqrt(d2) / r->falloff);
  }
  if (r->has_range) {
    double mn = hoct_tree_node_min(r->t, level, i, j, k);
    double mx = hoct_tree_node_max(r->t, level, i, j, k);
    if (mx < r->lo || mn > r->hi) imp *= r->floor;
  }
  return imp < r->floor ? r->floor : imp;
}
