/* from_surface.c: the mesh of a surface encoding without the array of all its polygons.
 *
 * hoct_hsurface_polygons gives one hoct_xpolygon (about 530 bytes, room for 16 vertices)
 * per rebuilt patch: 130 MB for the CT head's skull, and writing fresh memory costs a page
 * fault per 4 KiB, about as much as the whole mesh build on the developers' machine. Here the
 * mesh stage takes its polygons a window of nodes at a time (mesh_source): each task of a
 * window rebuilds a run of nodes into a compact buffer of its own (only the vertices used),
 * reused from window to window, and the build reads the buffers in order. So every node is
 * rebuilt once, and the polygons, their order and the mesh are those of
 * hoct_hsurface_polygons (the nodes' polygons, then the crack patches). */
#include <stdlib.h>
#include <string.h>

#include "mesh/mesh_internal.h"
#include "surface/surface_internal.h"
#include "util/par.h"

/* one task's rebuilt polygons */
typedef struct fbuf {
  hoct_plane *plane;
  uint8_t *nv;
  hoct_xpoint *pts;
  uint64_t *vk;    /* mesh_vkey of each point */
  size_t n, cap, npts, ptcap;
  size_t nchecked; /* leading polygons that passed mesh_family_ok */
  int fail; /* 1 out of memory, 2 a rebuild failed */
} fbuf;

#define FILL_RUN 1024 /* nodes per task */
#define FILL_TASKS 8  /* tasks per window */

typedef struct fsrc {
  const hoct_hsurface *s;
  int depth;
  size_t nnodes, next; /* nodes, the first node of the next window */
  size_t *lofs;        /* first node of each level (flattened), depth + 2 */
  surf_pcache **cache;  /* per worker */
  int threads, explicit_done;
  /* two sets of buffers, alternating: the build reads one window's while the next is made */
  fbuf buf[2][FILL_TASKS];
  mesh_chunk chunk[2][FILL_TASKS];
  int cur;             /* the set being filled */
  size_t a;            /* the window's first node */
  void (*side)(void *); /* the build's job for this call (task 0), or NULL */
  void *side_ctx;
} fsrc;

static int fbuf_room(fbuf *b, int npolys, int npts) {
  if (b->n + (size_t)npolys > b->cap) {
    size_t nc = b->cap ? 2 * b->cap : 2048;
    while (nc < b->n + (size_t)npolys) nc *= 2;
    hoct_plane *pl = util_big_realloc(b->plane, b->cap * sizeof *pl, nc * sizeof *pl);
    if (pl) b->plane = pl;
    uint8_t *nv = util_big_realloc(b->nv, b->cap, nc);
    if (nv) b->nv = nv;
    if (!pl || !nv) return 0;
    b->cap = nc;
  }
  if (b->npts + (size_t)npts > b->ptcap) {
    size_t nc = b->ptcap ? 2 * b->ptcap : 8192;
    while (nc < b->npts + (size_t)npts) nc *= 2;
    hoct_xpoint *p = util_big_realloc(b->pts, b->ptcap * sizeof *p, nc * sizeof *p);
    if (p) b->pts = p;
    uint64_t *vk = util_big_realloc(b->vk, b->ptcap * sizeof *vk, nc * sizeof *vk);
    if (vk) b->vk = vk;
    if (!p || !vk) return 0;
    b->ptcap = nc;
  }
  return 1;
}

static void fill_task(void *ctx, size_t task, int worker) {
  fsrc *F = ctx;
  fbuf *b = &F->buf[F->cur][task];
  b->n = b->npts = b->nchecked = 0;
  b->fail = 0;
  size_t k0 = F->a + task * FILL_RUN, k1 = k0 + FILL_RUN < F->nnodes ? k0 + FILL_RUN : F->nnodes;
  int l = 0;
  for (size_t k = k0; k < k1; k++) {
    while (F->lofs[l + 1] <= k) l++;
    hoct_xpolygon tmp[HOCT_SURFACE_MAX_PLANES];
    int n = 0;
    if (!surf_node_polys_cached(F->s, F->cache[worker], l, k - F->lofs[l], tmp, &n)) {
      b->fail = 2;
      return;
    }
    int np = 0;
    for (int i = 0; i < n; i++) np += tmp[i].n > 0 ? tmp[i].n : 0;
    if (!fbuf_room(b, n, np)) {
      b->fail = 1;
      return;
    }
    for (int i = 0; i < n; i++) {
      int nv = tmp[i].n < 0 ? 0 : tmp[i].n > HOCT_XPOLYGON_MAX ? HOCT_XPOLYGON_MAX : tmp[i].n;
      /* the build's checks and vertex keys here, on the pool, for the polygons before the
         first that fails (the build then checks that one and the rest itself) */
      if (b->nchecked == b->n && mesh_family_ok(&tmp[i].plane, tmp[i].n, tmp[i].v)) b->nchecked++;
      for (int j = 0; j < nv; j++) b->vk[b->npts + (size_t)j] = mesh_vkey(&tmp[i].v[j]);
      b->plane[b->n] = tmp[i].plane;
      /* the build rejects a count outside 3 .. HOCT_XPOLYGON_MAX, naming the polygon */
      b->nv[b->n++] = (uint8_t)(tmp[i].n < 0 || tmp[i].n > 255 ? 255 : tmp[i].n);
      memcpy(b->pts + b->npts, tmp[i].v, (size_t)nv * sizeof *tmp[i].v);
      b->npts += (size_t)nv;
    }
  }
}

/* a window's tasks: the build's side job first (claimed first, so the fill tasks run beside
 * it on the other threads), then the fills */
static void window_task(void *ctx, size_t task, int worker) {
  fsrc *F = ctx;
  if (F->side) {
    if (task == 0) {
      F->side(F->side_ctx);
      return;
    }
    task--;
  }
  fill_task(F, task, worker);
}

static hoct_status fsrc_next(void *ctx, util_par_pool *pool, const mesh_chunk **chunks,
                             size_t *nchunks, void (*side)(void *), void *side_ctx,
                             hoct_error *err) {
  fsrc *F = ctx;
  *nchunks = 0;
  if (F->next >= F->nnodes) {
    if (side) side(side_ctx);
    if (F->explicit_done) return HOCT_OK;
    F->explicit_done = 1;
    size_t ne = 0;
    const hoct_xpolygon *ex = hoct_hsurface_explicit(F->s, &ne);
    if (!ne) return HOCT_OK;
    mesh_chunk *c = &F->chunk[F->cur][0];
    memset(c, 0, sizeof *c);
    c->n = ne;
    c->polys = ex;
    *chunks = c;
    *nchunks = 1;
    return HOCT_OK;
  }
  if (!F->cache) { /* one polygon cache per worker of the build's pool */
    F->threads = util_par_pool_threads(pool);
    F->cache = util_big_calloc((size_t)F->threads, sizeof *F->cache);
    if (!F->cache) return hoct_fail(err, HOCT_ERR_NOMEM, "mesh: out of memory");
    for (int w = 0; w < F->threads; w++)
      if (!(F->cache[w] = surf_pcache_new())) return hoct_fail(err, HOCT_ERR_NOMEM, "mesh: out of memory");
  }
  F->a = F->next;
  size_t left = F->nnodes - F->a, ntasks = (left + FILL_RUN - 1) / FILL_RUN;
  if (ntasks > FILL_TASKS) ntasks = FILL_TASKS;
  F->next = F->a + ntasks * FILL_RUN < F->nnodes ? F->a + ntasks * FILL_RUN : F->nnodes;
  F->side = side;
  F->side_ctx = side_ctx;
  util_par_pool_run(pool, ntasks + (side != NULL), window_task, F);
  F->side = NULL;
  fbuf *buf = F->buf[F->cur];
  mesh_chunk *ch = F->chunk[F->cur];
  for (size_t t = 0; t < ntasks; t++) {
    if (buf[t].fail == 1) return hoct_fail(err, HOCT_ERR_NOMEM, "mesh: out of memory");
    if (buf[t].fail) return hoct_fail(err, HOCT_ERR_ARG, "surface polygons: a rebuild failed");
    mesh_chunk *c = &ch[t];
    memset(c, 0, sizeof *c);
    c->n = buf[t].n;
    c->plane = buf[t].plane;
    c->nv = buf[t].nv;
    c->pts = buf[t].pts;
    c->nchecked = buf[t].nchecked;
    c->vk = buf[t].vk;
  }
  *chunks = ch;
  *nchunks = ntasks;
  F->cur ^= 1;
  return HOCT_OK;
}

hoct_status hoct_mesh_build_hsurface(const hoct_hsurface *s, const hoct_mesh_opts *opts,
                                     hoct_mesh **out, hoct_error *err) {
  *out = NULL;
  fsrc F;
  memset(&F, 0, sizeof F);
  F.s = s;
  F.depth = hoct_hsurface_depth(s);
  hoct_status st = HOCT_OK;
  F.lofs = util_big_alloc(((size_t)F.depth + 2) * sizeof *F.lofs);
  if (!F.lofs) return hoct_fail(err, HOCT_ERR_NOMEM, "mesh: out of memory");
  for (int l = 0; l <= F.depth; l++) F.lofs[l] = F.nnodes, F.nnodes += hoct_hsurface_count(s, l);
  F.lofs[F.depth + 1] = F.nnodes;
  size_t ne = 0, nev = 0;
  const hoct_xpolygon *ex = hoct_hsurface_explicit(s, &ne);
  for (size_t i = 0; i < ne; i++) {
    if (ex[i].n < 3 || ex[i].n > HOCT_XPOLYGON_MAX) {
      /* numbered after the nodes' polygons, which are counted for the message only */
      size_t before = 0;
      surf_pcache *c = surf_pcache_new();
      for (int l = 0; c && l <= F.depth; l++)
        for (size_t k = 0; k < hoct_hsurface_count(s, l); k++) {
          int n = 0;
          uint32_t pack = 0;
          if (surf_node_polys_shape(s, c, l, k, &n, &pack)) before += (size_t)n;
        }
      surf_pcache_free(c);
      free(F.lofs);
      return hoct_fail(err, HOCT_ERR_ARG, "mesh: polygon %zu has %d vertices", before + i,
                       ex[i].n);
    }
    nev += (size_t)ex[i].n;
  }
  /* sizing only: a node gives about one polygon of four or five vertices */
  mesh_source src = {F.nnodes + ne, 5 * F.nnodes + nev, fsrc_next, &F};
  st = mesh_build_source(&src, NULL, 0, opts, out, err);
  if (F.cache)
    for (int w = 0; w < F.threads; w++) surf_pcache_free(F.cache[w]);
  free(F.cache);
  for (int b = 0; b < 2; b++)
    for (int t = 0; t < FILL_TASKS; t++)
      free(F.buf[b][t].plane), free(F.buf[b][t].nv), free(F.buf[b][t].pts), free(F.buf[b][t].vk);
  free(F.lofs);
  return st;
}
