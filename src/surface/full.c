/* full.c: the full-resolution extraction over the decoded volume with min/max culling.
 *
 * Based on: Boada, FGCS 2004, section 3.2; Wilhelms & Van Gelder 1992 (min/max octree
 * culling); research.md 2.3-2.5.
 * Descend from the root, skipping every node whose decoded samples are not crossed (crossed:
 * min < iso <= max, boundary samples included); at level L-1 visit the 8 leaf cells, each
 * crossed cell gives hoct_discmc_cell_node. The cost is the number of crossed nodes, in
 * proportion to the surface. With fusion each group of 8 leaf cells is merged as it is found
 * (merge.c, surf_fuse_group), so that the cells a merge replaces are never stored. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "surface/hsurface.h"
#include "util/alloc.h"
#include "util/par.h"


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
      subtree *nv = util_realloc(*v, nc * sizeof *nv);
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
hoct_status surf_full_extract(hoct_hsurface *s, const hoct_tree *t, int threads, int fuse,
                              hoct_error *err) {
  const double iso = s->iso;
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
    m = util_calloc((size_t)threads, sizeof *m);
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
  kept = util_calloc((size_t)threads, sizeof *kept);
  par = util_calloc((size_t)threads, sizeof *par);
  res = util_calloc(nsub + 1, sizeof *res);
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
  offs = util_malloc(2 * nsub * sizeof *offs);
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
