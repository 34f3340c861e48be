/* hosurface.c: the surface encoding on the Hybrid Octree: per-level sparse lists of terminal
 * surface nodes, the full-resolution extraction over the decoded volume with min/max culling,
 * statistics, polygons out.
 *
 * Based on: Boada, FGCS 2004, sections 3.2-4 (surface codification from terminal volume
 * nodes); Wilhelms & Van Gelder 1992 (min/max octree culling); research.md 2.3-2.5.
 * Full resolution: descend from the root, skipping every node whose decoded samples are not
 * crossed (crossed: min < iso <= max, boundary samples included); at level L-1 visit the 8 leaf
 * cells, each crossed cell gives hoct_discmc_cell_node. The cost is the number of crossed
 * nodes, in proportion to the surface. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "surface/fastclip.h"
#include "surface/hosurface_internal.h"
#include "surface/surface_internal.h"
#include "surface/surface_par.h"
#include "util/util.h"

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

hoct_hsurface *surf_new(void) { return calloc(1, sizeof(hoct_hsurface)); }

/* room for n records; lists grow on huge pages (util.h: fresh pages are most of the cost) */
static int list_grow(surf_list *l, size_t n) {
  if (n <= l->cap) return 1;
  if (n > SIZE_MAX / sizeof *l->r) return 0;
  surf_rec *nr = util_big_realloc(l->r, l->n * sizeof *l->r, n * sizeof *l->r);
  if (!nr) return 0;
  l->r = nr;
  l->cap = n;
  return 1;
}

int surf_push(surf_list *l, const surf_rec *r) {
  if (l->n == l->cap && !list_grow(l, l->cap ? 2 * l->cap : 256)) return 0;
  l->r[l->n++] = *r;
  return 1;
}

int surf_reserve(surf_list *l, size_t n) { return list_grow(l, n); }

int surf_append(surf_list *dst, const surf_list *src) {
  if (!src->n) return 1;
  if (dst->n + src->n > dst->cap) {
    size_t nc = dst->cap ? dst->cap : 256;
    while (nc < dst->n + src->n) nc *= 2;
    if (!list_grow(dst, nc)) return 0;
  }
  memcpy(dst->r + dst->n, src->r, src->n * sizeof *src->r);
  dst->n += src->n;
  return 1;
}

int surf_push_patch(hoct_hsurface *s, const hoct_xpolygon *p) {
  if (s->npatches == s->cappatches) {
    size_t nc = s->cappatches ? 2 * s->cappatches : 256;
    hoct_xpolygon *np = realloc(s->patches, nc * sizeof *np);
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

void surf_level_dims(const hoct_hsurface *s, int level, int64_t n[3]) {
  int64_t sz = (int64_t)1 << (s->L - level);
  for (int a = 0; a < 3; a++) n[a] = (s->dims[a] - 1 + sz - 1) / sz;
}

int surf_box(const hoct_hsurface *s, int level, const int64_t c[3], int64_t lo[3], int64_t hi[3]) {
  int64_t sz = (int64_t)1 << (s->L - level);
  int cube = 1;
  for (int a = 0; a < 3; a++) {
    lo[a] = 2 * c[a] * sz;
    hi[a] = lo[a] + 2 * sz;
    if (hi[a] > 2 * (s->dims[a] - 1)) hi[a] = 2 * (s->dims[a] - 1), cube = 0;
  }
  return cube;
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

/* The statistics walk every record (tens of MiB): chunks of a level on the threads, summed
 * in order after. */
#define STATS_CHUNK 16384
typedef struct schunk {
  int l;
  size_t a, b;
  int64_t nodes[HOCT_CONFIG_COUNT], n, polys;
} schunk;
typedef struct sjob {
  const hoct_hsurface *s;
  int after;
  schunk *c;
} sjob;

static void stats_task(void *ctx, size_t t, int worker) {
  (void)worker;
  const sjob *J = ctx;
  const hoct_hsurface *s = J->s;
  schunk *c = &J->c[t];
  int64_t whole[3]; /* nodes of the level with a coordinate below this are cubes */
  for (int a = 0; a < 3; a++) whole[a] = (s->dims[a] - 1) >> (s->L - c->l);
  for (size_t i = c->a; i < c->b; i++) {
    const surf_rec *r = &s->lv[c->l].r[i];
    if ((r->flags & SURF_BLOCKED) || (!J->after && (r->flags & SURF_FUSED))) continue;
    c->nodes[r->node.config]++;
    c->n++;
    int64_t lo[3], hi[3];
    if ((r->c[0] < whole[0] && r->c[1] < whole[1] && r->c[2] < whole[2]) ||
        surf_box(s, c->l, r->c, lo, hi)) {
      c->polys += surf_nplanes(r->node.config);
    } else {
      hoct_xpolygon p[HOCT_SURFACE_MAX_PLANES];
      int n = 0;
      if (surf_node_polys(s, c->l, r->c, &r->node, p, &n, NULL) == HOCT_OK) c->polys += n;
    }
  }
}

void surf_count_stats(hoct_hsurface *s, int after, int threads) {
  int64_t *nodes = after ? s->st.nodes_after : s->st.nodes_before;
  int64_t total = 0, polys = 0;
  size_t nc = 0;
  for (int l = 0; l <= s->L; l++) nc += (s->lv[l].n + STATS_CHUNK - 1) / STATS_CHUNK;
  schunk whole[SURF_MAX_LEVELS], *c = calloc(nc ? nc : 1, sizeof *c);
  if (c) {
    nc = 0;
    for (int l = 0; l <= s->L; l++)
      for (size_t a = 0; a < s->lv[l].n; a += STATS_CHUNK, nc++) {
        c[nc].l = l, c[nc].a = a;
        c[nc].b = a + STATS_CHUNK < s->lv[l].n ? a + STATS_CHUNK : s->lv[l].n;
      }
  } else { /* out of memory: a chunk per level */
    c = whole, nc = 0;
    memset(whole, 0, sizeof whole);
    for (int l = 0; l <= s->L; l++, nc++) c[nc].l = l, c[nc].b = s->lv[l].n;
  }
  sjob J = {s, after, c};
  util_par_run(threads > 1 ? threads : 1, nc, stats_task, &J);
  for (int q = 0; q < HOCT_CONFIG_COUNT; q++) nodes[q] = 0;
  size_t k = 0;
  for (int l = 0; l <= s->L; l++) {
    int64_t nl = 0;
    if (!after && l == s->L) /* the cells merged away during extraction */
      for (int q = 0; q < HOCT_CONFIG_COUNT; q++) {
        nodes[q] += s->fused[q];
        nl += s->fused[q];
        polys += s->fused[q] * surf_nplanes(q);
      }
    for (; k < nc && c[k].l == l; k++) { /* chunks are in level order */
      for (int q = 0; q < HOCT_CONFIG_COUNT; q++) nodes[q] += c[k].nodes[q];
      nl += c[k].n;
      polys += c[k].polys;
    }
    if (after && l < 64) s->st.nodes_per_level[l] = nl;
    if (!after && l < 64) s->st.cells_per_level[l] = nl;
    total += nl;
  }
  if (c != whole) free(c);
  if (after) {
    s->st.total_after = total;
    s->st.polygons_after = polys;
    s->st.rate_nodes = s->st.total_before ? 1.0 - (double)total / (double)s->st.total_before : 0;
    s->st.rate_polygons =
        s->st.polygons_before ? 1.0 - (double)polys / (double)s->st.polygons_before : 0;
  } else {
    s->st.total_before = total;
    s->st.polygons_before = polys;
  }
}

/* ---- full-resolution extraction ----------------------------------------------------- */

/* One descent writes the leaf cells it finds to out, in Morton order, and counts the nodes
 * it looks at. The threaded extraction runs one descent per subtree below a split level and
 * joins their lists in subtree order, which is the order one descent from the root gives. */
typedef struct fctx {
  const hoct_hsurface *s;
  const hoct_tree *t;
  const hoct_volume *vol;
  double iso;
  int64_t thr; /* int_threshold(iso) */
  surf_list *out;
  int64_t visited;
  int failed; /* 1 out of memory, 2 a rebuild failed */
  /* Merging on the way (fuse): each group of 8 leaf cells is merged as it is found, so that
   * the cells a merge replaces are never stored; out gets the cells kept, pout the parents
   * (merged nodes and blocked markers), cells counts the cells merged away per
   * configuration. */
  int fuse;
  surf_pcache *m;
  surf_gmemo *g;
  surf_list *pout;
  int64_t cells[HOCT_CONFIG_COUNT];
} fctx;

static void leaf(fctx *f, int64_t i, int64_t j, int64_t k) {
  unsigned cs = 0;
  for (int c = 0; c < 8; c++)
    if (hoct_volume_get(f->vol, i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)) >= f->iso)
      cs |= 1u << c;
  if (cs == 0 || cs == 255) return;
  surf_rec r;
  memset(&r, 0, sizeof r);
  r.c[0] = i, r.c[1] = j, r.c[2] = k;
  r.node = hoct_discmc_cell_node(cs, r.c);
  r.cs = (uint8_t)cs;
  if (!surf_push(f->out, &r)) f->failed = 1;
}

/* ceil(iso) for integer samples: v >= iso exactly when v >= ceil(iso) */
static int64_t int_threshold(double iso) {
  const double c = ceil(iso);
  return !(c <= 4294967296.0) ? 4294967296 /* NaN too: nothing inside */
         : c < -4294967296.0 ? -4294967296 : (int64_t)c;
}

/* the samples of a block of up to 3 x 3 x 3 starting at (i, j, k), as inside bits (bit
 * x + 3y + 9z); the whole block (the common case) with constant bounds, unrolled */
static uint32_t block_bits(const fctx *f, int64_t i, int64_t j, int64_t k, int nx, int ny,
                           int nz) {
  const hoct_volume *v = f->vol;
  const int64_t sx = v->dims[0], sxy = v->dims[0] * v->dims[1];
  const int64_t base = i + sx * j + sxy * k;
  const int64_t thr = f->thr;
  uint32_t in = 0;
#define BLOCK_N(T, V, X, NX, NY, NZ)                                                  \
  do {                                                                                \
    const T *d = (const T *)v->data + base;                                           \
    for (int z = 0; z < (NZ); z++)                                                    \
      for (int y = 0; y < (NY); y++)                                                  \
        for (int x = 0; x < (NX); x++)                                                \
          in |= (uint32_t)((V)d[x + sx * y + sxy * z] >= (X)) << (x + 3 * y + 9 * z); \
  } while (0)
#define BLOCK(T, V, X)                                               \
  do {                                                               \
    if (nx == 3 && ny == 3 && nz == 3) BLOCK_N(T, V, X, 3, 3, 3);    \
    else BLOCK_N(T, V, X, nx, ny, nz);                               \
  } while (0)
  switch (v->type) {
    case HOCT_UINT8: BLOCK(uint8_t, int64_t, thr); break;
    case HOCT_INT8: BLOCK(int8_t, int64_t, thr); break;
    case HOCT_UINT16: BLOCK(uint16_t, int64_t, thr); break;
    case HOCT_INT16: BLOCK(int16_t, int64_t, thr); break;
    case HOCT_INT32: BLOCK(int32_t, int64_t, thr); break;
    default: BLOCK(float, double, f->iso); break;
  }
#undef BLOCK
#undef BLOCK_N
  return in;
}

int surf_fuse_group(const hoct_hsurface *s, surf_pcache *m, surf_gmemo *g, const int64_t pc[3],
                   uint32_t in, const int nb[3], surf_list *kept, surf_list *par,
                   int64_t consumed[HOCT_CONFIG_COUNT]) {
  unsigned char cs[8] = {0};
  int any = 0, whole = nb[0] == 3 && nb[1] == 3 && nb[2] == 3;
  for (int q = 0; q < 8; q++) {
    int x = q & 1, y = (q >> 1) & 1, z = (q >> 2) & 1;
    if (x + 1 >= nb[0] || y + 1 >= nb[1] || z + 1 >= nb[2]) continue;
    unsigned c = surf_block_case(in, x, y, z);
    if (c != 0 && c != 255) cs[q] = (unsigned char)c, any = 1;
  }
  if (!any) return 0;
  uint64_t key = whole ? surf_leaf_key(cs) : 0;
  surf_rec parent;
  memset(&parent, 0, sizeof parent);
  memcpy(parent.c, pc, sizeof parent.c);
  int merged = -1;
#ifndef SURF_MERGE_CHECK /* (the check wants every group through surf_merge_group) */
  merged = surf_gmemo_peek(g, key, pc, &parent.node); /* merged: no cells made */
  if (merged == 0) parent.flags = SURF_BLOCKED; /* surf_merge_group's marker */
#endif
  surf_rec cells[8];
  const surf_rec *rec[8] = {0};
  if (merged != 1) {
    for (int q = 0; q < 8; q++) {
      if (!cs[q]) continue;
      memset(&cells[q], 0, sizeof cells[q]);
      cells[q].c[0] = 2 * pc[0] + (q & 1), cells[q].c[1] = 2 * pc[1] + ((q >> 1) & 1);
      cells[q].c[2] = 2 * pc[2] + ((q >> 2) & 1);
      cells[q].node = hoct_discmc_cell_node(cs[q], cells[q].c);
      cells[q].cs = cs[q];
      rec[q] = &cells[q];
    }
  }
  if (merged < 0 && (merged = surf_merge_group(s, m, g, s->L, pc, rec, key, &parent)) < 0) return 2;
  for (int q = 0; q < 8; q++) {
    if (!cs[q]) continue;
    if (merged) consumed[hoct_discmc_case_get(cs[q])->node.config]++;
    else if (!surf_push(kept, rec[q])) return 1; /* octant order is Morton order */
  }
  parent.flags |= SURF_FUSED;
  return surf_push(par, &parent) ? 0 : 1;
}

static void descend(fctx *f, int level, int64_t i, int64_t j, int64_t k) {
  const hoct_hsurface *s = f->s;
  if (f->failed) return;
  if (level == s->L) { /* only when L = 0 */
    leaf(f, i, j, k);
    return;
  }
  f->visited++;
  double mn, mx;
  hoct_tree_node_range(f->t, level, i, j, k, &mn, &mx);
  if (!(mn < f->iso && f->iso <= mx)) return;
  int64_t n[3];
  surf_level_dims(s, level + 1, n);
  if (level + 1 == s->L) { /* the 8 leaf cells, from one 3 x 3 x 3 block of samples */
    int nb[3];
    int64_t c0[3] = {2 * i, 2 * j, 2 * k};
    for (int a = 0; a < 3; a++) nb[a] = c0[a] + 1 < n[a] ? 3 : 2;
    uint32_t in = block_bits(f, c0[0], c0[1], c0[2], nb[0], nb[1], nb[2]);
    if (f->fuse) { /* the group merged as it is found */
      const int64_t pc[3] = {i, j, k};
      int r = surf_fuse_group(s, f->m, f->g, pc, in, nb, f->out, f->pout, f->cells);
      if (r) f->failed = r;
      return;
    }
    for (int z = 0; z + 1 < nb[2]; z++)
      for (int y = 0; y + 1 < nb[1]; y++)
        for (int x = 0; x + 1 < nb[0]; x++) {
          unsigned cs = surf_block_case(in, x, y, z);
          if (cs == 0 || cs == 255) continue;
          surf_rec r;
          memset(&r, 0, sizeof r);
          r.c[0] = c0[0] + x, r.c[1] = c0[1] + y, r.c[2] = c0[2] + z;
          r.node = hoct_discmc_cell_node(cs, r.c);
          r.cs = (uint8_t)cs;
          if (!surf_push(f->out, &r)) {
            f->failed = 1;
            return;
          }
        }
    return;
  }
  for (int c = 0; c < 8; c++) {
    int64_t ci = 2 * i + (c & 1), cj = 2 * j + ((c >> 1) & 1), ck = 2 * k + ((c >> 2) & 1);
    if (ci < n[0] && cj < n[1] && ck < n[2]) descend(f, level + 1, ci, cj, ck);
  }
}

/* The nodes at level `split` that a descent from the root reaches (crossed parents), in the
 * order it reaches them; the nodes above it are counted as the descent counts them. */
typedef struct subtree {
  int64_t c[3];
} subtree;

static int collect(fctx *f, int level, int split, const int64_t c[3], subtree **v, size_t *n,
                   size_t *cap) {
  if (level == split) {
    if (*n == *cap) {
      size_t nc = *cap ? 2 * *cap : 256;
      subtree *nv = realloc(*v, nc * sizeof *nv);
      if (!nv) return 0;
      *v = nv;
      *cap = nc;
    }
    memcpy((*v)[(*n)++].c, c, sizeof (*v)->c);
    return 1;
  }
  f->visited++;
  double mn, mx;
  hoct_tree_node_range(f->t, level, c[0], c[1], c[2], &mn, &mx);
  if (!(mn < f->iso && f->iso <= mx)) return 1;
  int64_t nd[3];
  surf_level_dims(f->s, level + 1, nd);
  for (int q = 0; q < 8; q++) {
    int64_t cc[3] = {2 * c[0] + (q & 1), 2 * c[1] + ((q >> 1) & 1), 2 * c[2] + ((q >> 2) & 1)};
    if (cc[0] < nd[0] && cc[1] < nd[1] && cc[2] < nd[2] && !collect(f, level + 1, split, cc, v, n, cap))
      return 0;
  }
  return 1;
}

/* Each worker writes every task it takes into its own two lists (thousands of small lists,
 * allocated and freed in the workers' arenas, cost more in page faults than the extraction),
 * and each task records where its records lie; the join copies them in task order. */
typedef struct xres {
  fctx f; /* counts and failure */
  int worker;
  size_t k0, k1, p0, p1; /* its records in the worker's kept and parent lists */
} xres;

typedef struct xjob {
  fctx base;
  int split;
  const subtree *sub;
  surf_list *kept, *par; /* per worker */
  xres *res;            /* per task */
  surf_pcache **m;       /* per worker */
  surf_gmemo *g;         /* shared */
} xjob;

static void extract_subtree(void *ctx, size_t task, int worker) {
  xjob *J = ctx;
  fctx f = J->base;
  f.out = &J->kept[worker];
  f.pout = &J->par[worker];
  f.m = J->m ? J->m[worker] : NULL;
  f.g = J->g;
  f.visited = 0;
  f.failed = 0;
  memset(f.cells, 0, sizeof f.cells);
  xres *r = &J->res[task];
  r->worker = worker;
  r->k0 = f.out->n, r->p0 = f.pout->n;
  descend(&f, J->split, J->sub[task].c[0], J->sub[task].c[1], J->sub[task].c[2]);
  r->k1 = f.out->n, r->p1 = f.pout->n;
  r->f = f;
}

/* appends records [a, b) of src to dst, which has room */
/* The join of the tasks' records, in task order, on the threads: tens of MiB into fresh
 * pages, which one thread alone made a tenth of the build. */
typedef struct jjob {
  surf_list *lk, *lp;             /* destinations */
  const surf_list *kept, *par;    /* per worker */
  const xres *res;
  const size_t *ko, *po;         /* each task's first destination record */
} jjob;

static void join_task(void *ctx, size_t i, int worker) {
  (void)worker;
  const jjob *J = ctx;
  const xres *r = &J->res[i];
  if (r->k1 > r->k0)
    memcpy(J->lk->r + J->ko[i], J->kept[r->worker].r + r->k0, (r->k1 - r->k0) * sizeof(surf_rec));
  if (J->lp && r->p1 > r->p0)
    memcpy(J->lp->r + J->po[i], J->par[r->worker].r + r->p0, (r->p1 - r->p0) * sizeof(surf_rec));
}

/* Subtrees at split level 4 or deeper: thousands of tasks for a 256^3 volume. fuse: merge
 * the leaf level on the way (the same lists as extracting everything, then merging). */
static hoct_status extract_full(hoct_hsurface *s, const hoct_tree *t, double iso, int threads,
                                int fuse, hoct_error *err) {
  fctx f;
  memset(&f, 0, sizeof f);
  f.s = s, f.t = t, f.vol = hoct_tree_volume(t), f.iso = iso, f.thr = int_threshold(iso);
  f.out = &s->lv[s->L];
  f.fuse = fuse && s->L >= 1;
  f.pout = f.fuse ? &s->lv[s->L - 1] : NULL;
  int split = s->L - 3 < 4 ? s->L - 3 : 4;
  threads = util_par_threads(threads);
  if (threads <= 1 || split < 1) threads = 1;
  subtree *sub = NULL;
  size_t nsub = 0, capsub = 0;
  const int64_t root[3] = {0, 0, 0};
  hoct_status st = HOCT_OK;
  surf_list *kept = NULL, *par = NULL;
  xres *res = NULL;
  size_t *offs = NULL;
  surf_pcache **m = NULL;
  surf_gmemo *g = NULL;
  if (f.fuse) {
    m = calloc((size_t)threads, sizeof *m);
    if (!m) goto nomem;
    g = surf_gmemo_shared();
    for (int w = 0; w < threads; w++)
      if (!(m[w] = surf_pcache_new())) goto nomem;
  }
  if (threads == 1) {
    f.m = m ? m[0] : NULL;
    f.g = g;
    descend(&f, 0, 0, 0, 0);
    s->st.visited_nodes += f.visited;
    if (f.failed) goto failed;
    memcpy(s->fused, f.cells, sizeof s->fused);
    goto done;
  }
  if (!collect(&f, 0, split, root, &sub, &nsub, &capsub)) goto nomem;
  kept = calloc((size_t)threads, sizeof *kept);
  par = calloc((size_t)threads, sizeof *par);
  res = calloc(nsub + 1, sizeof *res);
  if (!kept || !par || !res) goto nomem;
  xjob J = {f, split, sub, kept, par, res, m, g};
  util_par_run(threads, nsub, extract_subtree, &J);
  s->st.visited_nodes += f.visited;
  size_t nk = 0, np = 0;
  for (size_t i = 0; i < nsub; i++) {
    if (res[i].f.failed) {
      f.failed = res[i].f.failed;
      goto failed;
    }
    nk += res[i].k1 - res[i].k0, np += res[i].p1 - res[i].p0;
  }
  surf_list *lk = &s->lv[s->L];
  if (!surf_reserve(lk, lk->n + nk) || (f.fuse && !surf_reserve(f.pout, f.pout->n + np)))
    goto nomem;
  offs = malloc(2 * nsub * sizeof *offs);
  if (!offs) goto nomem;
  for (size_t i = 0; i < nsub; i++) {
    offs[i] = lk->n, offs[nsub + i] = f.fuse ? f.pout->n : 0;
    lk->n += res[i].k1 - res[i].k0;
    if (f.fuse) f.pout->n += res[i].p1 - res[i].p0;
    s->st.visited_nodes += res[i].f.visited;
    for (int c = 0; c < HOCT_CONFIG_COUNT; c++) s->fused[c] += res[i].f.cells[c];
  }
  jjob JJ = {lk, f.fuse ? f.pout : NULL, kept, par, res, offs, offs + nsub};
  util_par_run(threads, nsub, join_task, &JJ);
  goto done;
failed:
  if (f.failed == 2) {
    st = hoct_fail(err, HOCT_ERR_ARG, "surface merge: a child's rebuild failed");
    goto done;
  }
nomem:
  st = hoct_fail(err, HOCT_ERR_NOMEM, "surface encoding: out of memory");
done:
  for (int w = 0; kept && w < threads; w++) free(kept[w].r);
  for (int w = 0; par && w < threads; w++) free(par[w].r);
  free(kept);
  free(par);
  free(res);
  free(offs);
  for (int w = 0; m && w < threads; w++) surf_pcache_free(m[w]);
  free(m);
  free(sub);
  if (st == HOCT_OK && f.fuse) s->leaf_merged = 1;
  return st;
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

hoct_status surf_finish(hoct_hsurface *s, double t0, int merge, int threads, hoct_error *err) {
  /* every descent emits every level in Morton order: no sorting */
  s->st.seconds_extract = now_s() - t0;
  surf_count_stats(s, 0, threads);
  if (!s->leaf_merged) surf_count_stats(s, 1, threads); /* (the merge that follows counts it) */
  return merge ? hoct_hsurface_merge(s, err) : HOCT_OK;
}

double surf_now(void) { return now_s(); }

hoct_status hoct_hsurface_build_threads(const hoct_tree *t, double iso, hoct_surface_mode mode,
                                        int merge, int threads, hoct_hsurface **out,
                                        hoct_error *err) {
  if (out) *out = NULL;
  if (mode != HOCT_SURFACE_FULL && mode != HOCT_SURFACE_ADAPTIVE)
    return hoct_fail(err, HOCT_ERR_ARG, "surface encoding: unknown mode %d", (int)mode);
  hoct_hsurface *s;
  hoct_status st = surf_create(t, iso, mode, &s, err);
  if (st != HOCT_OK) return st;
  double t0 = now_s();
  if (mode == HOCT_SURFACE_FULL) st = extract_full(s, t, iso, threads, merge, err);
  else st = surf_adaptive_extract(s, t, NULL, NULL, threads, merge, err);
  if (st == HOCT_OK) st = surf_finish(s, t0, 0, threads, err);
  if (st == HOCT_OK && merge) st = hoct_hsurface_merge_threads(s, threads, err);
  if (st != HOCT_OK) {
    hoct_hsurface_free(s);
    return st;
  }
  *out = s;
  return HOCT_OK;
}

hoct_status hoct_hsurface_build(const hoct_tree *t, double iso, hoct_surface_mode mode,
                                int merge, hoct_hsurface **out, hoct_error *err) {
  return hoct_hsurface_build_threads(t, iso, mode, merge, 1, out, err);
}

hoct_status hoct_hsurface_merge(hoct_hsurface *s, hoct_error *err) {
  return hoct_hsurface_merge_threads(s, 1, err);
}

hoct_status hoct_hsurface_merge_threads(hoct_hsurface *s, int threads, hoct_error *err) {
  if (!s) return hoct_fail(err, HOCT_ERR_ARG, "surface merge: no encoding");
  if (s->merged) return HOCT_OK;
  double t0 = now_s();
  hoct_status st = surf_merge_threads(s, threads, err);
  if (st != HOCT_OK) return st;
  s->merged = 1;
  s->st.merged = 1;
  s->st.seconds_merge = now_s() - t0;
  surf_count_stats(s, 1, threads);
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

/* Polygons out: runs of nodes (in level, list order) rebuilt into buffers of their own, then
 * copied to their places; extracted cells go through the per-(level, case) cache. */
typedef struct prun {
  int level;
  size_t a, b;      /* nodes [a, b) of the level */
  hoct_xpolygon *p; /* up to 4 per node */
  size_t n, off;
  int fail;
} prun;

typedef struct pjob {
  const hoct_hsurface *s;
  prun *runs;
  surf_pcache **cache; /* per worker */
  hoct_xpolygon *out;
} pjob;

static void polys_run(void *ctx, size_t task, int worker) {
  pjob *J = ctx;
  prun *R = &J->runs[task];
  const surf_list *l = &J->s->lv[R->level];
  R->p = malloc((R->b - R->a) * HOCT_SURFACE_MAX_PLANES * sizeof *R->p);
  if (!R->p) {
    R->fail = 1;
    return;
  }
  for (size_t i = R->a; i < R->b; i++) {
    int k = 0;
    if (!surf_polys_cached(J->s, J->cache[worker], R->level, &l->r[i], R->p + R->n, &k)) {
      R->fail = 2;
      return;
    }
    R->n += (size_t)k;
  }
}

static void polys_copy(void *ctx, size_t task, int worker) {
  (void)worker;
  pjob *J = ctx;
  prun *R = &J->runs[task];
  if (R->n) memcpy(J->out + R->off, R->p, R->n * sizeof *R->p);
}

#define POLY_RUN 2048

hoct_status hoct_hsurface_polygons_threads(const hoct_hsurface *s, int threads,
                                           hoct_xpolygon **polys, size_t *n, hoct_error *err) {
  *polys = NULL;
  *n = 0;
  threads = util_par_threads(threads);
  size_t nruns = 0;
  for (int l = 0; l <= s->L; l++) nruns += (s->lv[l].n + POLY_RUN - 1) / POLY_RUN;
  prun *runs = calloc(nruns + 1, sizeof *runs);
  surf_pcache **cache = calloc((size_t)threads, sizeof *cache);
  hoct_status st = HOCT_OK;
  hoct_xpolygon *p = NULL;
  if (!runs || !cache) goto nomem;
  for (int w = 0; w < threads; w++)
    if (!(cache[w] = surf_pcache_new())) goto nomem;
  {
    size_t r = 0;
    for (int l = 0; l <= s->L; l++)
      for (size_t a = 0; a < s->lv[l].n; a += POLY_RUN) {
        runs[r].level = l;
        runs[r].a = a;
        runs[r].b = a + POLY_RUN < s->lv[l].n ? a + POLY_RUN : s->lv[l].n;
        r++;
      }
  }
  if (threads == 1) { /* straight into the result: no run buffers, no copy */
    size_t cap = 0, cnt = 0;
    for (int l = 0; l <= s->L; l++) cap += s->lv[l].n * HOCT_SURFACE_MAX_PLANES;
    p = malloc((cap ? cap : 1) * sizeof *p);
    if (!p) goto nomem;
    for (int l = 0; l <= s->L && st == HOCT_OK; l++)
      for (size_t i = 0; i < s->lv[l].n; i++) {
        int k = 0;
        const surf_rec *rec = &s->lv[l].r[i];
        if (!surf_polys_cached(s, cache[0], l, rec, p + cnt, &k)) {
          st = surf_node_polys(s, l, rec->c, &rec->node, p + cnt, &k, err);
          if (st == HOCT_OK) st = hoct_fail(err, HOCT_ERR_ARG, "surface polygons: a rebuild failed");
          break;
        }
        cnt += (size_t)k;
      }
    if (st != HOCT_OK) {
      free(p);
      goto done;
    }
    *polys = p;
    *n = cnt;
    goto done;
  }
  pjob J = {s, runs, cache, NULL};
  util_par_run(threads, nruns, polys_run, &J);
  size_t total = 0;
  for (size_t r = 0; r < nruns; r++) {
    if (runs[r].fail == 1) goto nomem;
    if (runs[r].fail) {
      /* the general path, for its message */
      const prun *R = &runs[r];
      for (size_t i = R->a; i < R->b && st == HOCT_OK; i++) {
        hoct_xpolygon tmp[HOCT_SURFACE_MAX_PLANES];
        int k = 0;
        const surf_rec *rec = &s->lv[R->level].r[i];
        st = surf_node_polys(s, R->level, rec->c, &rec->node, tmp, &k, err);
      }
      if (st == HOCT_OK) st = hoct_fail(err, HOCT_ERR_ARG, "surface polygons: a rebuild failed");
      goto done;
    }
    runs[r].off = total;
    total += runs[r].n;
  }
  p = malloc((total ? total : 1) * sizeof *p);
  if (!p) goto nomem;
  J.out = p;
  util_par_run(threads, nruns, polys_copy, &J);
  *polys = p;
  *n = total;
  goto done;
nomem:
  st = hoct_fail(err, HOCT_ERR_NOMEM, "surface polygons: out of memory");
done:
  if (runs)
    for (size_t r = 0; r < nruns; r++) free(runs[r].p);
  free(runs);
  if (cache)
    for (int w = 0; w < threads; w++) surf_pcache_free(cache[w]);
  free(cache);
  return st;
}

hoct_status hoct_hsurface_polygons(const hoct_hsurface *s, hoct_xpolygon **polys, size_t *n,
                                   hoct_error *err) {
  return hoct_hsurface_polygons_threads(s, 1, polys, n, err);
}

const hoct_xpolygon *hoct_hsurface_explicit(const hoct_hsurface *s, size_t *n) {
  *n = s->npatches;
  return s->patches;
}

/* ---- the paper's table layout ---------------------------------------------------------- */

typedef struct sbuf {
  char *p;
  size_t n, len;
} sbuf;

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static void sb_printf(sbuf *b, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  size_t room = b->len < b->n ? b->n - b->len : 0;
  int k = vsnprintf(room ? b->p + b->len : NULL, room, fmt, ap);
  va_end(ap);
  if (k > 0) b->len += (size_t)k;
}

size_t hoct_surface_stats_table(const hoct_surface_stats *full, const hoct_surface_stats *adaptive,
                                char *buf, size_t n) {
  sbuf b = {buf, n, 0};
  if (buf && n) buf[0] = 0;
  const hoct_surface_stats *col[2] = {full, adaptive};
  static const char *const name[2] = {"original volume (Table 1)", "compressed volume (Table 2)"};
  sb_printf(&b, "| configuration |");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, " %s, before | after merging |", name[c]);
  sb_printf(&b, "\n|---|");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, "---:|---:|");
  sb_printf(&b, "\n");
  for (int k = HOCT_CONFIG_F; k < HOCT_CONFIG_COUNT; k++) {
    sb_printf(&b, "| %s |", hoct_config_name(k));
    for (int c = 0; c < 2; c++)
      if (col[c]) sb_printf(&b, " %lld | %lld |", (long long)col[c]->nodes_before[k], (long long)col[c]->nodes_after[k]);
    sb_printf(&b, "\n");
  }
  sb_printf(&b, "| terminal surface nodes |");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, " %lld | %lld |", (long long)col[c]->total_before, (long long)col[c]->total_after);
  sb_printf(&b, "\n| polygons (rebuilt patches) |");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, " %lld | %lld |", (long long)col[c]->polygons_before, (long long)col[c]->polygons_after);
  sb_printf(&b, "\n| simplification rate, node count |");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, " | %.1f %% |", 100 * col[c]->rate_nodes);
  sb_printf(&b, "\n| simplification rate, weighted by polygons |");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, " | %.1f %% |", 100 * col[c]->rate_polygons);
  sb_printf(&b, "\n| explicit crack patches (faces) |");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, " %lld (%lld) | |", (long long)col[c]->explicit_polygons, (long long)col[c]->stitched_faces);
  sb_printf(&b, "\n");
  return b.len;
}
