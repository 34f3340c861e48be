/* Building a .hoct from a volume file in bounded memory (docs/large-scans.md): the same bytes
 * as reading the volume whole and calling hoct_tree_build, from windows of the input.
 *
 * The unit is a row of chunks (the chunk level's nodes with one j and k: 65 slices of 65 rows
 * of the volume, or fewer at its end). The build reads the input three times:
 *  0. whole slices in order: the lattice of chunk corners (every 64th sample along each axis
 *     and the last), the range and the values present; a compressed input is copied to a
 *     plain scratch file, which later passes read by rows;
 *  A. row by row, first to last: each chunk's own tree (the levels below the chunk level are
 *     those of a tree of depth 6 over the chunk's closed box) gives its part of the terminal
 *     cut and the predictor cost sums of its levels, and tells which ancestors it shows not to
 *     be within u_nodal of their corners' interpolation; the levels above follow top-down;
 *  B. the corner coder (codec.c, tree_codec_encode_io) asks for chunk 0's samples (the
 *     lattice), then for the rows from last to first, and spills each row's tokens to a
 *     scratch file; the records go to another, and the file is written from both.
 * Every full-size array (the samples, the decoded corners, the written marks) is address
 * space reserved without memory: a row's window takes memory while it is coded and goes
 * back after, but for the faces that rows still to come predict from. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "hoct/slab.h"
#include "tree/tree_internal.h"
#include "util/alloc.h"
#include "util/par.h"
#include "util/util.h"

#define CK 64 /* cells per chunk side */
#define CKL 6 /* its depth */

typedef struct bnd {
  const char *in, *out;
  hoct_slab_reader *rd;
  int plain;                  /* a compressed input's samples, copied (native, raster) */
  hoct_volume g;              /* dims, type, geometry */
  size_t ts;
  int64_t nx, ny, nz;
  int threads;
  util_par_pool *pool;
  hoct_tree *t;               /* the structure's bits only */
  int c;                      /* chunk level */
  int64_t nl[3], nlat;        /* lattice points per axis */
  double *lat;
  double vmin, vmax;
  int64_t nvals, *vals;       /* the values present, where few (8- and 16-bit types) */
  uint16_t *map;              /* value - type minimum: present (pass 0), then its index */
  hoct_type ict;              /* the indices' type */
  /* pass A */
  uint64_t (*cost)[2][CKL][4];
  uint8_t *ubad[TREE_MAX_DEPTH]; /* per node above the chunks: some sample is not within */
  double *umin[TREE_MAX_DEPTH], *umax[TREE_MAX_DEPTH];
  /* pass B */
  size_t vn;                  /* samples */
  void *orig, *oidx, *dec;
  uint8_t *w;
  int packed;                 /* this run codes the indices */
  /* several processes: this one reads and codes the slabs of chunks [ka, kb) of n2 */
  const tree_comm *cm;
  int64_t ka, kb, n2;
  int64_t zbase;              /* the first slice of the plain copy */
  int variant;                /* records files made so far (named apart) */
  int none;                   /* pass 0 read no slice (more processes than slabs) */
  char tok[32];               /* names this build's records files */
} bnd;

static hoct_status nomem(hoct_error *err) { return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory"); }

static hoct_status scratch_fail(const bnd *b, hoct_error *err) {
  return hoct_fail(err, HOCT_ERR_IO, "%s: cannot use a scratch file beside it: %s", b->out,
                   strerror(errno ? errno : EIO));
}

/* Rows [y0, y1) of slices [z0, z1) into the full-size array dst at their place. */
static hoct_status read_rows(bnd *b, int64_t z0, int64_t z1, int64_t y0, int64_t y1, void *dst,
                             hoct_error *err) {
  const size_t slice = (size_t)(b->nx * b->ny) * b->ts, row = (size_t)b->nx * b->ts;
  unsigned char *d = (unsigned char *)dst + (size_t)z0 * slice + (size_t)y0 * row;
  if (b->plain < 0) return hoct_slab_reader_read_rows(b->rd, z0, z1, y0, y1, d, slice, err);
  for (int64_t z = z0; z < z1; z++) {
    size_t n = (size_t)(y1 - y0) * row;
    off_t at = (off_t)((size_t)(z - b->zbase) * slice + (size_t)y0 * row);
    unsigned char *p = d + (size_t)(z - z0) * slice;
    for (size_t done = 0; done < n;) {
      ssize_t k = pread(b->plain, p + done, n - done, at + (off_t)done);
      if (k < 0 && errno == EINTR) continue;
      if (k <= 0) return scratch_fail(b, err);
      done += (size_t)k;
    }
  }
  return HOCT_OK;
}

static int on_lattice(int64_t x, int64_t n) { return x % CK == 0 || x == n - 1; }
static int64_t lat_index(int64_t x, int64_t n, int64_t nl) {
  (void)n;
  return x % CK == 0 ? x / CK : nl - 1;
}

/* ---- pass 0 ------------------------------------------------------------------------------ */

/* The process owning slice z. */
static int owner(const bnd *b, int64_t z) {
  int64_t k = z / CK < b->n2 ? z / CK : b->n2 - 1;
  for (int r = 0; r < b->cm->size; r++)
    if (k < (int64_t)(r + 1) * b->n2 / b->cm->size) return r;
  return b->cm->size - 1;
}

/* Every process's lattice planes, range (none: nothing read) and values present, for all. */
static hoct_status join0(bnd *b, int none, int few, hoct_error *err) {
  const tree_comm *cm = b->cm;
  const size_t ln = (size_t)b->nlat * sizeof *b->lat;
  double *all = util_malloc(ln * (size_t)cm->size);
  double mine[3] = {none ? 1 : 0, b->vmin, b->vmax}, *rg = util_malloc(sizeof mine * (size_t)cm->size);
  hoct_status st = all && rg ? HOCT_OK : nomem(err);
  if (!st) st = cm->gather(cm->ctx, b->lat, all, ln, err);
  if (!st) st = cm->gather(cm->ctx, mine, rg, sizeof mine, err);
  if (!st && few)
    st = cm->bor(cm->ctx, (uint8_t *)b->map, ((size_t)1 << tree_type_bits(b->g.type)) * sizeof *b->map, err);
  if (!st) {
    const int64_t plane = b->nl[0] * b->nl[1];
    for (int64_t kz = 0; kz < b->nl[2]; kz++) {
      int64_t z = kz == b->nl[2] - 1 ? b->nz - 1 : kz * CK;
      memcpy(b->lat + kz * plane, all + (size_t)owner(b, z) * (size_t)b->nlat + kz * plane,
             (size_t)plane * sizeof *b->lat);
    }
    /* in rank order, as one process would have met them */
    int first = 1;
    for (int r = 0; r < cm->size; r++) {
      const double *q = rg + 3 * r;
      if (q[0]) continue;
      if (first || q[1] < b->vmin) b->vmin = q[1];
      if (first || q[2] > b->vmax) b->vmax = q[2];
      first = 0;
    }
  }
  free(all);
  free(rg);
  return st;
}

static hoct_status pass0(bnd *b, int64_t memory, hoct_error *err) {
  const size_t slice = (size_t)(b->nx * b->ny) * b->ts;
  int64_t S = (int64_t)((memory / 4 < (8 << 20) ? memory / 4 : (8 << 20)) / (int64_t)slice);
  if (S < 1) S = 1;
  if (S > b->nz) S = b->nz;
  unsigned char *buf = util_malloc((size_t)S * slice);
  if (!buf) return nomem(err);
  const int bits = tree_type_bits(b->g.type);
  const int few = bits == 8 || bits == 16;
  const int64_t lo = (int64_t)hoct_type_min(b->g.type);
  if (few && !(b->map = util_calloc((size_t)1 << bits, sizeof *b->map))) {
    free(buf);
    return nomem(err);
  }
  if (hoct_slab_reader_compressed(b->rd) && (b->plain = util_scratch_open(b->out)) < 0) {
    free(buf);
    return scratch_fail(b, err);
  }
  hoct_status st = HOCT_OK;
  int first = 1;
  /* this process's slices [zo0, zo1), and the plain copy's [zo0, zr1): up to the slice after
   * them, the low plane of the next process's slabs */
  const int64_t zo0 = b->ka * CK, zo1 = b->kb >= b->n2 ? b->nz : b->kb * CK;
  const int64_t zr1 = b->ka >= b->kb ? zo0 : zo1 < b->nz ? zo1 + 1 : b->nz;
  b->zbase = zo0;
  for (int64_t z0 = zo0; !st && z0 < zr1; z0 += S) {
    int64_t z1 = z0 + S < zr1 ? z0 + S : zr1;
    if ((st = hoct_slab_reader_read(b->rd, z0, z1, buf, (size_t)S * slice, err))) break;
    if (b->plain >= 0) {
      size_t n = (size_t)(z1 - z0) * slice;
      for (size_t done = 0; done < n;) {
        ssize_t k = pwrite(b->plain, buf + done, n - done, (off_t)((size_t)(z0 - zo0) * slice + done));
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) {
          st = scratch_fail(b, err);
          break;
        }
        done += (size_t)k;
      }
      if (st) break;
    }
    if (z0 >= zo1) break; /* the next process's plane: copied, not counted */
    if (z1 > zo1) z1 = zo1;
    const hoct_volume v = {.dims = {b->nx, b->ny, z1 - z0}, .type = b->g.type, .data = buf};
    double mn, mx;
    hoct_volume_range(&v, &mn, &mx);
    /* the order of hoct_volume_range's comparisons, slab after slab */
    if (first || mn < b->vmin) b->vmin = mn;
    if (first || mx > b->vmax) b->vmax = mx;
    first = 0;
    const int64_t m = (z1 - z0) * b->nx * b->ny;
    if (few)
      for (int64_t i = 0; i < m; i++) b->map[(int64_t)tree_typed_get(b->g.type, buf, i) - lo] = 1;
    for (int64_t z = z0; z < z1; z++) {
      if (!on_lattice(z, b->nz)) continue;
      const int64_t kz = lat_index(z, b->nz, b->nl[2]);
      for (int64_t y = 0; y < b->ny; y++) {
        if (!on_lattice(y, b->ny)) continue;
        const int64_t ky = lat_index(y, b->ny, b->nl[1]);
        for (int64_t x = 0; x < b->nx; x++)
          if (on_lattice(x, b->nx))
            b->lat[lat_index(x, b->nx, b->nl[0]) + b->nl[0] * (ky + b->nl[1] * kz)] =
                tree_typed_get(b->g.type, buf, x + b->nx * (y + b->ny * (z - z0)));
      }
    }
  }
  free(buf);
  b->none = first;
  return st;
}

/* The values present, where they are few (tree_values_few: the ordinary build's rule). */
static hoct_status choose_values(bnd *b, hoct_error *err) {
  if (!b->map) return HOCT_OK;
  b->vals = util_malloc(((size_t)1 << tree_type_bits(b->g.type)) * sizeof *b->vals);
  if (!b->vals) return nomem(err);
  b->nvals = tree_values_few(b->g.type, b->map, b->vals);
  if (!b->nvals) {
    free(b->map);
    free(b->vals);
    b->map = NULL;
    b->vals = NULL;
  }
  b->ict = b->nvals > 256 ? HOCT_UINT16 : HOCT_UINT8;
  return HOCT_OK;
}

/* ---- pass A ------------------------------------------------------------------------------ */

/* The chunk x's closed box. */
static void chunk_box(const bnd *b, int64_t x, int64_t lo[3], int64_t hi[3], int64_t ci[3]) {
  const tree_level *cl = &b->t->lv[b->c];
  ci[0] = x % cl->n[0];
  ci[1] = x / cl->n[0] % cl->n[1];
  ci[2] = x / (cl->n[0] * cl->n[1]);
  tree_box bx;
  tree_node_box(b->t, b->c, ci[0], ci[1], ci[2], &bx);
  lo[0] = bx.x0, lo[1] = bx.y0, lo[2] = bx.z0;
  hi[0] = bx.x1, hi[1] = bx.y1, hi[2] = bx.z1;
}

/* The index copy of n samples. */
static void to_index(const bnd *b, const void *src, void *dst, int64_t n) {
  const int64_t lo = (int64_t)hoct_type_min(b->g.type);
  for (int64_t i = 0; i < n; i++) {
    uint16_t k = b->map[(int64_t)tree_typed_get(b->g.type, src, i) - lo];
    if (b->ict == HOCT_UINT16) ((uint16_t *)dst)[i] = k;
    else ((uint8_t *)dst)[i] = (uint8_t)k;
  }
}

typedef struct chunk_a {
  hoct_tree *lt;    /* the chunk's own tree */
  uint64_t bad;     /* bit m: the ancestor at level m is not within u_nodal here */
  double mn, mx;
  hoct_status st;
  hoct_error err;
} chunk_a;

typedef struct rowa {
  bnd *b;
  int64_t first;
  chunk_a *ca;
} rowa;

static void pass_a_chunk(void *ctx, size_t task, int worker) {
  (void)worker;
  rowa *r = ctx;
  bnd *b = r->b;
  chunk_a *a = &r->ca[task];
  const int64_t x = r->first + (int64_t)task;
  int64_t lo[3], hi[3], ci[3];
  chunk_box(b, x, lo, hi, ci);
  hoct_volume *v = NULL, *vi = NULL;
  a->st = hoct_volume_create((int64_t[3]){hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1},
                             b->g.type, &v, &a->err);
  if (a->st) return;
  const int64_t *e = v->dims;
  for (int64_t z = 0; z < e[2]; z++)
    for (int64_t y = 0; y < e[1]; y++)
      memcpy((char *)v->data + (size_t)(e[0] * (y + e[1] * z)) * b->ts,
             (const char *)b->orig + (size_t)(lo[0] + b->nx * (lo[1] + y + b->ny * (lo[2] + z))) * b->ts,
             (size_t)e[0] * b->ts);
  hoct_tree *lt = a->lt = util_calloc(1, sizeof *lt);
  if (!lt) {
    a->st = nomem(&a->err);
    goto out;
  }
  tree_init_geometry_depth(lt, v, CKL);
  lt->u = b->t->u;
  lt->u_nodal = b->t->u_nodal;
  lt->u_quant = b->t->u_quant;
  if ((a->st = tree_alloc_levels(lt, &a->err))) goto out;
  tree_minmax(lt, v);
  if ((a->st = tree_select_cut(lt, v, NULL, &a->err))) goto out;
  a->mn = tree_typed_get(b->g.type, lt->lv[0].min, 0);
  a->mx = tree_typed_get(b->g.type, lt->lv[0].max, 0);
  if (b->g.type == HOCT_FLOAT32) hoct_volume_range(v, &a->mn, &a->mx);
  if (b->g.type != HOCT_FLOAT32) {
    uint64_t(*cost)[CKL][4] = b->cost[x];
    memset(cost, 0, sizeof b->cost[x]);
    const int64_t z0[3] = {0, 0, 0}, e1[3] = {e[0] - 1, e[1] - 1, e[2] - 1};
    for (int l = 0; l < CKL; l++) tree_prefer_box(lt, b->g.type, v->data, l, z0, e1, cost[0][l]);
    if (b->nvals) {
      if ((a->st = hoct_volume_create(e, b->ict, &vi, &a->err))) goto out;
      to_index(b, v->data, vi->data, hoct_volume_count(v));
      for (int l = 0; l < CKL; l++) tree_prefer_box(lt, b->ict, vi->data, l, z0, e1, cost[1][l]);
    }
  }
  /* the ancestors, where no chunk before has shown them not within */
  for (int m = 0; m < b->c; m++) {
    const int sh = b->c - m;
    const tree_level *ul = &b->t->lv[m];
    const int64_t ui = tree_node_index(ul, ci[0] >> sh, ci[1] >> sh, ci[2] >> sh);
    if (b->ubad[m][ui]) continue;
    tree_box nb;
    tree_node_box(b->t, m, ci[0] >> sh, ci[1] >> sh, ci[2] >> sh, &nb);
    double cv[8];
    for (int q = 0; q < 8; q++) {
      int64_t px = q & 1 ? nb.x1 : nb.x0, py = q & 2 ? nb.y1 : nb.y0, pz = q & 4 ? nb.z1 : nb.z0;
      cv[q] = b->lat[lat_index(px, b->nx, b->nl[0]) +
                     b->nl[0] * (lat_index(py, b->ny, b->nl[1]) + b->nl[1] * lat_index(pz, b->nz, b->nl[2]))];
    }
    if (!tree_part_within(v, lo, &nb, cv, b->t->u_nodal)) a->bad |= (uint64_t)1 << m;
  }
out:
  hoct_volume_free(v);
  hoct_volume_free(vi);
}

/* The chunk's own tree's bits into the whole tree's levels below the chunk level. */
static void put_bits(bnd *b, int64_t x, const hoct_tree *lt) {
  int64_t lo[3], hi[3], ci[3];
  chunk_box(b, x, lo, hi, ci);
  for (int l = 0; l < CKL; l++) {
    const tree_level *ll = &lt->lv[l];
    tree_level *gl = &b->t->lv[b->c + l];
    const int64_t o[3] = {lo[0] / gl->size, lo[1] / gl->size, lo[2] / gl->size};
    int64_t idx = 0;
    for (int64_t k = 0; k < ll->n[2]; k++)
      for (int64_t j = 0; j < ll->n[1]; j++)
        for (int64_t i = 0; i < ll->n[0]; i++, idx++) {
          if (!tree_bit(ll->active, idx)) continue;
          int64_t gi = tree_node_index(gl, o[0] + i, o[1] + j, o[2] + k);
          tree_bit_set(gl->active, gi);
          if (tree_bit(ll->terminal, idx)) tree_bit_set(gl->terminal, gi);
        }
  }
}

static void clear_bits(bnd *b, int64_t x) {
  int64_t lo[3], hi[3], ci[3];
  chunk_box(b, x, lo, hi, ci);
  for (int l = b->c; l < b->t->L; l++) {
    tree_level *gl = &b->t->lv[l];
    const int64_t s = gl->size;
    for (int64_t k = lo[2] / s; k < (hi[2] + s - 1) / s && k < gl->n[2]; k++)
      for (int64_t j = lo[1] / s; j < (hi[1] + s - 1) / s && j < gl->n[1]; j++)
        for (int64_t i = lo[0] / s; i < (hi[0] + s - 1) / s && i < gl->n[0]; i++) {
          int64_t gi = tree_node_index(gl, i, j, k);
          gl->active[gi >> 3] &= (uint8_t)~(1u << (gi & 7));
          gl->terminal[gi >> 3] &= (uint8_t)~(1u << (gi & 7));
        }
  }
}

/* What every process found in pass A, for all: the cut below the chunks, the chunks' cost
 * sums, and the nodes above them that some chunk is not within or whose range it holds. */
static hoct_status joina(bnd *b, hoct_status st, hoct_error *err) {
  const tree_comm *cm = b->cm;
  if ((st = cm->agree(cm->ctx, st, err))) return st;
  hoct_tree *t = b->t;
  for (int l = b->c; !st && l < t->L; l++) {
    size_t n = (size_t)t->lv[l].count / 8 + 1;
    if (!(st = cm->bor(cm->ctx, t->lv[l].active, n, err)))
      st = cm->bor(cm->ctx, t->lv[l].terminal, n, err);
  }
  if (!st)
    st = cm->sum(cm->ctx, (uint64_t *)b->cost, (size_t)t->lv[b->c].count * sizeof *b->cost / 8, err);
  for (int m = 0; !st && m < b->c; m++) {
    size_t n = (size_t)t->lv[m].count;
    double *all = util_malloc(2 * n * sizeof(double) * (size_t)cm->size), *mine = util_malloc(2 * n * sizeof(double));
    if (!all || !mine) st = nomem(err);
    if (!st) st = cm->bor(cm->ctx, b->ubad[m], n, err);
    if (!st) {
      memcpy(mine, b->umin[m], n * sizeof(double));
      memcpy(mine + n, b->umax[m], n * sizeof(double));
      st = cm->gather(cm->ctx, mine, all, 2 * n * sizeof(double), err);
    }
    for (int r = 0; !st && r < cm->size; r++)
      for (size_t i = 0; i < n; i++) {
        double mn = all[(size_t)r * 2 * n + i], mx = all[(size_t)r * 2 * n + n + i];
        if (isnan(mn)) continue;
        if (r == 0 || isnan(b->umin[m][i]) || mn < b->umin[m][i]) b->umin[m][i] = mn;
        if (r == 0 || isnan(b->umax[m][i]) || mx > b->umax[m][i]) b->umax[m][i] = mx;
      }
    free(all);
    free(mine);
  }
  return st;
}

/* Row r's window [lo, hi] of the volume: rows and slices of its chunks' closed boxes. */
static void row_window(const bnd *b, int64_t r, int64_t *y0, int64_t *y1, int64_t *z0, int64_t *z1) {
  const tree_level *cl = &b->t->lv[b->c];
  int64_t j = r % cl->n[1], k = r / cl->n[1];
  *y0 = j * CK;
  *y1 = (j + 1) * CK < b->ny - 1 ? (j + 1) * CK : b->ny - 1;
  *z0 = k * CK;
  *z1 = (k + 1) * CK < b->nz - 1 ? (k + 1) * CK : b->nz - 1;
}

/* Gives back the pages of bytes of rows [y0, y1] of slices [z0, z1] of a full-size array. */
static void drop_rows(const bnd *b, void *arr, size_t es, int64_t y0, int64_t y1, int64_t z0,
                      int64_t z1) {
  if (y0 > y1 || z0 > z1) return;
  if (y0 == 0 && y1 == b->ny - 1) { /* whole slices: one range, or the pages that straddle
                                       two slices would stay */
    util_vm_drop(arr, (size_t)(b->nx * b->ny * z0) * es, (size_t)(b->nx * b->ny * (z1 - z0 + 1)) * es);
    return;
  }
  for (int64_t z = z0; z <= z1; z++)
    util_vm_drop(arr, (size_t)(b->nx * (y0 + b->ny * z)) * es,
                 (size_t)(b->nx * (y1 - y0 + 1)) * es);
}

static hoct_status pass_a(bnd *b, hoct_error *err) {
  const tree_level *cl = &b->t->lv[b->c];
  const int64_t rowlen = cl->n[0];
  chunk_a *ca = util_calloc((size_t)rowlen, sizeof *ca);
  hoct_status st = ca ? HOCT_OK : nomem(err);
  const int64_t r0 = b->ka * cl->n[1], r1 = b->kb * cl->n[1];
  for (int64_t r = r0; ca && !st && r < r1; r++) {
    int64_t y0, y1, z0, z1;
    row_window(b, r, &y0, &y1, &z0, &z1);
    if ((st = read_rows(b, z0, z1 + 1, y0, y1 + 1, b->orig, err))) break;
    memset(ca, 0, (size_t)rowlen * sizeof *ca);
    rowa ra = {b, r * rowlen, ca};
    util_par_pool_run(b->pool, (size_t)rowlen, pass_a_chunk, &ra);
    for (int64_t i = 0; i < rowlen; i++) {
      chunk_a *a = &ca[i];
      if (a->st && !st) {
        st = a->st;
        *err = a->err;
      }
      if (!st) {
        const int64_t x = r * rowlen + i;
        int64_t lo[3], hi[3], ci[3];
        chunk_box(b, x, lo, hi, ci);
        put_bits(b, x, a->lt);
        for (int m = 0; m < b->c; m++) {
          const int sh = b->c - m;
          const int64_t ui = tree_node_index(&b->t->lv[m], ci[0] >> sh, ci[1] >> sh, ci[2] >> sh);
          if (a->bad >> m & 1) b->ubad[m][ui] = 1;
          if (isnan(b->umin[m][ui]) || a->mn < b->umin[m][ui]) b->umin[m][ui] = a->mn;
          if (isnan(b->umax[m][ui]) || a->mx > b->umax[m][ui]) b->umax[m][ui] = a->mx;
        }
      }
      hoct_tree_free(a->lt);
    }
    drop_rows(b, b->orig, b->ts, 0, y1, z0, z1); /* the next row reads its first row again */
  }
  free(ca);
  if (b->cm) st = joina(b, st, err);
  if (st) return st;
  /* the levels above the chunks, top-down (tree_select_cut's rule), then the chunks' own */
  hoct_tree *t = b->t;
  for (int m = 0; m <= b->c; m++) {
    tree_level *lv = &t->lv[m];
    const tree_level *p = m > 0 ? &t->lv[m - 1] : NULL;
    for (int64_t k = 0; k < lv->n[2]; k++)
      for (int64_t j = 0; j < lv->n[1]; j++)
        for (int64_t i = 0; i < lv->n[0]; i++) {
          int64_t idx = tree_node_index(lv, i, j, k);
          int on = 1;
          if (p) {
            int64_t pi = tree_node_index(p, i >> 1, j >> 1, k >> 1);
            on = tree_bit(p->active, pi) && !tree_bit(p->terminal, pi);
          }
          if (m == b->c) {
            if (!on) clear_bits(b, idx);
            continue;
          }
          if (!on) continue;
          tree_bit_set(lv->active, idx);
          if (b->umin[m][idx] == b->umax[m][idx] || !b->ubad[m][idx]) tree_bit_set(lv->terminal, idx);
        }
  }
  return HOCT_OK;
}

/* The predictor flags below the chunk level: the cost sums of the chunks that code. */
static void pick_flags(const bnd *b, int packed, uint64_t *cubic, uint64_t *facex) {
  *cubic = *facex = 0;
  if (b->g.type == HOCT_FLOAT32 && !packed) return;
  const tree_level *cl = &b->t->lv[b->c];
  for (int l = 0; l < CKL; l++) {
    uint64_t sum[4] = {0, 0, 0, 0};
    for (int64_t x = 0; x < cl->count; x++)
      if (tree_bit(cl->active, x) && !tree_bit(cl->terminal, x))
        for (int q = 0; q < 4; q++) sum[q] += b->cost[x][packed][l][q];
    int pick = tree_prefer_pick(sum);
    if (pick & 1) *cubic |= (uint64_t)1 << (b->c + l);
    if (pick & 2) *facex |= (uint64_t)1 << (b->c + l);
  }
}

/* ---- pass B ------------------------------------------------------------------------------ */

static size_t code_size(const bnd *b) { return b->packed ? hoct_type_size(b->ict) : b->ts; }

static void put_code(const bnd *b, void *arr, int64_t at, double v) {
  if (!b->packed) {
    tree_typed_set(b->g.type, arr, at, v);
    return;
  }
  uint16_t k = b->map[(int64_t)v - (int64_t)hoct_type_min(b->g.type)];
  if (b->ict == HOCT_UINT16) ((uint16_t *)arr)[at] = k;
  else ((uint8_t *)arr)[at] = (uint8_t)k;
}

static hoct_status load(void *ctx, int64_t r, hoct_error *err) {
  bnd *b = ctx;
  void *o = b->packed ? b->oidx : b->orig;
  if (r < 0) {
    for (int64_t k = 0; k < b->nl[2]; k++)
      for (int64_t j = 0; j < b->nl[1]; j++)
        for (int64_t i = 0; i < b->nl[0]; i++) {
          int64_t x = i == b->nl[0] - 1 ? b->nx - 1 : i * CK, y = j == b->nl[1] - 1 ? b->ny - 1 : j * CK,
                  z = k == b->nl[2] - 1 ? b->nz - 1 : k * CK;
          put_code(b, o, x + b->nx * (y + b->ny * z), b->lat[i + b->nl[0] * (j + b->nl[1] * k)]);
        }
    return HOCT_OK;
  }
  int64_t y0, y1, z0, z1;
  row_window(b, r, &y0, &y1, &z0, &z1);
  hoct_status st = read_rows(b, z0, z1 + 1, y0, y1 + 1, b->orig, err);
  if (st || !b->packed) return st;
  const size_t is = hoct_type_size(b->ict);
  for (int64_t z = z0; z <= z1; z++) {
    size_t at = (size_t)(b->nx * (y0 + b->ny * z));
    to_index(b, (const char *)b->orig + at * b->ts, (char *)b->oidx + at * is, b->nx * (y1 - y0 + 1));
  }
  drop_rows(b, b->orig, b->ts, y0, y1, z0, z1);
  return HOCT_OK;
}

/* Slice z into the coder's samples (the next process's low plane). */
static hoct_status load_plane(void *ctx, int64_t z, hoct_error *err) {
  bnd *b = ctx;
  hoct_status st = read_rows(b, z, z + 1, 0, b->ny, b->orig, err);
  if (st || !b->packed) return st;
  size_t at = (size_t)(b->nx * b->ny * z);
  to_index(b, (const char *)b->orig + at * b->ts, (char *)b->oidx + at * hoct_type_size(b->ict),
           b->nx * b->ny);
  return HOCT_OK;
}

static hoct_status sum_all(void *ctx, uint64_t *v, size_t n, hoct_error *err) {
  const bnd *b = ctx;
  return b->cm->sum(b->cm->ctx, v, n, err);
}

/* The records file of process `rank`, variant v: named where several processes share it. */
static void rec_name(const bnd *b, int rank, int v, char *out, size_t n) {
  const char *slash = strrchr(b->out, '/');
  snprintf(out, n, "%.*s.%s.hoct-mpi-%s-%d-%d", slash ? (int)(slash - b->out + 1) : 0, b->out,
           slash ? slash + 1 : b->out, b->tok, v, rank);
}

/* Row r is coded: what it and the rows after it (j higher, then k higher) held goes, but for
 * its low faces (row y0 and slice z0), which the rows still to come predict from. Whole rows
 * to the volume's end go, so that no page that straddles two windows stays. */
static void done(void *ctx, int64_t r) {
  bnd *b = ctx;
  int64_t y0, y1, z0, z1;
  row_window(b, r, &y0, &y1, &z0, &z1);
  drop_rows(b, b->packed ? b->oidx : b->orig, code_size(b), y0, b->ny - 1, z0, z1);
  const int64_t ya = y0 == 0 ? 0 : y0 + 1; /* the slab's first row: its slices are done */
  drop_rows(b, b->dec, code_size(b), ya, b->ny - 1, z0 + 1, z1);
  drop_rows(b, b->w, 1, ya, b->ny - 1, z0 + 1, z1);
}

/* One coding of the corners: the section's head into head, the records into a scratch file. */
typedef struct coded {
  file_wbuf head;
  int rec_fd;
  uint64_t rec_bytes;         /* this process's */
  uint64_t all_bytes;         /* every process's */
  uint32_t rec_crc;           /* of all the records */
  int64_t count;
  int variant;
  char name[4200];            /* the records file's name, until rank 0 has opened it */
  int *recs, nrec;            /* rank 0: every process's records file */
} coded;

static void coded_free(coded *k) {
  file_wbuf_free(&k->head);
  if (k->rec_fd >= 0) close(k->rec_fd);
  k->rec_fd = -1;
  if (k->name[0]) unlink(k->name);
  k->name[0] = 0;
  for (int r = 0; r < k->nrec; r++) close(k->recs[r]);
  free(k->recs);
  k->recs = NULL;
  k->nrec = 0;
}

static hoct_status pass_b(bnd *b, int packed, coded *k, hoct_error *err) {
  memset(k, 0, sizeof *k);
  k->rec_fd = -1;
  b->packed = packed;
  const size_t cs = code_size(b);
  b->dec = util_vm_reserve(b->vn * cs);
  b->w = util_vm_reserve(b->vn);
  if (packed) b->oidx = util_vm_reserve(b->vn * cs);
  tree_enc_io io = {0};
  io.ctx = b;
  pick_flags(b, packed, &io.cubic, &io.facex);
  io.load = load;
  io.done = done;
  io.spill_fd = -1;
  hoct_status st = !b->dec || !b->w || (packed && !b->oidx) ? nomem(err) : HOCT_OK;
  if (!st && (io.spill_fd = util_scratch_open(b->out)) < 0) st = scratch_fail(b, err);
  if (b->cm) {
    /* every process's records file gets a name until rank 0 has opened them all, after
     * which a build that is stopped leaves nothing behind */
    if ((st = b->cm->agree(b->cm->ctx, st, err))) goto out;
    k->variant = b->variant++;
    rec_name(b, b->cm->rank, k->variant, k->name, sizeof k->name);
    k->rec_fd = open(k->name, O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (k->rec_fd < 0) k->name[0] = 0;
    st = b->cm->agree(b->cm->ctx, k->rec_fd < 0 ? scratch_fail(b, err) : HOCT_OK, err);
    if (!st && b->cm->rank == 0) {
      if (!(k->recs = util_malloc((size_t)b->cm->size * sizeof *k->recs))) st = nomem(err);
      for (int r = 0; !st && r < b->cm->size; r++) {
        char name[4200];
        rec_name(b, r, k->variant, name, sizeof name);
        k->recs[r] = r ? open(name, O_RDONLY | O_CLOEXEC) : dup(k->rec_fd);
        if (k->recs[r] < 0) st = scratch_fail(b, err);
        else k->nrec = r + 1;
      }
    }
    st = b->cm->agree(b->cm->ctx, st, err);
    if (k->name[0]) unlink(k->name);
    k->name[0] = 0;
    if (st) goto out;
    const tree_level *cl = &b->t->lv[b->c];
    io.row0 = b->ka * cl->n[1];
    io.row1 = b->kb * cl->n[1];
    io.plane = b->ka < b->kb && b->kb < b->n2 ? b->kb : -1;
    io.rank0 = b->cm->rank == 0;
    io.load_plane = load_plane;
    io.sum = sum_all;
  } else if (!st && (k->rec_fd = util_scratch_open(b->out)) < 0)
    st = scratch_fail(b, err);
  if (st) goto out;
  io.rec_fd = k->rec_fd;
  b->t->written = b->w;
  st = tree_codec_encode_io(b->t, packed ? b->ict : b->g.type, packed ? b->oidx : b->orig, b->dec,
                            b->threads, packed ? b->vals : NULL, b->nvals, &io, &k->head,
                            &k->count, err);
  b->t->written = NULL;
  k->rec_bytes = k->all_bytes = io.rec_bytes;
  k->rec_crc = io.rec_crc;
  /* on disk before rank 0 copies them (a file system shared by several machines) */
  if (!st && b->cm && fsync(k->rec_fd) != 0) st = scratch_fail(b, err);
  if (!st && b->cm) st = sum_all(b, &k->all_bytes, 1, err);
out:
  if (io.spill_fd >= 0) close(io.spill_fd);
  util_vm_free(b->dec, b->vn * cs);
  util_vm_free(b->w, b->vn);
  util_vm_free(b->oidx, b->vn * cs);
  b->dec = b->oidx = NULL;
  b->w = NULL;
  /* the rows of faces kept to the end (the first row's low faces) went with the arrays */
  util_vm_drop(b->orig, 0, b->vn * b->ts);
  return st;
}

/* ---- the build ---------------------------------------------------------------------------- */

static void bnd_free_tree(bnd *b) {
  hoct_tree_free(b->t);
  b->t = NULL;
  for (int m = 0; m < TREE_MAX_DEPTH; m++) {
    free(b->ubad[m]);
    free(b->umin[m]);
    free(b->umax[m]);
    b->ubad[m] = NULL;
    b->umin[m] = b->umax[m] = NULL;
  }
}

/* One build of the structure and corners, exact: with the octree of u = 0. */
static hoct_status build_once(bnd *b, const hoct_build_opts *o, int exact, coded *k,
                              hoct_error *err) {
  hoct_tree *t = b->t = util_calloc(1, sizeof *t);
  if (!t) return nomem(err);
  tree_init_geometry(t, &b->g);
  tree_split_u(t, o);
  if (exact) t->u_nodal = 0;
  t->vmin = b->vmin;
  t->vmax = b->vmax;
  b->c = tree_chunk_level(t);
  hoct_status st = tree_alloc_bits(t, err);
  for (int m = 0; !st && m < b->c; m++) {
    size_t n = (size_t)t->lv[m].count;
    b->ubad[m] = util_calloc(n, 1);
    b->umin[m] = util_malloc(n * sizeof(double));
    b->umax[m] = util_malloc(n * sizeof(double));
    if (!b->ubad[m] || !b->umin[m] || !b->umax[m]) st = nomem(err);
    else
      for (size_t i = 0; i < n; i++) b->umin[m][i] = b->umax[m][i] = NAN;
  }
  if (!st) st = pass_a(b, err);
  if (!st && o->progress && o->progress(o->progress_ctx, "corner samples", 0))
    st = hoct_fail(err, HOCT_ERR_ARG, "cancelled");
  if (!st) st = pass_b(b, 0, k, err);
  t->corners_exact = 0;
  /* with an exact octree, where the values present are few: the smaller section of the two */
  if (!st && b->nvals && t->u_nodal == 0) {
    coded alt;
    st = pass_b(b, 1, &alt, err);
    if (!st && alt.head.len + alt.all_bytes < k->head.len + k->all_bytes) {
      coded tmp = *k;
      *k = alt;
      alt = tmp;
      t->corners_exact = 1;
    }
    coded_free(&alt);
  }
  if (!st) {
    t->stored_samples = k->count;
    st = tree_encode_sections(t, o->level, err);
  }
  if (!st) {
    t->file_bytes += (int64_t)k->all_bytes + (int64_t)k->head.len;
    t->section_bytes[4] += (int64_t)k->all_bytes + (int64_t)k->head.len;
  }
  return st;
}

/* The file, from the sections and the records: every process's file in rank order (rank 0
 * writes; the others wait for its verdict). */
static hoct_status write_out(bnd *b, coded *k, hoct_error *err) {
  hoct_tree *t = b->t;
  file_wbuf_free(&t->sec_corners);
  t->sec_corners = k->head;
  memset(&k->head, 0, sizeof k->head);
  const int np = b->cm ? b->cm->size : 1;
  int *fd = util_calloc((size_t)np, sizeof *fd);
  uint64_t *len = util_calloc((size_t)np, sizeof *len);
  hoct_status st = fd && len ? HOCT_OK : nomem(err);
  if (!st && b->cm) st = b->cm->gather(b->cm->ctx, &k->rec_bytes, len, sizeof *len, err);
  else if (len) len[0] = k->rec_bytes;
  if (!st && (!b->cm || b->cm->rank == 0)) {
    for (int r = 0; r < np; r++) fd[r] = b->cm ? k->recs[r] : k->rec_fd;
    file_tail tail = {np, fd, len,
                      file_crc32_combine(file_crc32(t->sec_corners.data, t->sec_corners.len),
                                         k->rec_crc, k->all_bytes)};
    st = tree_save_tail(t, b->out, &tail, err);
  }
  if (b->cm) st = b->cm->agree(b->cm->ctx, st, err);
  free(fd);
  free(len);
  return st;
}

static hoct_status bounded(bnd *b, const hoct_build_opts *o, hoct_tree_info *info,
                           hoct_error *err) {
  const hoct_volume *g = hoct_slab_reader_info(b->rd);
  b->g = *g;
  b->g.data = NULL;
  b->ts = hoct_type_size(g->type);
  b->nx = g->dims[0], b->ny = g->dims[1], b->nz = g->dims[2];
  b->vn = (size_t)(b->nx * b->ny * b->nz);
  for (int a = 0; a < 3; a++) b->nl[a] = (g->dims[a] - 1 + CK - 1) / CK + 1;
  b->nlat = b->nl[0] * b->nl[1] * b->nl[2];
  b->lat = util_malloc((size_t)b->nlat * sizeof *b->lat);
  b->orig = util_vm_reserve(b->vn * b->ts);
  if (!b->lat || !b->orig) return nomem(err);
  if (b->threads > 1 && !(b->pool = util_par_pool_new(b->threads))) return nomem(err);
  if (o->progress && o->progress(o->progress_ctx, "reading", 0))
    return hoct_fail(err, HOCT_ERR_ARG, "cancelled");
  hoct_status st = pass0(b, o->memory, err);
  if (b->cm) {
    st = b->cm->agree(b->cm->ctx, st, err);
    if (!st) st = join0(b, b->none, b->map != NULL, err);
  }
  if (!st) st = choose_values(b, err);
  if (st) return st;
  int64_t nch = 1;
  for (int a = 0; a < 3; a++) nch *= (g->dims[a] - 1 + CK - 1) / CK;
  b->cost = util_calloc((size_t)nch, sizeof *b->cost);
  if (!b->cost) return nomem(err);
  coded k = {.rec_fd = -1}, x = {.rec_fd = -1};
  if (o->progress && o->progress(o->progress_ctx, "nodal errors", 0))
    return hoct_fail(err, HOCT_ERR_ARG, "cancelled");
  st = build_once(b, o, 0, &k, err);
  /* as hoct_tree_build: float32 at u > 0 also tries the exact octree, and keeps the smaller */
  if (!st && g->type == HOCT_FLOAT32 && o->u > 0) {
    hoct_tree *t1 = b->t;
    b->t = NULL;
    bnd_free_tree(b);
    st = build_once(b, o, 1, &x, err);
    if (!st && b->t->file_bytes < t1->file_bytes) {
      hoct_tree_free(t1);
      coded_free(&k);
      k = x;
      x.rec_fd = -1;
      memset(&x.head, 0, sizeof x.head);
    } else {
      bnd_free_tree(b);
      b->t = t1;
    }
    coded_free(&x);
  }
  if (!st) st = write_out(b, &k, err);
  if (!st && info) hoct_tree_get_info(b->t, info);
  coded_free(&k);
  return st;
}

/* What a bounded build of this volume needs at least, in bytes: the most of its passes
 * (docs/large-scans.md). */
static int64_t bounded_need(const hoct_volume *g, int threads) {
  hoct_tree t;
  memset(&t, 0, sizeof t);
  tree_init_geometry(&t, g);
  int64_t bits = 0;
  for (int l = 0; l < t.L; l++) bits += 2 * (t.lv[l].count / 8 + 1);
  const int64_t ts = (int64_t)hoct_type_size(g->type), nx = g->dims[0], ny = g->dims[1];
  const int64_t win = (CK + 1) * (CK + 1) * nx, cube = (CK + 1) * (CK + 1) * (CK + 1);
  /* pass A: a row's window, and each thread's chunk copy and own tree */
  int64_t a = bits + win * ts + (int64_t)(threads < 1 ? 1 : threads) * cube * 3 * ts;
  /* pass B: the window's samples (and their indices, for 8 and 16 bits), decoded corners,
   * written marks and tokens;
   * the faces kept for the rows to come: a slice and a row of 65 slices */
  const int64_t few = tree_type_bits(g->type) == 8 || tree_type_bits(g->type) == 16 ? 2 : 0;
  int64_t b = bits + win * (2 * ts + 3 + few) + (nx * ny + (CK + 1) * nx) * (ts + 1);
  return (a > b ? a : b) + ((int64_t)2 << 20);
}

hoct_status hoct_tree_build_file(const char *in, const hoct_read_opts *ropts,
                                 const hoct_build_opts *opts, const char *out,
                                 hoct_tree_info *info, hoct_error *err) {
  return tree_build_file_comm(in, ropts, opts, out, NULL, info, err);
}

hoct_status tree_build_file_comm(const char *in, const hoct_read_opts *ropts,
                                 const hoct_build_opts *opts, const char *out,
                                 const tree_comm *cm, hoct_tree_info *info, hoct_error *err) {
  hoct_error own;
  if (!err) err = &own;
  hoct_build_opts o;
  if (opts) o = *opts;
  else hoct_build_opts_init(&o);
  if (info) memset(info, 0, sizeof *info);
  if (!in || !out) return hoct_fail(err, HOCT_ERR_ARG, "hoct_tree_build_file: no input or output");
  if (cm && o.memory <= 0) o.memory = INT64_MAX; /* processes share the work by chunks */
  if (o.memory <= 0) {
    hoct_volume *v = NULL;
    hoct_tree *t = NULL;
    hoct_status st = hoct_volume_read(in, ropts, &v, err);
    if (!st) st = hoct_tree_build(v, &o, &t, err);
    hoct_volume_free(v);
    if (!st) st = hoct_tree_save(t, out, err);
    if (!st && info) hoct_tree_get_info(t, info);
    hoct_tree_free(t);
    return st;
  }
  if (!(o.u >= 0) || !isfinite(o.u))
    return hoct_fail(err, HOCT_ERR_ARG, "threshold u = %g: must be a finite number >= 0", o.u);
  if (o.q == o.q && o.q > o.u)
    return hoct_fail(err, HOCT_ERR_ARG, "quantization share %g exceeds u = %g", o.q, o.u);
  if (o.level <= 0) o.level = 1;
  bnd b;
  memset(&b, 0, sizeof b);
  b.in = in;
  b.out = out;
  b.plain = -1;
  b.threads = o.threads;
  b.cm = cm;
  hoct_status st = hoct_slab_reader_open(in, ropts, &b.rd, err);
  if (cm) {
    int pid = (int)getpid(), *pids = util_malloc((size_t)cm->size * sizeof *pids);
    st = cm->agree(cm->ctx, st ? st : pids ? HOCT_OK : nomem(err), err);
    if (!st) st = cm->gather(cm->ctx, &pid, pids, sizeof pid, err);
    if (!st) snprintf(b.tok, sizeof b.tok, "%d", pids[0]);
    free(pids);
  }
  if (st) {
    hoct_slab_reader_close(b.rd);
    return st;
  }
  const hoct_volume *g = hoct_slab_reader_info(b.rd);
  b.n2 = (g->dims[2] - 1 + CK - 1) / CK;
  b.ka = cm ? (int64_t)cm->rank * b.n2 / cm->size : 0;
  b.kb = cm ? (int64_t)(cm->rank + 1) * b.n2 / cm->size : b.n2;
  int64_t m = 1;
  for (int a = 0; a < 3; a++) m = g->dims[a] - 1 > m ? g->dims[a] - 1 : m;
  if (g->dims[0] < 2 || g->dims[1] < 2 || g->dims[2] < 2) {
    st = hoct_fail(err, HOCT_ERR_ARG, "%s: dimensions below 2 cannot be encoded", in);
    if (cm) st = cm->agree(cm->ctx, st, err);
  } else if (m <= CK) {
    /* one chunk: the volume is at most 65 samples along every axis, and fits any bound (rank
     * 0 builds it) */
    hoct_slab_reader_close(b.rd);
    o.memory = 0;
    st = !cm || cm->rank == 0 ? hoct_tree_build_file(in, ropts, &o, out, info, err) : HOCT_OK;
    return cm ? cm->agree(cm->ctx, st, err) : st;
  } else {
    int64_t need = bounded_need(g, o.threads);
    if (o.memory < need)
      st = hoct_fail(err, HOCT_ERR_ARG, "%s: a memory bound of %.1f MiB is below the %.1f MiB "
                     "that building it in bounded memory needs (the octree's structure and one "
                     "row of 64^3 chunks of its %lld x %lld x %lld samples)", in,
                     (double)o.memory / 1048576.0, (double)need / 1048576.0,
                     (long long)g->dims[0], (long long)g->dims[1], (long long)g->dims[2]);
    /* the scratch files' folder, before the input is read */
    int probe = st ? -1 : util_scratch_open(out);
    if (!st && probe < 0) st = scratch_fail(&b, err);
    if (probe >= 0) close(probe);
    if (cm) st = cm->agree(cm->ctx, st, err); /* the same verdict on every process */
    if (!st) st = bounded(&b, &o, info, err);
  }
  /* every message names a file: the output's folder for the scratch files, else the input */
  if (st && st != HOCT_ERR_ARG && !strstr(err->msg, in) && !strstr(err->msg, out)) {
    hoct_error e2 = *err;
    hoct_fail(err, st, "%s: %.450s", strstr(e2.msg, "scratch file") ? out : in, e2.msg);
  }
  bnd_free_tree(&b);
  if (b.plain >= 0) close(b.plain);
  hoct_slab_reader_close(b.rd);
  util_par_pool_free(b.pool);
  util_vm_free(b.orig, b.vn * b.ts);
  free(b.lat);
  free(b.vals);
  free(b.map);
  free(b.cost);
  return st;
}
