/* hsurface.c: the surface encoding object on the Hybrid Octree: per-level sparse lists of
 * terminal surface nodes in Morton order, node boxes and the rebuild of one node, the
 * accessors, creation and freeing. The steps that fill it are in full.c and adaptive.c
 * (extraction), merge.c (merging), build.c (orchestration).
 *
 * Based on: Boada, FGCS 2004, sections 3.2-4 (surface codification from terminal volume
 * nodes); research.md 2.3-2.5. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "surface/fastclip.h"
#include "surface/hsurface.h"
#include "util/alloc.h"
#include "util/util.h"

double surf_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

hoct_hsurface *surf_new(void) { return util_calloc(1, sizeof(hoct_hsurface)); }

int surf_list_grow(surf_list *l, size_t n) {
  if (n <= l->cap) return 1;
  if (n > SIZE_MAX / sizeof *l->r) return 0;
  surf_rec *nr = util_big_realloc(l->r, l->n * sizeof *l->r, n * sizeof *l->r);
  if (!nr) return 0;
  l->r = nr;
  l->cap = n;
  return 1;
}

int surf_append(surf_list *dst, const surf_list *src) {
  if (!src->n) return 1;
  if (dst->n + src->n > dst->cap) {
    size_t nc = dst->cap ? dst->cap : 256;
    while (nc < dst->n + src->n) nc *= 2;
    if (!surf_list_grow(dst, nc)) return 0;
  }
  memcpy(dst->r + dst->n, src->r, src->n * sizeof *src->r);
  dst->n += src->n;
  return 1;
}

int surf_push_patch(hoct_hsurface *s, const hoct_xpolygon *p) {
  if (s->npatches == s->cappatches) {
    size_t nc = s->cappatches ? 2 * s->cappatches : 256;
    hoct_xpolygon *np = util_realloc(s->patches, nc * sizeof *np);
    if (!np) return 0;
    s->patches = np;
    s->cappatches = nc;
  }
  s->patches[s->npatches++] = *p;
  return 1;
}

/* Morton (z-order) comparison without computing keys: the axis whose coordinates differ in
 * the highest bit decides, z before y before x at the same bit. The descent emits nodes in
 * this order, so the lists need no sorting, and siblings are contiguous. */
static int less_msb(uint64_t x, uint64_t y) { return x < y && x < (x ^ y); }

int surf_rec_cmp(const void *pa, const void *pb) {
  const surf_rec *a = pa, *b = pb;
  int axis = 2;
  uint64_t best = (uint64_t)(a->c[2] ^ b->c[2]);
  for (int q = 1; q >= 0; q--) {
    uint64_t x = (uint64_t)(a->c[q] ^ b->c[q]);
    if (less_msb(best, x)) best = x, axis = q;
  }
  if (best == 0) return 0;
  return a->c[axis] < b->c[axis] ? -1 : 1;
}

void surf_sort(surf_list *l) {
  size_t i = 1;
  while (i < l->n && surf_rec_cmp(&l->r[i - 1], &l->r[i]) < 0) i++;
  if (i < l->n) qsort(l->r, l->n, sizeof *l->r, surf_rec_cmp);
}

hoct_surface_node surf_scaled_node(unsigned case_index, const int64_t lo[3], int64_t cells) {
  hoct_surface_node n = hoct_discmc_case_get(case_index)->node;
  const int64_t t[3] = {2 * lo[0], 2 * lo[1], 2 * lo[2]};
  for (int i = 0; i < surf_nplanes(n.config); i++) {
    n.planes[i].d *= cells;
    n.planes[i] = surf_translate(n.planes[i], t);
  }
  return n;
}

hoct_status surf_node_polys(const hoct_hsurface *s, int level, const int64_t c[3],
                           const hoct_surface_node *node, hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES],
                           int *count, hoct_error *err) {
  int64_t lo[3], hi[3], sz = (int64_t)1 << (s->L - level);
  int cube = surf_box(s, level, c, lo, hi);
  hoct_status st = HOCT_OK;
  if (!surf_fast_rebuild(node, lo, sz, out, count))
    st = hoct_surface_rebuild(node, lo, sz, out, count, err);
  if (st != HOCT_OK || cube) return st;
  int k = 0;
  for (int i = 0; i < *count; i++) {
    hoct_xpolygon p;
    int r = surf_fast_clip_aabb(&out[i], lo, hi, &p);
    if (r == -2) r = hoct_xpolygon_clip_aabb(&out[i], lo, hi, &p);
    if (r < 0) return hoct_fail(err, HOCT_ERR_ARG, "surface: clipping a node to the volume failed");
    if (r) out[k++] = p;
  }
  *count = k;
  return HOCT_OK;
}

hoct_status surf_create(const hoct_tree *t, double iso, int mode, hoct_hsurface **out,
                       hoct_error *err) {
  if (!out) return hoct_fail(err, HOCT_ERR_ARG, "surface encoding: no output");
  *out = NULL;
  if (!t) return hoct_fail(err, HOCT_ERR_ARG, "surface encoding: no tree");
  if (isnan(iso)) return hoct_fail(err, HOCT_ERR_ARG, "surface encoding: isovalue is NaN");
  if (!hoct_tree_volume(t))
    return hoct_fail(err, HOCT_ERR_ARG, "surface encoding: the tree holds no decoded volume");
  /* not hoct_tree_get_info: it also counts every terminal leaf, which cost more than the
   * whole extraction */
  int64_t dims[3];
  int L;
  double u;
  hoct_tree_shape(t, dims, &L, &u);
  if (L + 1 > SURF_MAX_LEVELS)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "surface encoding: depth %d", L);
  hoct_hsurface *s = surf_new();
  if (!s) return hoct_fail(err, HOCT_ERR_NOMEM, "surface encoding: out of memory");
  memcpy(s->dims, dims, sizeof s->dims);
  s->L = L;
  s->iso = iso;
  s->u = u;
  s->mode = mode;
  s->st.iso = iso;
  s->st.mode = mode;
  *out = s;
  return HOCT_OK;
}

void hoct_hsurface_free(hoct_hsurface *s) {
  if (!s) return;
  for (int l = 0; l < SURF_MAX_LEVELS; l++) free(s->lv[l].r);
  free(s->patches);
  free(s);
}

double hoct_hsurface_iso(const hoct_hsurface *s) { return s->iso; }
hoct_surface_mode hoct_hsurface_mode(const hoct_hsurface *s) { return (hoct_surface_mode)s->mode; }
int hoct_hsurface_depth(const hoct_hsurface *s) { return s->L; }
void hoct_hsurface_get_stats(const hoct_hsurface *s, hoct_surface_stats *st) { *st = s->st; }

size_t hoct_hsurface_count(const hoct_hsurface *s, int level) {
  return level >= 0 && level <= s->L ? s->lv[level].n : 0;
}

void hoct_hsurface_node(const hoct_hsurface *s, int level, size_t idx, int64_t c[3],
                        hoct_surface_node *node) {
  const surf_rec *r = &s->lv[level].r[idx];
  if (c) memcpy(c, r->c, sizeof r->c);
  if (node) *node = r->node;
}

int64_t hoct_hsurface_find_node(const hoct_hsurface *s, int level, const int64_t c[3]) {
  if (level < 0 || level > s->L) return -1;
  const surf_list *l = &s->lv[level];
  size_t a = 0, b = l->n;
  surf_rec key;
  memcpy(key.c, c, sizeof key.c);
  while (a < b) {
    size_t m = a + (b - a) / 2;
    int r = surf_rec_cmp(&l->r[m], &key);
    if (r == 0) return (int64_t)m;
    if (r < 0) a = m + 1;
    else b = m;
  }
  return -1;
}

void hoct_hsurface_node_box(const hoct_hsurface *s, int level, const int64_t c[3], int64_t lo[3],
                            int64_t hi[3]) {
  surf_box(s, level, c, lo, hi);
}

hoct_status hoct_hsurface_node_polygons(const hoct_hsurface *s, int level, size_t idx,
                                        hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES], int *count,
                                        hoct_error *err) {
  *count = 0;
  if (level < 0 || level > s->L || idx >= s->lv[level].n)
    return hoct_fail(err, HOCT_ERR_ARG, "surface: no node %zu at level %d", idx, level);
  const surf_rec *r = &s->lv[level].r[idx];
  return surf_node_polys(s, level, r->c, &r->node, out, count, err);
}

const hoct_xpolygon *hoct_hsurface_explicit(const hoct_hsurface *s, size_t *n) {
  *n = s->npatches;
  return s->patches;
}

double hoct_hsurface_node_error(const hoct_hsurface *s, int level, size_t idx) {
  if (level < 0 || level > s->L || idx >= s->lv[level].n) return 0;
  return s->lv[level].r[idx].err;
}
