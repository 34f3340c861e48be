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
 * Step 3 is done per coarser neighbour (found by probing the shell, in increasing stride, the
 * last writer wins), over the box of texels inside it, cell by cell of its lattice: for
 * bricks of a few hundred texels, mostly shell, a point evaluation with its own setup per
 * texel was most of the time.
 * Reads: the lattice samples of the cut's nodes and the shell values of coarser neighbours;
 * nothing else of the volume.
 */
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "cut/bricks_internal.h"
#include "util/alloc.h"
#include "tree/interp.h"

/* Position of texel t (borders excluded: t < 0 is the low border) of a node side [x0, x1] with
 * tin lattice points at stride sp, along an axis of n samples. */
static inline int64_t texel_pos(int64_t x0, int64_t x1, int64_t sp, int64_t tin, int64_t n,
                                int64_t t) {
  if (t < 0) {
    int64_t x = x0 + t * sp;
    return x < 0 ? 0 : x;
  }
  if (t <= tin - 1) {
    int64_t x = x0 + t * sp;
    return x < x1 ? x : x1;
  }
  int64_t x = x1 + (t - (tin - 1)) * sp;
  return x < n - 1 ? x : n - 1;
}

int64_t hoct_cut_texel_position(const hoct_cut_node *n, int border, const int64_t dims[3],
                                int a, int64_t ti) {
  int64_t x0 = n->box[a], x1 = n->box[a + 3], sp = n->stride;
  return texel_pos(x0, x1, sp, cut_lattice(x0, x1, sp), dims[a], ti - border);
}

/* One run of a brick's texels along an axis that fall into the same cell of a neighbour. */
typedef struct crun {
  int64_t t0, t1; /* texel indices in the brick being built */
  int64_t cell;   /* texel index of the cell's low corner in the neighbour's brick */
  int64_t lo, ext; /* the cell's low sample and its width */
} crun;

typedef struct bctx {
  cut_ctx c;
  const hoct_cut *cut;
  const hoct_volume *dec;
  hoct_bricks *out;
  const cut_map *map;
  const cut_grid *grid;
  int64_t cache[4]; /* recent hash lookups */
  int cbits;
  size_t ts;
  int64_t *nb, nbcap;   /* coarser neighbours of the brick being built */
  int64_t *seen;        /* seen[m]: the last brick whose neighbour list took m */
  int64_t *pos, poscap; /* its texel positions, x then y then z */
  crun *runs;           /* 3 x poscap */
  int64_t *dx;          /* poscap */
  int64_t seam_texels, texels; /* this worker's share */
  struct bsync *sync;
  int aborted;                 /* this worker stopped waiting for a brick that will not come */
} bctx;

/* Completion of bricks across workers: a flag per brick, and a condition variable for the
 * (rare) wait, signalled only when someone waits (seq_cst on both sides: either the finisher
 * sees the waiter or the waiter sees the flag). */
typedef struct bsync {
  atomic_uchar *done;          /* done[m]: brick m is final */
  atomic_int failed, waiting;
  pthread_mutex_t mu;
  pthread_cond_t cv;
} bsync;

static void bsync_post(bsync *y, int64_t id, int failed) {
  if (failed) atomic_store(&y->failed, 1);
  else atomic_store(&y->done[id], 1);
  if (atomic_load(&y->waiting)) {
    pthread_mutex_lock(&y->mu);
    pthread_cond_broadcast(&y->cv);
    pthread_mutex_unlock(&y->mu);
  }
}

/* 0 when brick m is final, 1 when a worker failed (it will never be) */
static int bsync_wait(bsync *y, int64_t m) {
  if (atomic_load_explicit(&y->done[m], memory_order_acquire)) return 0;
  atomic_fetch_add(&y->waiting, 1);
  pthread_mutex_lock(&y->mu);
  while (!atomic_load(&y->done[m]) && !atomic_load(&y->failed)) pthread_cond_wait(&y->cv, &y->mu);
  pthread_mutex_unlock(&y->mu);
  atomic_fetch_sub(&y->waiting, 1);
  return !atomic_load(&y->done[m]);
}

static int cell_in(const hoct_cut_node *n, const int64_t cell[3]) {
  for (int a = 0; a < 3; a++)
    if (cell[a] < n->box[a] || cell[a] >= n->box[a + 3]) return 0;
  return 1;
}

/* The cut node holding a leaf cell, without the grid. */
static int64_t find_cell(bctx *x, const int64_t cell[3]) {
  for (int q = 0; q < 4; q++)
    if (x->cache[q] >= 0 && cell_in(&x->cut->nodes[x->cache[q]], cell)) return x->cache[q];
  int L = x->c.L;
  for (int l = 0; l <= L; l++) {
    int64_t id = cut_map_get(x->map, cut_map_key(&x->c, l, cell[0] >> (L - l),
                                                 cell[1] >> (L - l), cell[2] >> (L - l)));
    if (id >= 0) {
      memmove(x->cache + 1, x->cache, 3 * sizeof *x->cache);
      x->cache[0] = id;
      return id;
    }
  }
  return -1; /* not reached for a cut that covers the volume */
}

/* A region of the brick being built (dst) takes neighbour m's interpolation (src): cell by
 * cell of m's lattice, the corners loaded once per cell and the shared routine's row form
 * (tree_interp_face, as in tree_interp_at) once per texel row, instead of a point
 * evaluation with its setup per texel. Same integers: the routine is exact. */
typedef struct region {
  const crun *r[3];
  int64_t nr[3];
  const int64_t *pos[3];
  const int64_t *dx;            /* per texel along x: its position minus its cell's low side */
  int64_t snx, snxy, dnx, dnxy; /* row and slice steps of src and dst */
  int cbits, wide;              /* wide: some cell needs the 128-bit path */
} region;

/* Cells too large for the 64-bit row form: the shared routine's 128-bit path, per point. */
static int32_t wide_point(const int64_t c[8], const crun *rx, const crun *ry, const crun *rz,
                          int64_t X, int64_t Y, int64_t Z, int cbits) {
  tree_box box = {rx->lo, ry->lo, rz->lo, rx->lo + rx->ext, ry->lo + ry->ext, rz->lo + rz->ext};
  tree_corners_i k;
  tree_interp_setup_i(&k, &box, c, cbits);
  return tree_interp_point_i(&k, &box, X, Y, Z);
}

/* The regions of the integer types (cut/region_tmpl.h): region_u8 ... region_i32. */
#define T uint8_t
#define NAME(f) f##_u8
#include "cut/region_tmpl.h"
#define T int8_t
#define NAME(f) f##_i8
#include "cut/region_tmpl.h"
#define T uint16_t
#define NAME(f) f##_u16
#include "cut/region_tmpl.h"
#define T int16_t
#define NAME(f) f##_i16
#include "cut/region_tmpl.h"
#define T int32_t
#define NAME(f) f##_i32
#include "cut/region_tmpl.h"

/* float32: the shared routine per point (its fixed double sequence), set up once per cell. */
static void region_f32(const region *g, const float *src, float *dst) {
  for (const crun *rz = g->r[2]; rz < g->r[2] + g->nr[2]; rz++)
    for (const crun *ry = g->r[1]; ry < g->r[1] + g->nr[1]; ry++)
      for (const crun *rx = g->r[0]; rx < g->r[0] + g->nr[0]; rx++) {
        const float *s = src + rx->cell + g->snx * ry->cell + g->snxy * rz->cell;
        double c[8];
        for (int q = 0; q < 8; q++) c[q] = s[(q & 1) + g->snx * (q >> 1 & 1) + g->snxy * (q >> 2)];
        tree_box box = {rx->lo, ry->lo, rz->lo, rx->lo + rx->ext, ry->lo + ry->ext,
                        rz->lo + rz->ext};
        tree_corners_f k;
        tree_interp_setup_f(&k, &box, c);
        for (int64_t z = rz->t0; z <= rz->t1; z++)
          for (int64_t y = ry->t0; y <= ry->t1; y++)
            for (int64_t xx = rx->t0; xx <= rx->t1; xx++)
              dst[xx + g->dnx * y + g->dnxy * z] =
                  tree_interp_point_f(&k, &box, g->pos[0][xx], g->pos[1][y], g->pos[2][z]);
      }
}

/* In the order of discovery (which decides between equal strides, below). */
/* appends cut node m to brick id's neighbour list unless it is there already; 0 out of memory */
static int take_neighbour(bctx *x, int64_t id, int64_t m, int64_t *cnt) {
  if (x->seen[m] == id) return 1;
  x->seen[m] = id;
  if (*cnt == x->nbcap) {
    int64_t nc = x->nbcap ? 2 * x->nbcap : 16;
    int64_t *l2 = util_realloc(x->nb, (size_t)nc * sizeof *l2);
    if (!l2) return 0;
    x->nb = l2;
    x->nbcap = nc;
  }
  x->nb[(*cnt)++] = m;
  return 1;
}

static hoct_status coarser_neighbours(bctx *x, int64_t id, int64_t *cnt, hoct_error *err) {
  const hoct_cut_node *n = &x->cut->nodes[id];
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
      const cut_grid *g = x->grid;
      if (g) {
        /* the blocks of the cell walk below in its order, each probed once (a block is at
         * least min_cells wide): one load per block, skipping along each node found; the
         * rows outside the box on an earlier face's axis were that face's (the first finds
         * stay in the same order) */
        int gb = g->gb;
        const int64_t gs[3] = {1, g->gd[0], g->gd[0] * g->gd[1]};
        const int32_t *ga = g->id + gs[a] * (ca >> gb);
        if (b < a) b0 = n->box[b], b1 = n->box[b + 3] - 1;
        if (d < a) d0 = n->box[d], d1 = n->box[d + 3] - 1;
        const int64_t sb = gs[b], kb1 = b1 >> gb, kd1 = d1 >> gb;
        for (int64_t kd = d0 >> gb; kd <= kd1; kd++) {
          const int32_t *gd = ga + gs[d] * kd;
          for (int64_t kb = b0 >> gb; kb <= kb1;) {
            int64_t m = gd[sb * kb];
            if (m < 0) { kb++; continue; }
            const hoct_cut_node *mm = &x->cut->nodes[m];
            if (mm->stride > n->stride && !take_neighbour(x, id, m, cnt))
              return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
            int64_t nk = mm->box[b + 3] >> gb;
            kb = nk > kb ? nk : kb + 1;
          }
        }
        continue;
      }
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
          if (mm->stride > n->stride && !take_neighbour(x, id, m, cnt))
            return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
          cb = mm->box[b + 3] > cb ? mm->box[b + 3] : cb + 1;
        }
    }
  return HOCT_OK;
}

/* The brick's volume, uninitialised (every texel is written below), freed by
 * hoct_volume_free like any other. */
static hoct_status brick_alloc(const hoct_volume *dec, const hoct_cut_node *n, int b,
                               hoct_volume **out, hoct_error *err) {
  hoct_volume *v = util_malloc(sizeof *v);
  size_t bytes = (size_t)(n->texels[0] * n->texels[1] * n->texels[2]) * hoct_type_size(dec->type);
  void *data = v ? util_malloc(bytes) : NULL;
  if (!data) {
    free(v);
    return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory for a brick of %lld x %lld x %lld",
                     (long long)n->texels[0], (long long)n->texels[1], (long long)n->texels[2]);
  }
  memset(v, 0, sizeof *v);
  memcpy(v->dims, n->texels, sizeof v->dims);
  v->type = dec->type;
  v->data = data;
  hoct_volume_copy_geometry(v, dec);
  double idx0[3];
  for (int a = 0; a < 3; a++) {
    idx0[a] = (double)(n->box[a] - b * n->stride);
    v->spacing[a] = dec->spacing[a] * (double)n->stride;
  }
  hoct_volume_world(dec, idx0, v->origin);
  *out = v;
  return HOCT_OK;
}

/* seam: the largest |texel - decoded sample| over the node box's faces, and how many differ;
 * the face texels of each row are the whole row on the first and last rows and slices,
 * else its two ends. The integer types: seam_u8 ... seam_i32 (cut/seam_tmpl.h).
 * SEAM_FN: always inlined, so before the early passes, as the macros these replaced were:
 * as plain static functions (inlined later) the brick build took 0.15 % more instructions
 * (callgrind, cthead 2 and 8 MiB); like this 0.03 % fewer. */
#define SEAM_FN static inline __attribute__((always_inline))
#define T uint8_t
#define NAME(f) f##_u8
#include "cut/seam_tmpl.h"
#define T int8_t
#define NAME(f) f##_i8
#include "cut/seam_tmpl.h"
#define T uint16_t
#define NAME(f) f##_u16
#include "cut/seam_tmpl.h"
#define T int16_t
#define NAME(f) f##_i16
#include "cut/seam_tmpl.h"
#define T int32_t
#define NAME(f) f##_i32
#include "cut/seam_tmpl.h"

/* float32: differing bits count, as stored (so -0 against +0 does too); the seam in double */
#define SEAM_F32_TEXEL(xx)                      \
  do {                                          \
    f = ro[xx];                                 \
    e = rd[px[xx]];                             \
    if (memcmp(&f, &e, sizeof f)) {             \
      double dv = fabs((double)f - (double)e);  \
      (*count)++;                               \
      if (dv > *seam) *seam = dv;               \
    }                                           \
  } while (0)
SEAM_FN void seam_f32(const float *o, const float *d, const int64_t *px, const int64_t *py,
                      const int64_t *pz, int64_t T0, int64_t T1, int64_t T2, int64_t nx,
                      int64_t nxy, int64_t b, int64_t *count, double *seam) {
  float f, e;
  for (int64_t z = b; z <= T2 - 1 - b; z++)
    for (int64_t y = b; y <= T1 - 1 - b; y++) {
      const float *ro = o + T0 * (y + T1 * z), *rd = d + nx * py[y] + nxy * pz[z];
      if (z == b || z == T2 - 1 - b || y == b || y == T1 - 1 - b) {
        for (int64_t xx = b; xx <= T0 - 1 - b; xx++) SEAM_F32_TEXEL(xx);
      } else {
        SEAM_F32_TEXEL(b);
        SEAM_F32_TEXEL(T0 - 1 - b);
      }
    }
}
#undef SEAM_F32_TEXEL
#undef SEAM_FN

static void seam_pass(bctx *x, const hoct_volume *v, const int64_t T[3], double *out) {
  const hoct_volume *dec = x->dec;
  const int64_t *px = x->pos, *py = x->pos + x->poscap, *pz = x->pos + 2 * x->poscap;
  const int64_t T0 = T[0], T1 = T[1], T2 = T[2], nx = dec->dims[0], nxy = nx * dec->dims[1];
  int64_t b = x->c.b, cnt = 0;
  double seam = 0;
  switch (v->type) {
  case HOCT_UINT8:
    seam_u8(v->data, dec->data, px, py, pz, T0, T1, T2, nx, nxy, b, &cnt, &seam);
    break;
  case HOCT_INT8:
    seam_i8(v->data, dec->data, px, py, pz, T0, T1, T2, nx, nxy, b, &cnt, &seam);
    break;
  case HOCT_UINT16:
    seam_u16(v->data, dec->data, px, py, pz, T0, T1, T2, nx, nxy, b, &cnt, &seam);
    break;
  case HOCT_INT16:
    seam_i16(v->data, dec->data, px, py, pz, T0, T1, T2, nx, nxy, b, &cnt, &seam);
    break;
  case HOCT_INT32:
    seam_i32(v->data, dec->data, px, py, pz, T0, T1, T2, nx, nxy, b, &cnt, &seam);
    break;
  case HOCT_FLOAT32:
    seam_f32(v->data, dec->data, px, py, pz, T0, T1, T2, nx, nxy, b, &cnt, &seam);
    break;
  }
  *out = seam;
  x->seam_texels += cnt;
}

static hoct_status build_one(bctx *x, int64_t id, hoct_error *err) {
  const hoct_cut_node *n = &x->cut->nodes[id];
  const hoct_volume *dec = x->dec;
  int b = x->c.b;
  int64_t T[3] = {n->texels[0], n->texels[1], n->texels[2]};
  hoct_volume *v = NULL;
  hoct_status st = brick_alloc(dec, n, b, &v, err);
  if (st) return st;
  x->out->brick[id] = v;

  int64_t need = T[0] > T[1] ? T[0] : T[1];
  if (T[2] > need) need = T[2];
  if (need > x->poscap) {
    int64_t *p2 = util_realloc(x->pos, (size_t)need * 3 * sizeof *p2);
    if (p2) x->pos = p2;
    crun *r2 = p2 ? util_realloc(x->runs, (size_t)need * 3 * sizeof *r2) : NULL;
    if (r2) x->runs = r2;
    int64_t *d2 = r2 ? util_realloc(x->dx, (size_t)need * sizeof *d2) : NULL;
    if (d2) x->dx = d2;
    if (!p2 || !r2 || !d2) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
    x->poscap = need;
  }
  int64_t *pa[3] = {x->pos, x->pos + x->poscap, x->pos + 2 * x->poscap};
  for (int a = 0; a < 3; a++) {
    int64_t x0 = n->box[a], x1 = n->box[a + 3], sp = n->stride;
    int64_t tin = cut_lattice(x0, x1, sp);
    for (int64_t t = 0; t < T[a]; t++) pa[a][t] = texel_pos(x0, x1, sp, tin, dec->dims[a], t - b);
  }
  const int64_t *px = pa[0], *py = pa[1], *pz = pa[2];

  /* step 2: gather */
  size_t ts = x->ts;
  int64_t nx = dec->dims[0], nxy = nx * dec->dims[1];
  int contiguous = n->stride == 1 && px[T[0] - 1] - px[0] == T[0] - 1;
  unsigned char *o = v->data;
  const unsigned char *d = dec->data;
  for (int64_t z = 0; z < T[2]; z++)
    for (int64_t y = 0; y < T[1]; y++) {
      const unsigned char *row = d + (size_t)(nx * py[y] + nxy * pz[z]) * ts;
      if (contiguous) {
        /* rows of small bricks: two overlapping fixed-size moves instead of a call */
        const unsigned char *r = row + (size_t)px[0] * ts;
        size_t nb = (size_t)T[0] * ts;
        if (nb >= 16 && nb <= 32) {
          memcpy(o, r, 16);
          memcpy(o + nb - 16, r + nb - 16, 16);
        } else if (nb >= 8 && nb < 16) {
          memcpy(o, r, 8);
          memcpy(o + nb - 8, r + nb - 8, 8);
        } else {
          memcpy(o, r, nb);
        }
        o += nb;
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
  x->texels += T[0] * T[1] * T[2];

  /* step 3: the shell */
  int64_t nnb = 0;
  st = coarser_neighbours(x, id, &nnb, err);
  if (st) return st;
  if (!nnb) {
    x->out->seam[id] = 0;
    return HOCT_OK;
  }
  /* another worker may still be building a coarser neighbour (the order only puts it
   * earlier): wait for it; it never waits for this brick, so this cannot deadlock */
  for (int64_t q = 0; q < nnb; q++)
    if (bsync_wait(x->sync, x->nb[q])) {
      x->aborted = 1;
      return HOCT_OK;
    }
  /* coarser neighbours by increasing stride: each overwrites the texels it holds, so the
   * coarsest one's value is what stays */
  for (int64_t q = 1; q < nnb; q++)
    for (int64_t r = q; r > 0 && x->cut->nodes[x->nb[r - 1]].stride >
                                     x->cut->nodes[x->nb[r]].stride; r--) {
      int64_t tmp = x->nb[r]; x->nb[r] = x->nb[r - 1]; x->nb[r - 1] = tmp;
    }
  for (int64_t q = 0; q < nnb; q++) {
    const hoct_cut_node *m = &x->cut->nodes[x->nb[q]];
    const hoct_volume *mv = x->out->brick[x->nb[q]];
    int sh = __builtin_ctzll((unsigned long long)m->stride); /* strides are powers of two */
    region g; /* every field is set below: no zeroing per neighbour */
    g.cbits = x->cbits, g.snx = mv->dims[0], g.snxy = mv->dims[0] * mv->dims[1];
    g.dnx = T[0], g.dnxy = T[0] * T[1];
    int empty = 0;
    for (int a = 0; a < 3 && !empty; a++) {
      /* the texels whose positions lie in m's box (positions never decrease along an axis),
       * split into runs by the cell of m's lattice holding them: the cell starting at
       * lattice index min(floor((P - x0) / stride), last - 1), as a point lookup would */
      const int64_t *p = pa[a];
      int64_t r0, r1, m0 = m->box[a], m1 = m->box[a + 3];
      /* scans from the near end: a neighbour beyond one side holds a few texels there */
      if (m0 >= n->box[a + 3]) {
        r1 = T[a] - 1;
        while (r1 >= 0 && p[r1] > m1) r1--;
        r0 = r1 + 1;
        while (r0 > 0 && p[r0 - 1] >= m0) r0--;
      } else if (m1 <= n->box[a]) {
        r0 = 0;
        while (r0 < T[a] && p[r0] < m0) r0++;
        r1 = r0 - 1;
        while (r1 + 1 < T[a] && p[r1 + 1] <= m1) r1++;
      } else {
        r0 = 0, r1 = T[a] - 1;
        while (r0 < T[a] && p[r0] < m0) r0++;
        while (r1 >= 0 && p[r1] > m1) r1--;
      }
      if (r0 > r1) { empty = 1; break; }
      int64_t last = ((m1 - m0 + m->stride - 1) >> sh) - 1; /* lattice points - 2 */
      crun *rr = x->runs + a * x->poscap;
      int64_t k = 0;
      for (int64_t t = r0; t <= r1;) {
        /* a run: the texels before the cell's far side (all the rest in the last cell) */
        int64_t ci = (p[t] - m0) >> sh;
        if (ci > last) ci = last;
        int64_t lo = m0 + ci * m->stride, hi = lo + m->stride < m1 ? lo + m->stride : m1;
        int64_t lim = ci == last ? INT64_MAX : hi, t0 = t;
        if (!a)
          for (; t <= r1 && p[t] < lim; t++) x->dx[t] = p[t] - lo;
        else
          while (t <= r1 && p[t] < lim) t++;
        rr[k++] = (crun){t0, t - 1, ci + b, lo, hi - lo};
      }
      g.r[a] = rr;
      g.nr[a] = k;
      g.pos[a] = p;
    }
    if (empty) continue;
    /* cells are at most one stride wide */
    g.dx = x->dx;
    g.wide = (double)m->stride * (double)m->stride * (double)m->stride >=
             (double)((int64_t)1 << (60 - x->cbits));
    switch (v->type) {
    case HOCT_UINT8: region_u8(&g, mv->data, v->data); break;
    case HOCT_INT8: region_i8(&g, mv->data, v->data); break;
    case HOCT_UINT16: region_u16(&g, mv->data, v->data); break;
    case HOCT_INT16: region_i16(&g, mv->data, v->data); break;
    case HOCT_INT32: region_i32(&g, mv->data, v->data); break;
    case HOCT_FLOAT32: region_f32(&g, mv->data, v->data); break;
    }
  }

  /* step 4: the seam, over the node box's faces */
  seam_pass(x, v, T, &x->out->seam[id]);
  return HOCT_OK;
}

/* Bricks only read coarser bricks, which come earlier in the order: workers take the next
 * brick from a shared counter and wait (rarely, near a change of stride) for coarser
 * neighbours still in progress, instead of a thread start and a join per stride. The bricks
 * do not depend on who built them or when. */
typedef struct worker {
  bctx x;
  const int64_t *order; /* (stride, id) pairs */
  int64_t n;
  atomic_llong *next;
  hoct_status st;
  hoct_error err;
  pthread_t th;
} worker;

static void *work(void *arg) {
  worker *w = arg;
  while (!w->st && !w->x.aborted) {
    int64_t q = atomic_fetch_add_explicit(w->next, 1, memory_order_relaxed);
    if (q >= w->n) break;
    int64_t id = w->order[2 * q + 1];
    w->st = build_one(&w->x, id, &w->err);
    if (w->st || !w->x.aborted) bsync_post(w->x.sync, id, w->st != HOCT_OK);
  }
  return NULL;
}

static int worker_count(void) {
  long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n < 1 ? 1 : n > 16 ? 16 : (int)n;
}

hoct_status hoct_cut_build_bricks(const hoct_tree *t, const hoct_cut *cut, hoct_bricks **out,
                                  hoct_error *err) {
  *out = NULL;
  bctx x;
  memset(&x, 0, sizeof x);
  cut_ctx_from_cut(&x.c, t, cut);
  x.cut = cut;
  x.dec = hoct_tree_volume(t);
  if (!x.dec) return hoct_fail(err, HOCT_ERR_ARG, "the tree holds no decoded volume");
  switch (x.dec->type) {
  case HOCT_UINT8: case HOCT_INT8: x.cbits = 8; break;
  case HOCT_UINT16: case HOCT_INT16: x.cbits = 16; break;
  default: x.cbits = 32; break;
  }
  x.ts = hoct_type_size(x.dec->type);
  for (int q = 0; q < 4; q++) x.cache[q] = -1;
  hoct_status st = HOCT_OK;
  int64_t *order = NULL;
  cut_lookup lk = {0};
  hoct_bricks *bs = util_calloc(1, sizeof *bs);
  if (!bs) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  x.out = bs;
  int64_t n = cut->count;
  bs->count = n;
  bs->brick = util_calloc(n ? (size_t)n : 1, sizeof *bs->brick);
  bs->seam = util_calloc(n ? (size_t)n : 1, sizeof *bs->seam);
  order = util_malloc((n ? (size_t)n : 1) * 2 * sizeof *order);
  if (!bs->brick || !bs->seam || !order) {
    st = hoct_fail(err, HOCT_ERR_NOMEM, "out of memory (%lld bricks)", (long long)n);
    goto done;
  }
  st = cut_lookup_init(&lk, &x.c, cut, x.dec, err);
  if (st) goto done;
  if (lk.grid.id) x.grid = &lk.grid;
  else x.map = &lk.map;
  { /* (stride, id) by decreasing stride, then id: strides are powers of two */
    int64_t start[65] = {0};
    for (int64_t q = 0; q < n; q++) start[63 - __builtin_ctzll((unsigned long long)cut->nodes[q].stride) + 1]++;
    for (int k = 1; k < 65; k++) start[k] += start[k - 1];
    for (int64_t q = 0; q < n; q++) {
      int64_t *e = order + 2 * start[63 - __builtin_ctzll((unsigned long long)cut->nodes[q].stride)]++;
      e[0] = cut->nodes[q].stride;
      e[1] = q;
    }
  }
  /* small cuts are not worth a thread */
  int nw = n >= 32 ? worker_count() : 1;
  worker *ws = util_calloc((size_t)nw, sizeof *ws);
  bsync sy = {.done = util_malloc(n ? (size_t)n : 1)};
  atomic_llong next;
  atomic_init(&sy.failed, 0);
  atomic_init(&sy.waiting, 0);
  atomic_init(&next, 0);
  if (!ws || !sy.done) {
    free(ws);
    free(sy.done);
    st = hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
    goto done;
  }
  for (int64_t q = 0; q < n; q++) atomic_init(&sy.done[q], 0);
  pthread_mutex_init(&sy.mu, NULL);
  pthread_cond_init(&sy.cv, NULL);
  x.sync = &sy;
  for (int k = 0; k < nw && !st; k++) {
    ws[k].x = x;
    ws[k].x.seen = util_malloc((n ? (size_t)n : 1) * sizeof *ws[k].x.seen);
    if (!ws[k].x.seen) st = hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
    else memset(ws[k].x.seen, 0xff, (n ? (size_t)n : 1) * sizeof *ws[k].x.seen);
    ws[k].order = order;
    ws[k].n = n;
    ws[k].next = &next;
  }
  if (!st) {
    int started = 1;
    for (int k = 1; k < nw; k++) {
      if (pthread_create(&ws[k].th, NULL, work, &ws[k]) != 0) break;
      started++;
    }
    work(&ws[0]); /* with fewer threads than asked, the counter hands the rest to these */
    for (int k = 1; k < started; k++) pthread_join(ws[k].th, NULL);
    for (int k = 0; k < nw && !st; k++)
      if (ws[k].st) {
        st = ws[k].st;
        if (err) *err = ws[k].err;
      }
  }
  for (int k = 0; k < nw; k++) {
    bs->seam_texels += ws[k].x.seam_texels;
    bs->texels += ws[k].x.texels;
    free(ws[k].x.nb);
    free(ws[k].x.pos);
    free(ws[k].x.runs);
    free(ws[k].x.dx);
    free(ws[k].x.seen);
  }
  free(ws);
  pthread_cond_destroy(&sy.cv);
  pthread_mutex_destroy(&sy.mu);
  free(sy.done);
done:
  free(order);
  cut_lookup_free(&lk);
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
