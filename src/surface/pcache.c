/* pcache.c: the rebuild cache of the polygon output, the merge and the mesh: extracted cells
 * per (level, case) and merged nodes in full cubes, rebuilt once at the origin and moved to
 * their place, the same polygons vertex for vertex as rebuilding them (surf_node_polys). One
 * cache per thread; nothing is shared. */
#include <stdlib.h>
#include <string.h>

#include "surface/fastclip.h"
#include "surface/hsurface.h"
#include "util/alloc.h"

/* Rebuilt cells, per (level, case), in the cube at the origin: a cell's surface is its case's
 * moved by 2 s c (adding multiples of w keeps every vertex reduced), so the general test does
 * not rebuild the same few hundred configurations again and again. */
typedef struct pcache {
  int done, n;
  hoct_xpolygon p[HOCT_SURFACE_MAX_PLANES];
} pcache;

/* Rebuilt merged nodes in full cubes, keyed by the node moved to the origin (level,
 * configuration, crease bits, planes), for the polygon export: a scan's merged nodes repeat
 * (cthead at 1500: 35,536 merged nodes above the leaves, 4,289 distinct). The polygons are
 * kept at the origin, their vertices in one growing array; moved back by 2 s c they are the
 * rebuild's, vertex for vertex. */
typedef struct nkey {
  int64_t d[HOCT_SURFACE_MAX_PLANES];
  uint8_t level, config, unions, dir[HOCT_SURFACE_MAX_PLANES];
  int8_t sign[HOCT_SURFACE_MAX_PLANES];
} nkey;

typedef struct nentry {
  nkey k;
  int used, np;
  hoct_plane plane[HOCT_SURFACE_MAX_PLANES];
  uint8_t nv[HOCT_SURFACE_MAX_PLANES];
  size_t voff;
} nentry;

#define NCACHE_SIZE 8192 /* entries; filled to half at most */

typedef struct ncache {
  nentry *e; /* NCACHE_SIZE, allocated on first use */
  size_t n;
  hoct_xpoint *v;
  size_t nv, capv;
} ncache;

struct surf_pcache {
  pcache *cache[SURF_MAX_LEVELS];
  ncache nc;
};

surf_pcache *surf_pcache_new(void) { return util_calloc(1, sizeof(surf_pcache)); }

/* frees what the cache holds, not the cache itself */
static void pcache_clear(surf_pcache *m) {
  for (int l = 0; l < SURF_MAX_LEVELS; l++) free(m->cache[l]);
  free(m->nc.e);
  free(m->nc.v);
}

void surf_pcache_free(surf_pcache *m) {
  if (!m) return;
  pcache_clear(m);
  free(m);
}

static void polys_moved(const hoct_plane *plane, const uint8_t *nv, const hoct_xpoint *const *v,
                        int np, const int64_t lo[3], hoct_xpolygon *out) {
  for (int i = 0; i < np; i++) {
    hoct_xpolygon *o = &out[i];
    o->plane = surf_translate(plane[i], lo);
    o->n = nv[i];
    for (int q = 0; q < nv[i]; q++) {
      for (int a = 0; a < 3; a++) o->v[q].x[a] = v[i][q].x[a] + lo[a] * v[i][q].w;
      o->v[q].w = v[i][q].w;
    }
  }
}

/* a merged node in a full cube through the node cache; 1 done, 0 failed */
static int merged_polys(const hoct_hsurface *s, ncache *nc, int level, const surf_rec *r,
                        const int64_t lo[3], hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES],
                        int *count) {
  const hoct_surface_node *nd = &r->node;
  int np = surf_nplanes(nd->config);
  nkey k;
  memset(&k, 0, sizeof k); /* the padding too: keys compare as bytes */
  k.level = (uint8_t)level, k.config = nd->config, k.unions = nd->unions;
  const int64_t back[3] = {-lo[0], -lo[1], -lo[2]};
  for (int i = 0; i < np; i++) {
    k.d[i] = surf_translate(nd->planes[i], back).d;
    k.dir[i] = nd->planes[i].dir, k.sign[i] = nd->planes[i].sign;
  }
  if (!nc->e && !(nc->e = util_calloc(NCACHE_SIZE, sizeof *nc->e)))
    return surf_node_polys(s, level, r->c, nd, out, count, NULL) == HOCT_OK;
  size_t slot = (size_t)(surf_key_hash(&k, sizeof k) >> 40) & (NCACHE_SIZE - 1);
  while (nc->e[slot].used && memcmp(&nc->e[slot].k, &k, sizeof k))
    slot = (slot + 1) & (NCACHE_SIZE - 1);
  nentry *e = &nc->e[slot];
  const hoct_xpoint *vp[HOCT_SURFACE_MAX_PLANES];
  if (e->used) { /* seen: move it here */
    size_t off = e->voff;
    for (int i = 0; i < e->np; i++) vp[i] = nc->v + off, off += e->nv[i];
    polys_moved(e->plane, e->nv, vp, e->np, lo, out);
    *count = e->np;
    return 1;
  }
  if (surf_node_polys(s, level, r->c, nd, out, count, NULL) != HOCT_OK) return 0;
  size_t need = 0;
  for (int i = 0; i < *count; i++) need += (size_t)out[i].n;
  if (nc->n >= NCACHE_SIZE / 2) return 1; /* full: rebuild from now on */
  if (nc->nv + need > nc->capv) {
    size_t c = nc->capv ? 2 * nc->capv : 4096;
    while (c < nc->nv + need) c *= 2;
    hoct_xpoint *nv = util_realloc(nc->v, c * sizeof *nv);
    if (!nv) return 1;
    nc->v = nv, nc->capv = c;
  }
  e->k = k;
  e->used = 1;
  e->np = *count;
  e->voff = nc->nv;
  for (int i = 0; i < *count; i++) {
    e->plane[i] = surf_translate(out[i].plane, back);
    e->nv[i] = (uint8_t)out[i].n;
    for (int q = 0; q < out[i].n; q++) {
      hoct_xpoint *x = &nc->v[nc->nv++];
      for (int a = 0; a < 3; a++) x->x[a] = out[i].v[q].x[a] - lo[a] * out[i].v[q].w;
      x->w = out[i].v[q].w;
    }
  }
  nc->n++;
  return 1;
}

/* (static inline: the polygon output and the mesh call it once per node through their own
 * entry points) */
static inline int polys_cached(const hoct_hsurface *s, surf_pcache *m, int level,
                               const surf_rec *r, hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES],
                               int *count) {
  int64_t lo[3], hi[3];
  int cube = surf_box(s, level, r->c, lo, hi);
  if (!r->cs && cube && r->node.config != HOCT_CONFIG_NONE && r->node.config < HOCT_CONFIG_COUNT)
    return merged_polys(s, &m->nc, level, r, lo, out, count);
  if (!r->cs || !cube)
    return surf_node_polys(s, level, r->c, &r->node, out, count, NULL) == HOCT_OK;
  if (!m->cache[level] && !(m->cache[level] = util_calloc(256, sizeof(pcache))))
    return surf_node_polys(s, level, r->c, &r->node, out, count, NULL) == HOCT_OK;
  pcache *pc = &m->cache[level][r->cs];
  int64_t sz = (int64_t)1 << (s->L - level);
  if (!pc->done) {
    const int64_t zero[3] = {0, 0, 0};
    hoct_surface_node nd = surf_scaled_node(r->cs, zero, sz);
    if (!surf_fast_rebuild(&nd, zero, sz, pc->p, &pc->n) &&
        hoct_surface_rebuild(&nd, zero, sz, pc->p, &pc->n, NULL) != HOCT_OK)
      return 0;
    pc->done = 1;
  }
  *count = pc->n;
  hoct_plane pl[HOCT_SURFACE_MAX_PLANES];
  uint8_t nv[HOCT_SURFACE_MAX_PLANES];
  const hoct_xpoint *vp[HOCT_SURFACE_MAX_PLANES];
  for (int i = 0; i < pc->n; i++) pl[i] = pc->p[i].plane, nv[i] = (uint8_t)pc->p[i].n, vp[i] = pc->p[i].v;
  polys_moved(pl, nv, vp, pc->n, lo, out); /* lo: doubled box corner */
  return 1;
}

int surf_polys_cached(const hoct_hsurface *s, surf_pcache *m, int level, const surf_rec *r,
                     hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES], int *count) {
  return polys_cached(s, m, level, r, out, count);
}

int surf_node_polys_cached(const hoct_hsurface *s, surf_pcache *m, int level, size_t idx,
                           hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES], int *count) {
  return polys_cached(s, m, level, &s->lv[level].r[idx], out, count);
}

int surf_node_polys_shape(const hoct_hsurface *s, surf_pcache *m, int level, size_t idx,
                          int *count, uint32_t *nvpack) {
  const surf_rec *r = &s->lv[level].r[idx];
  int64_t lo[3], hi[3];
  const hoct_xpolygon *p;
  hoct_xpolygon tmp[HOCT_SURFACE_MAX_PLANES];
  if (r->cs && surf_box(s, level, r->c, lo, hi) &&
      (m->cache[level] || (m->cache[level] = util_calloc(256, sizeof(pcache))))) {
    pcache *pc = &m->cache[level][r->cs];
    if (!pc->done && !polys_cached(s, m, level, r, tmp, count)) return 0;
    *count = pc->n;
    p = pc->p;
  } else {
    if (surf_node_polys(s, level, r->c, &r->node, tmp, count, NULL) != HOCT_OK) return 0;
    p = tmp;
  }
  *nvpack = 0;
  for (int i = 0; i < *count; i++) *nvpack |= (uint32_t)(p[i].n & 31) << (5 * i);
  return 1;
}
