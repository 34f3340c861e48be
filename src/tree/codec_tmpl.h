/* The corner coder of one integer sample type (codec.c), included by codec.c once per type.
 * Placeholders (#defined by the includer; #undef'd at the end): T, the sample type; NAME(f),
 * f suffixed with the type. */

/* The predictor costs of one full node at lo (its first sample at base): for its 12 edge
 * midpoints |o - linear| and |o - cubic| where the cubic's outer points lie in [blo, bhi]
 * (and are written, with w), for its 6 face centres |o - f0| and |o - f1|, added to cost
 * (clin, ccub, cf0, cf1). o and the edge midpoints are original samples; the corners and the
 * cubic's outer points are read from crn (decoded, or the original). */
static inline void NAME(node_costs)(const T *orig, const T *crn, const uint8_t *w, int64_t base,
                                    const int64_t lo[3], const int64_t st[3], int64_t half,
                                    const int64_t blo[3], const int64_t bhi[3], uint64_t cost[4]) {
  for (int p = 0; p < 18; p++) {
    const signed char *pt = lv_pts[p];
    int64_t ix = base;
    for (int b = 0; b < 3; b++) ix += pt[b] * half * st[b];
    int64_t o = orig[ix];
    if (p >= 12) { /* a face centre, from the original edge midpoints and the corners */
      const int a = pt[0] == 1 ? 0 : 1, b = pt[2] == 1 ? 2 : 1;
      const int64_t ha = half * st[a], hb = half * st[b];
      int64_t sum = (int64_t)orig[ix - ha] + orig[ix + ha] + orig[ix - hb] + orig[ix + hb];
      int64_t cs = (int64_t)crn[ix - ha - hb] + crn[ix - ha + hb] + crn[ix + ha - hb] +
                   crn[ix + ha + hb];
      int64_t f0 = (sum + 2) >> 2, f1 = (2 * sum - cs + 2) >> 2;
      cost[2] += (uint64_t)(o > f0 ? o - f0 : f0 - o);
      cost[3] += (uint64_t)(o > f1 ? o - f1 : f1 - o);
      continue;
    }
    int a = pt[0] == 1 ? 0 : pt[1] == 1 ? 1 : 2;
    int64_t m = lo[a] + half, hs = half * st[a];
    if (m - 3 * half < blo[a] || m + 3 * half > bhi[a] ||
        (w && (!w[ix - 3 * hs] || !w[ix + 3 * hs])))
      continue;
    int64_t va = crn[ix - hs], vb = crn[ix + hs];
    int64_t lin = (va + vb + 1) >> 1;
    int64_t cub = (9 * (va + vb) - (int64_t)crn[ix - 3 * hs] - (int64_t)crn[ix + 3 * hs] + 8) >> 4;
    cost[0] += (uint64_t)(o > lin ? o - lin : lin - o);
    cost[1] += (uint64_t)(o > cub ? o - cub : cub - o);
  }
}

/* The predictors level l codes with: bit 0, the cubic for edge midpoints; bit 1, the face
 * centres less their corners' curvature. Each chosen by the sum of |residual| of the two
 * candidates where both apply (every node of a small level, every fourth of a large one):
 * measured against the original samples, from the decoded coarser samples (corners) and the
 * original ones of this level (edge midpoints). (An allowance for the quantization of the
 * edge midpoints, measured, chose worse on some scans and better on others.) The levels
 * above the chunks; those below use prefer_box. */
static int NAME(prefer)(const hoct_tree *t, const void *origv, const void *decv, int l) {
  const tree_level *lv = &t->lv[l];
  const int64_t dims[3] = {t->geom.dims[0], t->geom.dims[1], t->geom.dims[2]};
  const int64_t st[3] = {1, dims[0], dims[0] * dims[1]};
  const int64_t s = lv->size, zero[3] = {0, 0, 0}, top[3] = {dims[0] - 1, dims[1] - 1, dims[2] - 1};
  const int sub = lv->count > 4096 ? 3 : 0;
  uint64_t cost[4] = {0, 0, 0, 0};
  int64_t idx = 0;
  for (int64_t k = 0; k < lv->n[2]; k++)
    for (int64_t j = 0; j < lv->n[1]; j++)
      for (int64_t i = 0; i < lv->n[0]; i++, idx++) {
        if ((idx & sub) || !tree_bit(lv->active, idx) || tree_bit(lv->terminal, idx)) continue;
        const int64_t lo[3] = {i * s, j * s, k * s};
        if (lo[0] + s > top[0] || lo[1] + s > top[1] || lo[2] + s > top[2]) continue;
        NAME(node_costs)(origv, decv, t->written, lo[0] + st[1] * lo[1] + st[2] * lo[2], lo, st,
                         s / 2, zero, top, cost);
      }
  return tree_prefer_pick(cost);
}

/* The same choice's cost sums (clin, ccub, cf0, cf1) over the nodes of level l inside one
 * chunk's closed box [blo, bhi] of tree t: the whole tree, or the chunk's own tree (a build
 * that holds one chunk at a time), which give the same sums. Everything is read from the
 * original samples inside the box, so that the sums need nothing the chunk does not hold: the
 * cubic where its outer points lie in the box, every node of a level with at most 4096 nodes
 * in the box, else every fourth (by the node's place in the box, raster order). */
static void NAME(prefer_box)(const hoct_tree *t, const void *origv, int l, const int64_t blo[3],
                             const int64_t bhi[3], uint64_t cost[4]) {
  const tree_level *lv = &t->lv[l];
  const int64_t st[3] = {1, t->geom.dims[0], t->geom.dims[0] * t->geom.dims[1]};
  const int64_t s = lv->size;
  int64_t n0[3], n1[3];
  for (int a = 0; a < 3; a++) {
    n0[a] = blo[a] / s;
    n1[a] = (bhi[a] + s - 1) / s;
    if (n1[a] > lv->n[a]) n1[a] = lv->n[a];
  }
  const int sub = (n1[0] - n0[0]) * (n1[1] - n0[1]) * (n1[2] - n0[2]) > 4096 ? 3 : 0;
  int64_t loc = 0;
  for (int64_t k = n0[2]; k < n1[2]; k++)
    for (int64_t j = n0[1]; j < n1[1]; j++)
      for (int64_t i = n0[0]; i < n1[0]; i++, loc++) {
        const int64_t idx = tree_node_index(lv, i, j, k);
        if ((loc & sub) || !tree_bit(lv->active, idx) || tree_bit(lv->terminal, idx)) continue;
        const int64_t lo[3] = {i * s, j * s, k * s};
        if (lo[0] + s > bhi[0] || lo[1] + s > bhi[1] || lo[2] + s > bhi[2]) continue;
        NAME(node_costs)(origv, origv, NULL, lo[0] + st[1] * lo[1] + st[2] * lo[2], lo, st, s / 2,
                         blo, bhi, cost);
      }
}

#define DEC 0
#define MODE 0
#define LNAME NAME(enc_exact)
#include "tree/codec_lvl_tmpl.h"
#define DEC 0
#define MODE 1
#define LNAME NAME(enc_quant)
#include "tree/codec_lvl_tmpl.h"
#define DEC 0
#define MODE 2
#define LNAME NAME(enc_wide)
#include "tree/codec_lvl_tmpl.h"
#define DEC 1
#define MODE 0
#define LNAME NAME(dec_levels)
#include "tree/codec_lvl_tmpl.h"

/* the fastest of the three encoders that is exact for q */
static int64_t NAME(enc_levels)(hoct_tree *t, const void *orig, const iquant *q, cx_run *run,
                                int l, const cx_region *rg) {
  if (q->step == 1) return NAME(enc_exact)(t, orig, q, run, l, rg);
  if (q->fast && sizeof(T) <= 2) return NAME(enc_quant)(t, orig, q, run, l, rg);
  return NAME(enc_wide)(t, orig, q, run, l, rg);
}
#undef T
