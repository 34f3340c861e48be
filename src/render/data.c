/* The prepared data: bricks as float texels with their lattice, and the surface polygons
 * clipped exactly into every brick they overlap (hoct/render.h, render_internal.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "render/render_internal.h"
#include "util/alloc.h"
#include "util/util.h"

void hoct_render_opts_init(hoct_render_opts *o) {
  memset(o, 0, sizeof *o);
  o->threads = 1;
}

void hoct_render_data_free(hoct_render_data *d) {
  if (!d) return;
  for (int64_t b = 0; b < d->nbricks; b++) {
    for (int a = 0; a < 3; a++) {
      free(d->bricks[b].pos[a]);
      free(d->bricks[b].lmin[a]);
      free(d->bricks[b].lmax[a]);
    }
    free(d->bricks[b].tex);
    free(d->bricks[b].bmin);
    free(d->bricks[b].bmax);
  }
  free(d->bricks);
  free(d->polys);
  free(d->verts);
  free(d);
}

/* ---- sampling ------------------------------------------------------------------------- */

double render_brick_sample(const render_brick *b, const double p[3]) {
  int i[3];
  double f[3];
  for (int a = 0; a < 3; a++) render_locate(b, a, p[a], &i[a], &f[a]);
  size_t sx = 1, sy = (size_t)b->n[0], sz = (size_t)b->n[0] * (size_t)b->n[1];
  const float *t = b->tex + i[0] + sy * (size_t)i[1] + sz * (size_t)i[2];
  double c00 = t[0] + f[0] * (t[sx] - t[0]);
  double c10 = t[sy] + f[0] * (t[sy + sx] - t[sy]);
  double c01 = t[sz] + f[0] * (t[sz + sx] - t[sz]);
  double c11 = t[sz + sy] + f[0] * (t[sz + sy + sx] - t[sz + sy]);
  double c0 = c00 + f[1] * (c10 - c00), c1 = c01 + f[1] * (c11 - c01);
  return c0 + f[2] * (c1 - c0);
}

/* central difference at texel (i, j, k) along axis a, over the neighbours' own positions */
static inline double texel_diff(const render_brick *b, int i, int j, int k, int a) {
  int c[3] = {i, j, k}, lo[3] = {i, j, k}, hi[3] = {i, j, k};
  if (c[a] > 0) lo[a]--;
  if (c[a] < b->n[a] - 1) hi[a]++;
  double w = b->pos[a][hi[a]] - b->pos[a][lo[a]];
  if (!(w > 0)) return 0;
  size_t sy = (size_t)b->n[0], sz = sy * (size_t)b->n[1];
  double vh = b->tex[(size_t)hi[0] + sy * (size_t)hi[1] + sz * (size_t)hi[2]];
  double vl = b->tex[(size_t)lo[0] + sy * (size_t)lo[1] + sz * (size_t)lo[2]];
  return (vh - vl) / w;
}

double render_brick_sample_layer(const render_brick *b, int a, int ti, const double p[3]) {
  int i[3];
  double f[3];
  for (int c = 0; c < 3; c++)
    if (c != a) render_locate(b, c, p[c], &i[c], &f[c]);
  i[a] = ti, f[a] = 0;
  int u = a == 0 ? 1 : 0, v = a == 2 ? 1 : 2; /* the two other axes */
  size_t st[3] = {1, (size_t)b->n[0], (size_t)b->n[0] * (size_t)b->n[1]};
  const float *t = b->tex + (size_t)i[0] + st[1] * (size_t)i[1] + st[2] * (size_t)i[2];
  size_t su = st[u], sv = st[v];
  double c0 = t[0] + f[u] * (t[su] - t[0]);
  double c1 = t[sv] + f[u] * (t[sv + su] - t[sv]);
  return c0 + f[v] * (c1 - c0);
}

void render_brick_gradient(const render_brick *b, const double p[3], double g[3]) {
  /* the texels' central differences, interpolated trilinearly: smooth across cells, where
   * the trilinear field's own gradient jumps (and shows the cells as terraces) */
  int i[3];
  double f[3];
  for (int a = 0; a < 3; a++) render_locate(b, a, p[a], &i[a], &f[a]);
  g[0] = g[1] = g[2] = 0;
  for (int c = 0; c < 8; c++) {
    int ci = i[0] + (c & 1), cj = i[1] + ((c >> 1) & 1), ck = i[2] + ((c >> 2) & 1);
    double w = ((c & 1) ? f[0] : 1 - f[0]) * ((c & 2) ? f[1] : 1 - f[1]) *
               ((c & 4) ? f[2] : 1 - f[2]);
    if (w == 0) continue;
    for (int a = 0; a < 3; a++) g[a] += w * texel_diff(b, ci, cj, ck, a);
  }
}

/* ---- blocks for empty-space skipping ----------------------------------------------------- */

/* Per axis, the texels t in [lo, hi] whose positions lie in the brick's box: the only ones a
 * volume sample reads (samples lie in the box, and render_locate gives a texel outside it
 * weight 0; a border clamped onto the box's face is inside). The border texels beyond the box
 * are there for the gradient, so they stay out of the value ranges that decide what is clear:
 * a one-cell brick of air beside the skin would otherwise be drawn for its borders' sake. */
static void in_box_texels(const render_brick *b, int lo[3], int hi[3]) {
  for (int a = 0; a < 3; a++) {
    lo[a] = 0, hi[a] = b->n[a] - 1;
    while (lo[a] < hi[a] && b->pos[a][lo[a]] < (double)b->box[a]) lo[a]++;
    while (hi[a] > lo[a] && b->pos[a][hi[a]] > (double)b->box[a + 3]) hi[a]--;
  }
}

/* the cells of the uniform lattice, per axis (render_locate's fast path) */
static void uniform_cells(render_brick *b) {
  for (int a = 0; a < 3; a++) {
    b->ulo[a] = 1, b->uhi[a] = 0; /* none */
    for (int t = 0; t + 1 < b->n[a]; t++) {
      double x = (double)b->box[a] + (double)(t - b->border) * (double)b->stride;
      if (b->pos[a][t] != x || b->pos[a][t + 1] != x + (double)b->stride) continue;
      if (b->ulo[a] > b->uhi[a]) b->ulo[a] = t;
      else if (t != b->uhi[a] + 1) break; /* one run: the first */
      b->uhi[a] = t;
    }
  }
}

static int block_ranges(render_brick *b) {
  uniform_cells(b);
  size_t nb = 1;
  for (int a = 0; a < 3; a++) {
    b->nblk[a] = (b->n[a] - 1 + RENDER_BLOCK - 1) / RENDER_BLOCK;
    nb *= (size_t)b->nblk[a];
  }
  b->bmin = util_malloc(sizeof(float) * nb);
  b->bmax = util_malloc(sizeof(float) * nb);
  if (!b->bmin || !b->bmax) return 0;
  size_t sy = (size_t)b->n[0], sz = sy * (size_t)b->n[1], q = 0;
  int in_lo[3], in_hi[3];
  in_box_texels(b, in_lo, in_hi);
  for (int K = 0; K < b->nblk[2]; K++)
    for (int J = 0; J < b->nblk[1]; J++)
      for (int I = 0; I < b->nblk[0]; I++, q++) {
        int lo[3] = {I * RENDER_BLOCK, J * RENDER_BLOCK, K * RENDER_BLOCK}, hi[3];
        for (int a = 0; a < 3; a++) {
          hi[a] = lo[a] + RENDER_BLOCK;
          if (hi[a] > b->n[a] - 1) hi[a] = b->n[a] - 1;
          /* only the texels a sample can read (an empty block is clear) */
          if (lo[a] < in_lo[a]) lo[a] = in_lo[a];
          if (hi[a] > in_hi[a]) hi[a] = in_hi[a];
        }
        float mn = INFINITY, mx = -INFINITY;
        for (int k = lo[2]; k <= hi[2]; k++)
          for (int j = lo[1]; j <= hi[1]; j++) {
            const float *t = b->tex + (size_t)k * sz + (size_t)j * sy;
            for (int i = lo[0]; i <= hi[0]; i++) {
              if (t[i] < mn) mn = t[i];
              if (t[i] > mx) mx = t[i];
            }
          }
        b->bmin[q] = mn, b->bmax[q] = mx;
      }
  return 1;
}

/* ---- the cut nodes by (level, i, j, k) --------------------------------------------------- */

typedef struct map {
  uint64_t *key;
  int64_t *val;
  size_t mask;
} map;

static uint64_t node_key(int level, const int64_t c[3]) {
  /* coordinates at a level are below 2^level: three fields of level bits under a marker bit
   * (level <= 20: 61 bits) */
  return ((uint64_t)1 << (3 * level)) | ((uint64_t)c[0] << (2 * level)) |
         ((uint64_t)c[1] << level) | (uint64_t)c[2];
}

static size_t hash64(uint64_t k) {
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdULL;
  k ^= k >> 33;
  return (size_t)k;
}

static int64_t map_get(const map *m, uint64_t k) {
  for (size_t h = hash64(k) & m->mask;; h = (h + 1) & m->mask) {
    if (m->key[h] == k) return m->val[h];
    if (!m->key[h]) return -1;
  }
}

/* ---- polygons into bricks --------------------------------------------------------------- */

typedef struct builder {
  const hoct_render_data *d;
  const hoct_cut *cut;
  map m;
  int64_t vdims[3];
  /* per brick growable lists of clipped polygons */
  hoct_xpolygon **lists;
  size_t *count, *cap;
  int nomem;
} builder;

static void add_to_brick(builder *bd, int64_t b, const hoct_xpolygon *p) {
  const hoct_cut_node *n = &bd->cut->nodes[b];
  int64_t lo[3], hi[3];
  for (int a = 0; a < 3; a++) lo[a] = 2 * n->box[a], hi[a] = 2 * n->box[a + 3];
  hoct_xpolygon q;
  if (hoct_xpolygon_clip_aabb(p, lo, hi, &q) != 1 || q.n < 3) return;
  /* a piece lying in the brick's low face belongs to the neighbour below (whose high face
   * it is), so that it is drawn once */
  for (int a = 0; a < 3; a++) {
    if (n->box[a] == 0) continue;
    int all = 1;
    for (int k = 0; k < q.n && all; k++)
      if (q.v[k].x[a] != lo[a] * q.v[k].w) all = 0;
    if (all) return;
  }
  if (bd->count[b] == bd->cap[b]) {
    size_t nc = bd->cap[b] ? 2 * bd->cap[b] : 16;
    hoct_xpolygon *t = util_realloc(bd->lists[b], nc * sizeof *t);
    if (!t) { bd->nomem = 1; return; }
    bd->lists[b] = t, bd->cap[b] = nc;
  }
  bd->lists[b][bd->count[b]++] = q;
}

static void descend(builder *bd, int level, const int64_t c[3], const double plo[3],
                    const double phi[3], const hoct_xpolygon *p) {
  int depth = bd->d->depth;
  int64_t size = (int64_t)1 << (depth - level);
  for (int a = 0; a < 3; a++) {
    int64_t lo = c[a] * size, hi = lo + size;
    if (lo > bd->vdims[a] - 1) return;
    if (hi > bd->vdims[a] - 1) hi = bd->vdims[a] - 1;
    if ((double)lo > phi[a] || (double)hi < plo[a]) return;
  }
  int64_t b = map_get(&bd->m, node_key(level, c));
  if (b >= 0) {
    add_to_brick(bd, b, p);
    return;
  }
  if (level >= depth) return;
  for (int ch = 0; ch < 8; ch++) {
    int64_t cc[3] = {2 * c[0] + (ch & 1), 2 * c[1] + ((ch >> 1) & 1), 2 * c[2] + ((ch >> 2) & 1)};
    descend(bd, level + 1, cc, plo, phi, p);
  }
}

static int invert3(const double m[3][3], double r[3][3]) {
  double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
               m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  if (!(fabs(det) > 0) || !isfinite(det)) return 0;
  r[0][0] = (m[1][1] * m[2][2] - m[1][2] * m[2][1]) / det;
  r[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) / det;
  r[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) / det;
  r[1][0] = (m[1][2] * m[2][0] - m[1][0] * m[2][2]) / det;
  r[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) / det;
  r[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) / det;
  r[2][0] = (m[1][0] * m[2][1] - m[1][1] * m[2][0]) / det;
  r[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) / det;
  r[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / det;
  return 1;
}

static hoct_status prepare(const hoct_tree *t, const hoct_cut *cut, const hoct_bricks *bricks,
                           const hoct_xpolygon *polys, size_t npolys, hoct_render_data **out,
                           hoct_error *err) {
  *out = NULL;
  if (!t || !cut || !bricks)
    return hoct_fail(err, HOCT_ERR_ARG, "render: a tree, its cut and its bricks are required");
  if (bricks->count != cut->count)
    return hoct_fail(err, HOCT_ERR_ARG, "render: %lld bricks for a cut of %lld nodes",
                     (long long)bricks->count, (long long)cut->count);
  const hoct_volume *vol = hoct_tree_volume(t);
  int depth;
  double u;
  int64_t dims[3];
  hoct_tree_shape(t, dims, &depth, &u);
  if (depth > 20)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "render: depth %d (at most 20)", depth);
  if (cut->depth != depth)
    return hoct_fail(err, HOCT_ERR_ARG, "render: the cut's depth %d is not the tree's %d",
                     cut->depth, depth);
  hoct_render_data *d = util_calloc(1, sizeof *d);
  if (!d) return hoct_fail(err, HOCT_ERR_NOMEM, "render: out of memory");
  memcpy(d->dims, dims, sizeof dims);
  d->depth = depth;
  d->min_spacing = INFINITY;
  for (int r = 0; r < 3; r++) {
    d->origin[r] = vol->origin[r];
    for (int c = 0; c < 3; c++) d->m[r][c] = vol->direction[r][c] * vol->spacing[c];
    if (vol->spacing[r] < d->min_spacing) d->min_spacing = vol->spacing[r];
  }
  if (!invert3(d->m, d->minv)) {
    free(d);
    return hoct_fail(err, HOCT_ERR_ARG, "render: the volume's direction matrix is singular");
  }
  hoct_volume_range(vol, &d->vmin, &d->vmax);
  hoct_status st = HOCT_OK;
  d->bricks = util_calloc((size_t)(cut->count ? cut->count : 1), sizeof *d->bricks);
  if (!d->bricks) goto nomem;
  d->nbricks = cut->count;
  d->texture_bytes = cut->bytes;
  for (int64_t b = 0; b < cut->count; b++) {
    const hoct_cut_node *n = &cut->nodes[b];
    const hoct_volume *bv = bricks->brick[b];
    render_brick *rb = &d->bricks[b];
    rb->level = n->level;
    rb->ijk[0] = n->i, rb->ijk[1] = n->j, rb->ijk[2] = n->k;
    memcpy(rb->box, n->box, sizeof rb->box);
    rb->stride = n->stride;
    rb->border = cut->border;
    rb->inv_stride = 1.0 / (double)n->stride;
    for (int a = 0; a < 3; a++) {
      if (bv->dims[a] != n->texels[a] || n->texels[a] < 2 + 2 * cut->border ||
          n->texels[a] > (1 << 20)) {
        st = hoct_fail(err, HOCT_ERR_ARG, "render: brick %lld: %lld texels on axis %c, the cut "
                       "says %lld", (long long)b, (long long)bv->dims[a], "xyz"[a],
                       (long long)n->texels[a]);
        goto fail;
      }
      rb->n[a] = (int)n->texels[a];
      rb->pos[a] = util_malloc(sizeof(double) * (size_t)rb->n[a]);
      if (!rb->pos[a]) goto nomem;
      for (int ti = 0; ti < rb->n[a]; ti++)
        rb->pos[a][ti] = (double)hoct_cut_texel_position(n, cut->border, dims, a, ti);
      if (rb->pos[a][cut->border] != (double)n->box[a] ||
          rb->pos[a][rb->n[a] - 1 - cut->border] != (double)n->box[a + 3]) {
        st = hoct_fail(err, HOCT_ERR_ARG, "render: brick %lld: texels do not span the node's box "
                       "on axis %c", (long long)b, "xyz"[a]);
        goto fail;
      }
    }
    size_t cnt = (size_t)rb->n[0] * (size_t)rb->n[1] * (size_t)rb->n[2];
    rb->tex = util_malloc(sizeof(float) * cnt);
    if (!rb->tex) goto nomem;
    for (int a = 0; a < 3; a++) {
      rb->lmin[a] = util_malloc(sizeof(float) * (size_t)rb->n[a]);
      rb->lmax[a] = util_malloc(sizeof(float) * (size_t)rb->n[a]);
      if (!rb->lmin[a] || !rb->lmax[a]) goto nomem;
      for (int t = 0; t < rb->n[a]; t++) rb->lmin[a][t] = INFINITY, rb->lmax[a][t] = -INFINITY;
    }
    float lo = INFINITY, hi = -INFINITY;
    size_t q = 0;
    int in_lo[3], in_hi[3];
    in_box_texels(rb, in_lo, in_hi);
    for (int k = 0; k < rb->n[2]; k++)
      for (int j = 0; j < rb->n[1]; j++)
        for (int i = 0; i < rb->n[0]; i++, q++) {
          float v = (float)hoct_volume_get(bv, i, j, k);
          rb->tex[q] = v;
          /* the ranges over the texels a sample reads (in_box_texels) */
          if (i < in_lo[0] || i > in_hi[0] || j < in_lo[1] || j > in_hi[1] || k < in_lo[2] ||
              k > in_hi[2])
            continue;
          if (v < lo) lo = v;
          if (v > hi) hi = v;
          int c[3] = {i, j, k};
          for (int a = 0; a < 3; a++) {
            if (v < rb->lmin[a][c[a]]) rb->lmin[a][c[a]] = v;
            if (v > rb->lmax[a][c[a]]) rb->lmax[a][c[a]] = v;
          }
        }
    rb->vmin = lo, rb->vmax = hi;
    if (!block_ranges(rb)) goto nomem;
  }
  /* polygons */
  d->surface_polygons = (int64_t)npolys;
  if (npolys && cut->count) {
    builder bd;
    memset(&bd, 0, sizeof bd);
    bd.d = d, bd.cut = cut;
    memcpy(bd.vdims, dims, sizeof dims);
    size_t cap = 1;
    while (cap < 2 * (size_t)cut->count) cap <<= 1;
    bd.m.key = util_calloc(cap, sizeof(uint64_t));
    bd.m.val = util_calloc(cap, sizeof(int64_t));
    bd.m.mask = cap - 1;
    bd.lists = util_calloc((size_t)cut->count, sizeof *bd.lists);
    bd.count = util_calloc((size_t)cut->count, sizeof(size_t));
    bd.cap = util_calloc((size_t)cut->count, sizeof(size_t));
    if (!bd.m.key || !bd.m.val || !bd.lists || !bd.count || !bd.cap) bd.nomem = 1;
    for (int64_t b = 0; b < cut->count && !bd.nomem; b++) {
      const hoct_cut_node *n = &cut->nodes[b];
      int64_t c[3] = {n->i, n->j, n->k};
      uint64_t k = node_key(n->level, c);
      size_t h = hash64(k) & bd.m.mask;
      while (bd.m.key[h]) h = (h + 1) & bd.m.mask;
      bd.m.key[h] = k, bd.m.val[h] = b;
    }
    for (size_t i = 0; i < npolys && !bd.nomem; i++) {
      const hoct_xpolygon *p = &polys[i];
      if (p->n < 3 || p->n > HOCT_XPOLYGON_MAX) continue;
      double plo[3] = {INFINITY, INFINITY, INFINITY}, phi[3] = {-INFINITY, -INFINITY, -INFINITY};
      for (int k = 0; k < p->n; k++)
        for (int a = 0; a < 3; a++) {
          double x = (double)p->v[k].x[a] / (2.0 * (double)p->v[k].w);
          if (x < plo[a]) plo[a] = x;
          if (x > phi[a]) phi[a] = x;
        }
      int64_t root[3] = {0, 0, 0};
      descend(&bd, 0, root, plo, phi, p);
    }
    size_t total = 0, tv = 0;
    for (int64_t b = 0; b < cut->count && !bd.nomem; b++) {
      total += bd.count[b];
      for (size_t q = 0; q < bd.count[b]; q++) tv += (size_t)bd.lists[b][q].n;
    }
    if (!bd.nomem && tv > UINT32_MAX) bd.nomem = 1;
    if (!bd.nomem) {
      d->polys = util_malloc(sizeof *d->polys * (total ? total : 1));
      d->verts = util_malloc(sizeof *d->verts * (tv ? tv : 1));
      if (!d->polys || !d->verts) bd.nomem = 1;
    }
    size_t pi = 0, vi = 0;
    for (int64_t b = 0; b < cut->count && !bd.nomem; b++) {
      d->bricks[b].poly0 = pi;
      d->bricks[b].npoly = bd.count[b];
      for (size_t q = 0; q < bd.count[b]; q++) {
        const hoct_xpolygon *p = &bd.lists[b][q];
        render_poly *rp = &d->polys[pi++];
        rp->v0 = (uint32_t)vi;
        rp->n = (uint8_t)p->n;
        for (int k = 0; k < p->n; k++, vi++)
          for (int a = 0; a < 3; a++)
            d->verts[vi][a] = (double)p->v[k].x[a] / (2.0 * (double)p->v[k].w);
        int uvec[3];
        hoct_dir_vector(p->plane.dir, uvec);
        double len = sqrt((double)(uvec[0] * uvec[0] + uvec[1] * uvec[1] + uvec[2] * uvec[2]));
        for (int a = 0; a < 3; a++) rp->normal[a] = p->plane.sign * uvec[a] / len;
        rp->offset = p->plane.sign * (double)p->plane.d / (2.0 * len);
      }
    }
    d->npolys = pi, d->nverts = vi;
    for (int64_t b = 0; b < cut->count; b++)
      if (bd.lists) free(bd.lists[b]);
    free(bd.lists);
    free(bd.count);
    free(bd.cap);
    free(bd.m.key);
    free(bd.m.val);
    if (bd.nomem) goto nomem;
  }
  *out = d;
  return HOCT_OK;
nomem:
  st = hoct_fail(err, HOCT_ERR_NOMEM, "render: out of memory preparing %lld bricks",
                 (long long)cut->count);
fail:
  hoct_render_data_free(d);
  return st;
}

hoct_status hoct_render_prepare_polygons(const hoct_tree *t, const hoct_cut *cut,
                                         const hoct_bricks *bricks, const hoct_xpolygon *polys,
                                         size_t npolys, const hoct_render_opts *o,
                                         hoct_render_data **out, hoct_error *err) {
  (void)o;
  return prepare(t, cut, bricks, polys, npolys, out, err);
}

hoct_status hoct_render_prepare(const hoct_tree *t, const hoct_cut *cut, const hoct_bricks *bricks,
                                const hoct_hsurface *s, const hoct_render_opts *o,
                                hoct_render_data **out, hoct_error *err) {
  *out = NULL;
  if (!s) return prepare(t, cut, bricks, NULL, 0, out, err);
  hoct_surface_opts so;
  hoct_surface_opts_init(&so);
  so.threads = o ? o->threads : 1;
  hoct_xpolygon *polys = NULL;
  size_t n = 0;
  hoct_status st = hoct_hsurface_polygons(s, &so, &polys, &n, err);
  if (st) return st;
  st = prepare(t, cut, bricks, polys, n, out, err);
  free(polys);
  return st;
}
