/* Texture bricks of a cut: decoded samples on each node's lattice, borders, seams.
 *
 * ALGO BRICKS
 *  1. Bricks are built in order of decreasing stride (coarsest first), so that when a brick
 *     needs a coarser neighbour's values, that neighbour is final.
 *  2. Every texel starts as the decoded sample at its position (the lattice inside the node,
 *     clamped to the node box at the far side and to the volume outside it).
 *  3. Shell texels (the node box's faces and the border layers) are points that other cut
 *     nodes may also contain. For each, the cut nodes holding one of the (up to 8) leaf cells
 *     around the point are looked up; when the coarsest of them has a larger stride than this
 *     brick, the texel becomes that node's interpolation at the point: the shared routine
 *     (hoct_interp_*) over the cell of its lattice that holds the point, with its final
 *     texels as corners. Otherwise the decoded sample stays: it is also every finer or
 *     equal-stride neighbour's texel there, so equal strides meet exactly.
 *  4. seam = the largest change step 3 made to a face texel (inside the node box).
 * Reads: the lattice samples of the cut's nodes and the shell values of coarser neighbours;
 * nothing else of the volume.
 */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "cut_internal.h"
#include "tree/interp.h"
#include "util.h"

int64_t hoct_cut_texel_position(const hoct_cut_node *n, int border, const int64_t dims[3],
                                int a, int64_t ti) {
  int64_t t = ti - border, x0 = n->box[a], x1 = n->box[a + 3], sp = n->stride;
  int64_t tin = hoct_cut_lattice(x0, x1, sp);
  if (t < 0) {
    int64_t x = x0 + t * sp;
    return x < 0 ? 0 : x;
  }
  if (t <= tin - 1) {
    int64_t x = x0 + t * sp;
    return x < x1 ? x : x1;
  }
  int64_t x = x1 + (t - (tin - 1)) * sp;
  return x < dims[a] - 1 ? x : dims[a] - 1;
}

/* ---- cut lookup: (level, node) -> cut index, open addressing ------------------------- */

typedef struct cmap {
  uint64_t *key; /* level << 58 | linear index, + 1; 0 = empty */
  int64_t *val;
  uint64_t mask;
} cmap;

static uint64_t mix(uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ULL;
  return x ^ (x >> 33);
}

static uint64_t ckey(const hoct_cut_ctx *c, int l, int64_t i, int64_t j, int64_t k) {
  return ((uint64_t)l << 58 | (uint64_t)(i + c->ln[l][0] * (j + c->ln[l][1] * k))) + 1;
}

static int64_t cmap_get(const cmap *m, uint64_t key) {
  for (uint64_t h = mix(key) & m->mask;; h = (h + 1) & m->mask) {
    if (m->key[h] == key) return m->val[h];
    if (!m->key[h]) return -1;
  }
}

static void cmap_put(cmap *m, uint64_t key, int64_t v) {
  uint64_t h = mix(key) & m->mask;
  while (m->key[h]) h = (h + 1) & m->mask;
  m->key[h] = key;
  m->val[h] = v;
}

typedef struct bctx {
  hoct_cut_ctx c;
  const hoct_cut *cut;
  const hoct_volume *dec;
  hoct_bricks *out;
  cmap map;
  int64_t cache[4]; /* recent lookups */
  int cbits;
  int64_t *nb, nbcap; /* coarser neighbours of the brick being built */
  /* the last interpolation set up: brick id, cell, corners */
  int64_t seam_texels, texels; /* this worker's share */
  int64_t last_id, last_t0[3], last_tin[3];
  int last_sh;
  hoct_box last_box;
  hoct_corners_i last_ki;
  hoct_corners_f last_kf;
} bctx;

static int cell_in(const hoct_cut_node *n, const int64_t cell[3]) {
  for (int a = 0; a < 3; a++)
    if (cell[a] < n->box[a] || cell[a] >= n->box[a + 3]) return 0;
  return 1;
}

/* The cut node holding a leaf cell. */
static int64_t find_cell(bctx *x, const int64_t cell[3]) {
  for (int q = 0; q < 4; q++)
    if (x->cache[q] >= 0 && cell_in(&x->cut->nodes[x->cache[q]], cell)) return x->cache[q];
  int L = x->c.L;
  for (int l = 0; l <= L; l++) {
    int64_t id = cmap_get(&x->map, ckey(&x->c, l, cell[0] >> (L - l), cell[1] >> (L - l),
                                        cell[2] >> (L - l)));
    if (id >= 0) {
      memmove(x->cache + 1, x->cache, 3 * sizeof *x->cache);
      x->cache[0] = id;
      return id;
    }
  }
  return -1; /* not reached for a cut that covers the volume */
}

static inline int64_t geti(const hoct_volume *v, int64_t idx) {
  switch (v->type) {
  case HOCT_UINT8: return ((const uint8_t *)v->data)[idx];
  case HOCT_INT8: return ((const int8_t *)v->data)[idx];
  case HOCT_UINT16: return ((const uint16_t *)v->data)[idx];
  case HOCT_INT16: return ((const int16_t *)v->data)[idx];
  case HOCT_INT32: return ((const int32_t *)v->data)[idx];
  default: return 0;
  }
}

static inline void seti(hoct_volume *v, int64_t idx, int64_t x) {
  switch (v->type) {
  case HOCT_UINT8: ((uint8_t *)v->data)[idx] = (uint8_t)x; break;
  case HOCT_INT8: ((int8_t *)v->data)[idx] = (int8_t)x; break;
  case HOCT_UINT16: ((uint16_t *)v->data)[idx] = (uint16_t)x; break;
  case HOCT_INT16: ((int16_t *)v->data)[idx] = (int16_t)x; break;
  case HOCT_INT32: ((int32_t *)v->data)[idx] = (int32_t)x; break;
  default: break;
  }
}

/* Interpolation of built brick `id` at sample point P (which its node box contains). The
 * value is written, in the sample type, into *vi (integers) or *vf (float32). */
static void brick_interp(bctx *x, int64_t id, const int64_t P[3], int64_t *vi, float *vf) {
  const hoct_cut_node *n = &x->cut->nodes[id];
  const hoct_volume *bv = x->out->brick[id];
  int b = x->c.b;
  if (x->last_id != id) { /* per-neighbour constants: strides are powers of two */
    int sh = 0;
    while (((int64_t)1 << sh) < n->stride) sh++;
    x->last_sh = sh;
    for (int a = 0; a < 3; a++)
      x->last_tin[a] = hoct_cut_lattice(n->box[a], n->box[a + 3], n->stride);
    x->last_t0[0] = -1;
  }
  int64_t t0[3];
  for (int a = 0; a < 3; a++) {
    int64_t t = (P[a] - n->box[a]) >> x->last_sh;
    t0[a] = (t > x->last_tin[a] - 2 ? x->last_tin[a] - 2 : t) + b;
  }
  if (x->last_id == id && x->last_t0[0] == t0[0] && x->last_t0[1] == t0[1] &&
      x->last_t0[2] == t0[2]) {
    if (bv->type == HOCT_FLOAT32) *vf = hoct_interp_point_f(&x->last_kf, &x->last_box, P[0], P[1], P[2]);
    else *vi = hoct_interp_point_i(&x->last_ki, &x->last_box, P[0], P[1], P[2]);
    return;
  }
  int64_t lo[3], hi[3];
  for (int a = 0; a < 3; a++) {
    lo[a] = n->box[a] + (t0[a] - b) * n->stride;
    int64_t e = lo[a] + n->stride;
    hi[a] = e < n->box[a + 3] ? e : n->box[a + 3];
  }
  hoct_box box = {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]};
  x->last_id = id;
  memcpy(x->last_t0, t0, sizeof t0);
  x->last_box = box;
  int64_t nx = bv->dims[0], nxy = nx * bv->dims[1];
  int64_t base = t0[0] + nx * t0[1] + nxy * t0[2];
  if (bv->type == HOCT_FLOAT32) {
    const float *d = bv->data;
    double c[8];
    for (int q = 0; q < 8; q++) c[q] = d[base + (q & 1) + nx * (q >> 1 & 1) + nxy * (q >> 2)];
    hoct_interp_setup_f(&x->last_kf, &box, c);
    *vf = hoct_interp_point_f(&x->last_kf, &box, P[0], P[1], P[2]);
  } else {
    int64_t c[8];
    for (int q = 0; q < 8; q++) c[q] = geti(bv, base + (q & 1) + nx * (q >> 1 & 1) + nxy * (q >> 2));
    hoct_interp_setup_i(&x->last_ki, &box, c, x->cbits);
    *vi = hoct_interp_point_i(&x->last_ki, &box, P[0], P[1], P[2]);
  }
}

static hoct_status coarser_neighbours(bctx *x, const hoct_cut_node *n, int64_t **list,
                                      int64_t *cnt, int64_t *cap, hoct_error *err) {
  int64_t ncell[3] = {x->dec->dims[0] - 1, x->dec->dims[1] - 1, x->dec->dims[2] - 1};
  *cnt = 0;
  for (int a = 0; a < 3; a++)
    for (int side = 0; side < 2; side++) {
      int64_t ca = side ? n->box[a + 3] : n->box[a] - 1;
      if (ca < 0 || ca >= ncell[a]) continue;
      int b = (a + 1) % 3, d = (a + 2) % 3;
      int64_t b0 = n->box[b] - 1 < 0 ? 0 : n->box[b] - 1;
      int64_t b1 = n->box[b + 3] < ncell[b] ? n->box[b + 3] : ncell[b] - 1;
      int64_t d0 = n->box[d] - 1 < 0 ? 0 : n->box[d] - 1;
      int64_t d1 = n->box[d + 3] < ncell[d] ? n->box[d + 3] : ncell[d] - 1;
      /* cut nodes are at least min_cells wide and aligned to it: one row per block */
      int64_t mc = x->cut->min_cells > 0 ? x->cut->min_cells : 1;
      for (int64_t cd = d0; cd <= d1; cd = (cd / mc + 1) * mc)
        for (int64_t cb = b0; cb <= b1;) {
          int64_t cell[3];
          cell[a] = ca;
          cell[b] = cb;
          cell[d] = cd;
          int64_t m = find_cell(x, cell);
          if (m < 0) { cb++; continue; }
          const hoct_cut_node *mm = &x->cut->nodes[m];
          if (mm->stride > n->stride) {
            int64_t q = 0;
            while (q < *cnt && (*list)[q] != m) q++;
            if (q == *cnt) {
              if (*cnt == *cap) {
                int64_t nc = *cap ? 2 * *cap : 16;
                int64_t *l2 = realloc(*list, (size_t)nc * sizeof *l2);
                if (!l2) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
                *list = l2;
                *cap = nc;
              }
              (*list)[(*cnt)++] = m;
            }
          }
          cb = mm->box[b + 3] > cb ? mm->box[b + 3] : cb + 1;
        }
    }
  return HOCT_OK;
}

static hoct_status build_one(bctx *x, int64_t id, hoct_error *err) {
  const hoct_cut_node *n = &x->cut->nodes[id];
  const hoct_volume *dec = x->dec;
  int b = x->c.b;
  int64_t T[3] = {n->texels[0], n->texels[1], n->texels[2]};
  hoct_volume *v;
  hoct_status st = hoct_volume_create(&v, T, dec->type, err);
  if (st) return st;
  hoct_volume_copy_geometry(v, dec);
  double idx0[3];
  for (int a = 0; a < 3; a++) {
    idx0[a] = (double)(n->box[a] - b * n->stride);
    v->spacing[a] = dec->spacing[a] * (double)n->stride;
  }
  hoct_volume_world(dec, idx0, v->origin);
  x->out->brick[id] = v;

  int64_t *pos = malloc((size_t)(T[0] + T[1] + T[2]) * sizeof *pos);
  if (!pos) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  int64_t *px = pos, *py = pos + T[0], *pz = py + T[1];
  for (int64_t t = 0; t < T[0]; t++) px[t] = hoct_cut_texel_position(n, b, dec->dims, 0, t);
  for (int64_t t = 0; t < T[1]; t++) py[t] = hoct_cut_texel_position(n, b, dec->dims, 1, t);
  for (int64_t t = 0; t < T[2]; t++) pz[t] = hoct_cut_texel_position(n, b, dec->dims, 2, t);

  /* step 2: gather */
  size_t ts = hoct_type_size(dec->type);
  int64_t nx = dec->dims[0], nxy = nx * dec->dims[1];
  int contiguous = n->stride == 1 && px[T[0] - 1] - px[0] == T[0] - 1;
  unsigned char *o = v->data;
  const unsigned char *d = dec->data;
  for (int64_t z = 0; z < T[2]; z++)
    for (int64_t y = 0; y < T[1]; y++) {
      const unsigned char *row = d + (size_t)(nx * py[y] + nxy * pz[z]) * ts;
      if (contiguous) {
        memcpy(o, row + (size_t)px[0] * ts, (size_t)T[0] * ts);
        o += (size_t)T[0] * ts;
        continue;
      }
      switch (ts) {
      case 1:
        for (int64_t t = 0; t < T[0]; t++) *o++ = row[px[t]];
        break;
      case 2: {
        const uint16_t *r = (const uint16_t *)row;
        uint16_t *w = (uint16_t *)o;
        for (int64_t t = 0; t < T[0]; t++) w[t] = r[px[t]];
        o += 2 * (size_t)T[0];
        break;
      }
      default: {
        const uint32_t *r = (const uint32_t *)row;
        uint32_t *w = (uint32_t *)o;
        for (int64_t t = 0; t < T[0]; t++) w[t] = r[px[t]];
        o += 4 * (size_t)T[0];
        break;
      }
      }
    }

  /* step 3: the shell */
  double seam = 0;
  int64_t seam_texels = 0;
  int64_t lo[3], hi[3]; /* texel indices of the node box's faces */
  for (int a = 0; a < 3; a++) {
    lo[a] = b;
    hi[a] = T[a] - 1 - b;
  }
  int64_t nnb = 0;
  st = coarser_neighbours(x, n, &x->nb, &nnb, &x->nbcap, err);
  if (st) {
    free(pos);
    return st;
  }
  /* coarser neighbours by increasing stride: each overwrites the texels it holds, so the
   * coarsest one's value is what stays */
  for (int64_t q = 1; q < nnb; q++)
    for (int64_t r = q; r > 0 && x->cut->nodes[x->nb[r - 1]].stride >
                                     x->cut->nodes[x->nb[r]].stride; r--) {
      int64_t tmp = x->nb[r]; x->nb[r] = x->nb[r - 1]; x->nb[r - 1] = tmp;
    }
  int64_t *pa[3] = {px, py, pz};
  for (int64_t q = 0; q < nnb; q++) {
    const hoct_cut_node *m = &x->cut->nodes[x->nb[q]];
    int64_t r0[3], r1[3];
    int empty = 0;
    for (int a = 0; a < 3; a++) {
      r0[a] = 0;
      while (r0[a] < T[a] && pa[a][r0[a]] < m->box[a]) r0[a]++;
      r1[a] = T[a] - 1;
      while (r1[a] >= 0 && pa[a][r1[a]] > m->box[a + 3]) r1[a]--;
      if (r0[a] > r1[a]) empty = 1;
    }
    if (empty) continue;
    for (int64_t z = r0[2]; z <= r1[2]; z++)
      for (int64_t y = r0[1]; y <= r1[1]; y++)
        for (int64_t xx = r0[0]; xx <= r1[0]; xx++) {
          int64_t P[3] = {px[xx], py[y], pz[z]}, ti = xx + T[0] * (y + T[1] * z);
          if (v->type == HOCT_FLOAT32) {
            float f;
            brick_interp(x, x->nb[q], P, NULL, &f);
            ((float *)v->data)[ti] = f;
          } else {
            int64_t iv;
            brick_interp(x, x->nb[q], P, &iv, NULL);
            seti(v, ti, iv);
          }
        }
  }
  /* step 4: the seam, over the node box's faces */
  for (int64_t z = lo[2]; z <= hi[2] && nnb; z++)
    for (int64_t y = lo[1]; y <= hi[1]; y++) {
      int face_row = z == lo[2] || z == hi[2] || y == lo[1] || y == hi[1];
      for (int64_t xx = lo[0]; xx <= hi[0]; xx++) {
        if (!face_row && xx > lo[0] && xx < hi[0]) xx = hi[0];
        int64_t ti = xx + T[0] * (y + T[1] * z), di = px[xx] + nx * py[y] + nxy * pz[z];
        double tv, dv;
        if (v->type == HOCT_FLOAT32) {
          float f = ((float *)v->data)[ti], g = ((const float *)dec->data)[di];
          if (!memcmp(&f, &g, sizeof f)) continue;
          tv = f;
          dv = g;
        } else {
          int64_t f = geti(v, ti), g = geti(dec, di);
          if (f == g) continue;
          tv = (double)f;
          dv = (double)g;
        }
        seam_texels++;
        if (fabs(tv - dv) > seam) seam = fabs(tv - dv);
      }
    }
  free(pos);
  x->out->seam[id] = seam;
  x->seam_texels += seam_texels;
  x->texels += T[0] * T[1] * T[2];
  return HOCT_OK;
}

/* Bricks of one stride only read coarser bricks, which are complete: a group of equal
 * strides is shared among workers (interleaved, so the result does not depend on timing). */
typedef struct worker {
  bctx x;
  const int64_t *order; /* (stride, id) pairs */
  int64_t g0, g1, step, first;
  hoct_status st;
  hoct_error err;
  pthread_t th;
} worker;

static void *work(void *arg) {
  worker *w = arg;
  for (int64_t q = w->g0 + w->first; q < w->g1 && !w->st; q += w->step)
    w->st = build_one(&w->x, w->order[2 * q + 1], &w->err);
  return NULL;
}

static int worker_count(void) {
  long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n < 1 ? 1 : n > 16 ? 16 : (int)n;
}

static int cmp_stride(const void *a, const void *b) {
  const int64_t *x = a, *y = b;
  if (x[0] != y[0]) return x[0] > y[0] ? -1 : 1;
  return x[1] < y[1] ? -1 : x[1] > y[1];
}

hoct_status hoct_cut_build_bricks(const hoct_tree *t, const hoct_cut *cut, hoct_bricks **out,
                                  hoct_error *err) {
  *out = NULL;
  bctx x;
  memset(&x, 0, sizeof x);
  hoct_cut_ctx_from_cut(&x.c, t, cut);
  x.cut = cut;
  x.dec = hoct_tree_volume(t);
  if (!x.dec) return hoct_fail(err, HOCT_ERR_ARG, "the tree holds no decoded volume");
  switch (x.dec->type) {
  case HOCT_UINT8: case HOCT_INT8: x.cbits = 8; break;
  case HOCT_UINT16: case HOCT_INT16: x.cbits = 16; break;
  default: x.cbits = 32; break;
  }
  for (int q = 0; q < 4; q++) x.cache[q] = -1;
  x.last_id = -1;
  hoct_status st = HOCT_OK;
  int64_t *order = NULL;
  hoct_bricks *bs = calloc(1, sizeof *bs);
  if (!bs) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  x.out = bs;
  int64_t n = cut->count;
  uint64_t cap = 16;
  while (cap < 2 * (uint64_t)n) cap <<= 1;
  bs->count = n;
  bs->brick = calloc(n ? (size_t)n : 1, sizeof *bs->brick);
  bs->seam = calloc(n ? (size_t)n : 1, sizeof *bs->seam);
  x.map.key = calloc(cap, sizeof *x.map.key);
  x.map.val = malloc(cap * sizeof *x.map.val);
  order = malloc((n ? (size_t)n : 1) * 2 * sizeof *order);
  if (!bs->brick || !bs->seam || !x.map.key || !x.map.val || !order) {
    st = hoct_fail(err, HOCT_ERR_NOMEM, "out of memory (%lld bricks)", (long long)n);
    goto done;
  }
  x.map.mask = cap - 1;
  for (int64_t q = 0; q < n; q++) {
    const hoct_cut_node *c = &cut->nodes[q];
    cmap_put(&x.map, ckey(&x.c, c->level, c->i, c->j, c->k), q);
    order[2 * q] = c->stride;
    order[2 * q + 1] = q;
  }
  qsort(order, (size_t)n, 2 * sizeof *order, cmp_stride);
  int nw = worker_count();
  worker *ws = calloc((size_t)nw, sizeof *ws);
  if (!ws) {
    st = hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
    goto done;
  }
  for (int k = 0; k < nw; k++) {
    ws[k].x = x;
    ws[k].x.nb = NULL;
    ws[k].x.nbcap = 0;
    ws[k].order = order;
    ws[k].step = nw;
    ws[k].first = k;
  }
  for (int64_t g0 = 0; g0 < n && !st;) {
    int64_t g1 = g0;
    while (g1 < n && order[2 * g1] == order[2 * g0]) g1++;
    /* small groups are not worth a thread */
    int use = g1 - g0 >= 4 * (int64_t)nw && nw > 1 ? nw : 1;
    for (int k = 0; k < use; k++) {
      ws[k].g0 = g0;
      ws[k].g1 = g1;
      ws[k].step = use;
      ws[k].st = HOCT_OK;
    }
    int started = 1;
    for (int k = 1; k < use; k++) {
      if (pthread_create(&ws[k].th, NULL, work, &ws[k]) != 0) break;
      started++;
    }
    if (started < use) /* fewer threads than asked: the first does the rest */
      for (int k = started; k < use; k++) {
        ws[k].g0 = g0;
        work(&ws[k]);
      }
    work(&ws[0]);
    for (int k = 1; k < started; k++) pthread_join(ws[k].th, NULL);
    for (int k = 0; k < use && !st; k++)
      if (ws[k].st) {
        st = ws[k].st;
        if (err) *err = ws[k].err;
      }
    g0 = g1;
  }
  for (int k = 0; k < nw; k++) {
    bs->seam_texels += ws[k].x.seam_texels;
    bs->texels += ws[k].x.texels;
    free(ws[k].x.nb);
  }
  free(ws);
done:
  free(order);
  free(x.nb);
  free(x.map.key);
  free(x.map.val);
  if (st) {
    hoct_bricks_free(bs);
    return st;
  }
  *out = bs;
  return HOCT_OK;
}

void hoct_bricks_free(hoct_bricks *b) {
  if (!b) return;
  if (b->brick)
    for (int64_t q = 0; q < b->count; q++) hoct_volume_free(b->brick[q]);
  free(b->brick);
  free(b->seam);
  free(b);
}

/* ---- export ------------------------------------------------------------------------- */

/* Removes the plain files of a folder we made, then the folder. */
static void remove_flat(const char *dir) {
  DIR *d = opendir(dir);
  if (d) {
    struct dirent *e;
    char path[4096];
    while ((e = readdir(d))) {
      if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
      snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
      unlink(path);
    }
    closedir(d);
  }
  rmdir(dir);
}

static void sync_parent(const char *dir) {
  char parent[4096];
  snprintf(parent, sizeof parent, "%s", dir);
  char *s = strrchr(parent, '/');
  if (s == parent) s[1] = 0;
  else if (s) *s = 0;
  else snprintf(parent, sizeof parent, ".");
  int fd = open(parent, O_RDONLY);
  if (fd >= 0) {
    fsync(fd);
    close(fd);
  }
}

typedef struct writer {
  const hoct_bricks *b;
  const char *dir;
  int first, step;
  hoct_status st;
  int64_t failed_at;
  hoct_error err;
  int started;
  pthread_t th;
} writer;

static void *write_some(void *arg) {
  writer *w = arg;
  char path[4200];
  for (int64_t q = w->first; q < w->b->count && !w->st; q += w->step) {
    snprintf(path, sizeof path, "%s/brick_%06lld.nrrd", w->dir, (long long)q);
    w->st = hoct_volume_write_nrrd(w->b->brick[q], path, 0, &w->err);
    if (w->st) w->failed_at = q;
  }
  return NULL;
}

hoct_status hoct_bricks_write(const hoct_bricks *b, const char *dir, hoct_error *err) {
  if (!dir || !*dir) return hoct_fail(err, HOCT_ERR_ARG, "no bricks folder given");
  size_t len = strlen(dir);
  while (len > 1 && dir[len - 1] == '/') len--;
  if (len > 3000) return hoct_fail(err, HOCT_ERR_ARG, "bricks folder name too long");
  char target[3072], tmp[4096], old[4096];
  snprintf(target, sizeof target, "%.*s", (int)len, dir);
  struct stat sb;
  int exists = stat(target, &sb) == 0;
  if (exists && !S_ISDIR(sb.st_mode))
    return hoct_fail(err, HOCT_ERR_IO, "%s: exists and is not a folder", target);
  snprintf(tmp, sizeof tmp, "%s.tmp-XXXXXX", target);
  if (!mkdtemp(tmp))
    return hoct_fail(err, HOCT_ERR_IO, "%s: cannot create a temporary folder beside it: %s",
                     target, strerror(errno));
  /* each file is written (and fsynced) by hoct_volume_write_nrrd: the fsyncs dominate, so
   * several writers overlap them; the folder's rename below is the commit */
  hoct_status st = HOCT_OK;
  int nw = b->count < 8 ? (int)b->count : 8;
  writer ws[8];
  for (int k = 0; k < nw; k++) {
    ws[k] = (writer){.b = b, .dir = tmp, .first = k, .step = nw, .st = HOCT_OK, .failed_at = -1};
    if (k > 0 && pthread_create(&ws[k].th, NULL, write_some, &ws[k]) == 0) ws[k].started = 1;
  }
  write_some(&ws[0]);
  for (int k = 1; k < nw; k++) {
    if (ws[k].started) pthread_join(ws[k].th, NULL);
    else write_some(&ws[k]);
  }
  int64_t first = -1;
  for (int k = 0; k < nw; k++)
    if (ws[k].st && (first < 0 || ws[k].failed_at < first)) {
      first = ws[k].failed_at;
      st = ws[k].st;
      if (err) *err = ws[k].err;
    }
  if (st) {
    remove_flat(tmp);
    return st;
  }
  if (exists) {
    snprintf(old, sizeof old, "%s.old-XXXXXX", target);
    if (!mkdtemp(old) || rename(target, old) != 0) {
      st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot move the existing folder aside: %s",
                     target, strerror(errno));
      rmdir(old);
      remove_flat(tmp);
      return st;
    }
  }
  if (rename(tmp, target) != 0) {
    st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot rename the new folder into place: %s", target,
                   strerror(errno));
    if (exists) rename(old, target);
    remove_flat(tmp);
    return st;
  }
  sync_parent(target);
  if (exists) remove_flat(old);
  return HOCT_OK;
}

/* ---- the cut as JSON ---------------------------------------------------------------- */

static void jnum(FILE *fp, double v) {
  if (isfinite(v)) fprintf(fp, "%.17g", v);
  else fputs("null", fp);
}

hoct_status hoct_cut_write_json(const hoct_cut *cut, const hoct_bricks *bricks,
                                const char *path, hoct_error *err) {
  hoct_atomic a;
  hoct_status st = hoct_atomic_open(&a, path, err);
  if (st) return st;
  FILE *fp = a.fp;
  fprintf(fp, "{\n  \"depth\": %d,\n  \"u_build\": ", cut->depth);
  jnum(fp, cut->u_build);
  fputs(",\n  \"u_focus\": ", fp);
  jnum(fp, cut->u_focus);
  fputs(",\n  \"u_context\": ", fp);
  jnum(fp, cut->u_context);
  fprintf(fp, ",\n  \"brick\": %d,\n  \"border\": %d,\n  \"min_cells\": %d,\n"
              "  \"budget_bytes\": %lld,\n  \"method\": \"%s\",\n", cut->brick, cut->border,
          cut->min_cells, (long long)cut->budget,
          !cut->budget ? "paper" : cut->method == HOCT_CUT_EXACT ? "exact" : "sweep");
  fputs("  \"focus\": ", fp);
  if (!cut->have_focus) {
    fputs("null", fp);
  } else {
    fputs("{", fp);
    if (cut->focus.has_box) {
      fputs("\"box_index\": [", fp);
      for (int q = 0; q < 6; q++) {
        if (q) fputs(", ", fp);
        jnum(fp, cut->focus.box[q]);
      }
      fputs("], \"falloff\": ", fp);
      jnum(fp, cut->focus.falloff);
      fputs(", ", fp);
    }
    if (cut->focus.has_range) {
      fputs("\"range\": [", fp);
      jnum(fp, cut->focus.lo);
      fputs(", ", fp);
      jnum(fp, cut->focus.hi);
      fputs("], ", fp);
    }
    fputs("\"floor\": ", fp);
    jnum(fp, cut->focus.floor);
    fputs("}", fp);
  }
  fprintf(fp, ",\n  \"note\": \"%s\",\n  \"nodes\": %lld,\n  \"texels\": %lld,\n"
              "  \"bytes\": %lld,\n  \"max_error\": ", cut->note, (long long)cut->count,
          (long long)cut->texels, (long long)cut->bytes);
  jnum(fp, cut->max_error);
  fputs(",\n  \"max_weighted_error\": ", fp);
  jnum(fp, cut->max_weighted);
  fprintf(fp, ",\n  \"over_tolerance\": %lld,\n", (long long)cut->over_tolerance);
  if (bricks) {
    double ms = 0;
    for (int64_t q = 0; q < bricks->count; q++)
      if (bricks->seam[q] > ms) ms = bricks->seam[q];
    fprintf(fp, "  \"seam_texels\": %lld,\n  \"max_seam\": ", (long long)bricks->seam_texels);
    jnum(fp, ms);
    fputs(",\n", fp);
  }
  fputs("  \"cut\": [", fp);
  for (int64_t q = 0; q < cut->count; q++) {
    const hoct_cut_node *n = &cut->nodes[q];
    fprintf(fp, "%s\n    {\"level\": %d, \"i\": %lld, \"j\": %lld, \"k\": %lld, \"p\": %d, "
                "\"box\": [%lld, %lld, %lld, %lld, %lld, %lld], \"stride\": %lld, "
                "\"texels\": [%lld, %lld, %lld], \"bytes\": %lld, \"imp\": ",
            q ? "," : "", n->level, (long long)n->i, (long long)n->j, (long long)n->k, n->p,
            (long long)n->box[0], (long long)n->box[1], (long long)n->box[2],
            (long long)n->box[3], (long long)n->box[4], (long long)n->box[5],
            (long long)n->stride, (long long)n->texels[0], (long long)n->texels[1],
            (long long)n->texels[2], (long long)n->bytes);
    jnum(fp, n->imp);
    fputs(", \"error\": ", fp);
    jnum(fp, n->error);
    fputs(", \"tolerated\": ", fp);
    jnum(fp, n->tolerated);
    if (bricks) {
      fputs(", \"seam\": ", fp);
      jnum(fp, bricks->seam[q]);
      fprintf(fp, ", \"file\": \"brick_%06lld.nrrd\"", (long long)q);
    }
    fputs("}", fp);
  }
  fputs("\n  ]\n}\n", fp);
  if (ferror(fp)) {
    hoct_atomic_abort(&a);
    return hoct_fail(err, HOCT_ERR_IO, "%s: write failed", path);
  }
  return hoct_atomic_commit(&a, err);
}
