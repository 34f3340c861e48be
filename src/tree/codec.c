/* The compressed volume: the corner samples that terminal nodes need, each stored once, in
 * chunks that decode on their own (docs/codec.md).
 *
 * Levels are coded top-down. Each new corner is predicted from samples the decoder already
 * has (codec_lvl_tmpl.h: its lattice neighbours of the same level, coded before it, and the
 * parent's corners); the residual is quantized with step 2q + 1 (q = u_quant, integer types),
 * so the stored corner is within q of the original, and the decoder repeats the same steps.
 * Residuals are entropy coded by context (codec_ans.h). float32 uses q = 0: the residual is
 * the difference of order-preserving bit patterns, so corners are bit-exact.
 *
 * Chunks: the levels above the nodes of 64 cells (the chunk level) are one stream, chunk 0.
 * Below, each chunk node's points are split three ways by where they lie in its closed box:
 * on an edge of the box, on a face, inside. Every edge and face belongs to one chunk: the
 * chunk whose low face or edge it is (the last chunk along an axis also owns its high ones).
 * A chunk's stream codes its edges, then its faces, then its inside, predicting only from
 * points of the same edge, face or box: so its inside needs its own stream, the faces of the
 * chunks one step up each axis and the edges of those one step further, and all chunks' part
 * p decode in parallel. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "tree/tree_internal.h"
#include "tree/codec_ans.h"
#include "util/alloc.h"
#include "util/exact.h"
#include "util/par.h"
#include "util/util.h"

/* Which nodes one call of the level coder visits and which of their points it codes. */
typedef struct cx_region {
  int own;               /* 0: every point not coded yet (the levels above the chunks) */
  int phase;             /* own: 1 edges, 2 faces, 3 inside: the points of that class the
                            chunk owns */
  int64_t lo[3], hi[3];  /* the closed sample box predictions stay in */
  int last[3];           /* the chunk is the last along the axis: it owns its high faces */
  int zlow;              /* code only the points in the box's low z plane (hoct-mpi: the
                            plane another process codes, visited in the same order) */
  int nr;                /* node index ranges of the level, half-open, visited in order */
  int64_t r0[12][3], r1[12][3];
} cx_region;

/* One stream being coded. Encoding: its tokens and contexts (n so far, room reserved by the
 * caller) and raw bits; decoding: the tables, the rANS state, the raw-bit reader. */
typedef struct cx_run {
  void *dec;         /* the decoded samples (or value indices) being coded */
  uint8_t *toks, *ctxs;
  int64_t n;
  cx_bitw bw;
  file_wbuf bits;
  const cx_tab *tab;
  const uint8_t *lut;
  cx_dec d;
  cx_bitr br;
  uint64_t cubic;    /* bit l: level l predicts edge midpoints by the cubic */
  uint64_t facex;    /* bit l: level l's face centres less their corners' curvature */
} cx_run;

static uint32_t f_ord(float f) {
  uint32_t b;
  memcpy(&b, &f, 4);
  return (b & 0x80000000u) ? ~b : (b | 0x80000000u);
}
static float f_unord(uint32_t o) {
  uint32_t b = (o & 0x80000000u) ? (o & 0x7fffffffu) : ~o;
  float f;
  memcpy(&f, &b, 4);
  return f;
}

static inline int64_t fdiv64(int64_t a, int64_t b) {
  int64_t q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}
static inline util_i128 fdiv128(util_i128 a, util_i128 b) {
  util_i128 q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}
/* the 19 points of a node's child lattice that are not its corners, in coding order: edge
 * midpoints, face centres, the centre, each class in raster order (x fastest) */
static const signed char lv_pts[19][3] = {
  {1, 0, 0}, {0, 1, 0}, {2, 1, 0}, {1, 2, 0}, {0, 0, 1}, {2, 0, 1}, {0, 2, 1}, {2, 2, 1},
  {1, 0, 2}, {0, 1, 2}, {2, 1, 2}, {1, 2, 2},
  {1, 1, 0}, {1, 0, 1}, {0, 1, 1}, {2, 1, 1}, {1, 2, 1}, {1, 1, 2},
  {1, 1, 1}};
typedef struct iquant {
  int64_t step, h;  /* quantization: (|r| + h) / step, h = (step - 1) / 2 */
  uint64_t mul;     /* with fast: (a * mul) >> ksh == a / step for 0 <= a < 2^24 */
  int ksh, fast;
  int64_t tmin, tmax;
} iquant;

static void iquant_init(iquant *e, int64_t step, int64_t tmin, int64_t tmax) {
  memset(e, 0, sizeof *e);
  e->step = step;
  e->h = (step - 1) / 2;
  e->tmin = tmin;
  e->tmax = tmax;
  /* With k = 24 + ceil(log2 step) and mul = ceil(2^k / step), mul * step = 2^k + r, r < step
   * <= 2^(k-24), so a * mul / 2^k = a / step + a r / (step 2^k) stays below the next
   * integer for a < 2^24; a * mul < 2^49 */
  e->fast = e->step <= ((int64_t)1 << 20);
  e->ksh = 0;
  e->mul = 0;
  if (e->fast) {
    int lg = 0;
    while (((int64_t)1 << lg) < e->step) lg++;
    e->ksh = 24 + lg;
    e->mul = (((uint64_t)1 << e->ksh) + (uint64_t)e->step - 1) / (uint64_t)e->step;
  }
}
/* The quantizer of t's samples (float32: exact, its bounds unused). */
static void tree_iquant(const hoct_tree *t, iquant *q) {
  if (t->geom.type == HOCT_FLOAT32) iquant_init(q, 1, 0, 0);
  else
    iquant_init(q, 2 * (int64_t)t->u_quant + 1, (int64_t)hoct_type_min(t->geom.type),
                (int64_t)hoct_type_max(t->geom.type));
}

int tree_prefer_pick(const uint64_t cost[4]) { return (cost[1] < cost[0]) | (cost[3] < cost[2]) << 1; }

/* enc_levels_T and dec_levels_T of each sample type (tree/codec_tmpl.h); integer
 * quantization mode 0: step 1 (lossless); 1: the multiply always applies (8- and 16-bit
 * samples, where a < 2^16 + 2^20); 2: the multiply where it applies, else a division */

#define NAME(f) TREE_CAT(f, T)
#define FLT 0
#define T uint8_t
#include "tree/codec_tmpl.h"
#define T int8_t
#include "tree/codec_tmpl.h"
#define T uint16_t
#include "tree/codec_tmpl.h"
#define T int16_t
#include "tree/codec_tmpl.h"
#define T int32_t
#include "tree/codec_tmpl.h"
#undef FLT
#define FLT 1
#define T float
#define DEC 0
#define MODE 0
#define LNAME enc_levels_float
#include "tree/codec_lvl_tmpl.h"
#define T float
#define DEC 1
#define MODE 0
#define LNAME dec_levels_float
#include "tree/codec_lvl_tmpl.h"
#undef T
#undef FLT

/* One level (l < 0: the root's corners) of region rg, in the coding type ct. */
static int64_t code_level(hoct_tree *t, hoct_type ct, int dec, const void *orig,
                          const iquant *q, cx_run *u, int l, const cx_region *rg) {
  switch (ct) {
  case HOCT_UINT8: return dec ? dec_levels_uint8_t(t, NULL, q, u, l, rg)
                              : enc_levels_uint8_t(t, orig, q, u, l, rg);
  case HOCT_INT8: return dec ? dec_levels_int8_t(t, NULL, q, u, l, rg)
                             : enc_levels_int8_t(t, orig, q, u, l, rg);
  case HOCT_UINT16: return dec ? dec_levels_uint16_t(t, NULL, q, u, l, rg)
                               : enc_levels_uint16_t(t, orig, q, u, l, rg);
  case HOCT_INT16: return dec ? dec_levels_int16_t(t, NULL, q, u, l, rg)
                              : enc_levels_int16_t(t, orig, q, u, l, rg);
  case HOCT_INT32: return dec ? dec_levels_int32_t(t, NULL, q, u, l, rg)
                              : enc_levels_int32_t(t, orig, q, u, l, rg);
  case HOCT_FLOAT32: return dec ? dec_levels_float(t, NULL, q, u, l, rg)
                                : enc_levels_float(t, orig, q, u, l, rg);
  }
  return 0;
}

/* The predictor flags of level l (integer types; float32 has one predictor). */
static int prefer_level(const hoct_tree *t, hoct_type ct, const void *orig, const void *dec,
                        int l) {
  switch (ct) {
  case HOCT_UINT8: return prefer_uint8_t(t, orig, dec, l);
  case HOCT_INT8: return prefer_int8_t(t, orig, dec, l);
  case HOCT_UINT16: return prefer_uint16_t(t, orig, dec, l);
  case HOCT_INT16: return prefer_int16_t(t, orig, dec, l);
  case HOCT_INT32: return prefer_int32_t(t, orig, dec, l);
  case HOCT_FLOAT32: return 0;
  }
  return 0;
}

void tree_prefer_box(const hoct_tree *t, hoct_type ct, const void *orig, int l,
                     const int64_t lo[3], const int64_t hi[3], uint64_t cost[4]) {
  switch (ct) {
  case HOCT_UINT8: prefer_box_uint8_t(t, orig, l, lo, hi, cost); break;
  case HOCT_INT8: prefer_box_int8_t(t, orig, l, lo, hi, cost); break;
  case HOCT_UINT16: prefer_box_uint16_t(t, orig, l, lo, hi, cost); break;
  case HOCT_INT16: prefer_box_int16_t(t, orig, l, lo, hi, cost); break;
  case HOCT_INT32: prefer_box_int32_t(t, orig, l, lo, hi, cost); break;
  case HOCT_FLOAT32: break;
  }
}


/* ---- chunks ---------------------------------------------------------------------------- */

/* The chunk level: nodes of 64 cells, or the root where the tree is not deeper than that. */
static int chunk_level(const hoct_tree *t) { return t->L > 6 ? t->L - 6 : 0; }

/* Chunk x (0-based among the chunk level's nodes, raster order): its closed sample box, and
 * whether it is the last along each axis. */
static void chunk_box(const hoct_tree *t, int64_t x, int64_t lo[3], int64_t hi[3], int last[3]) {
  const tree_level *lv = &t->lv[chunk_level(t)];
  int64_t ix[3] = {x % lv->n[0], x / lv->n[0] % lv->n[1], x / (lv->n[0] * lv->n[1])};
  tree_box b;
  tree_node_box(t, chunk_level(t), ix[0], ix[1], ix[2], &b);
  const int64_t bl[3] = {b.x0, b.y0, b.z0}, bh[3] = {b.x1, b.y1, b.z1};
  for (int a = 0; a < 3; a++) {
    lo[a] = bl[a];
    hi[a] = bh[a];
    last[a] = ix[a] == lv->n[a] - 1;
  }
}

/* The region of part `phase` of chunk x at level l >= the chunk level: the chunk's nodes
 * (inside), the layers of nodes either side of its owned faces (faces), the tubes of nodes
 * around its owned edges (edges). */
static void chunk_region(const hoct_tree *t, int64_t x, int phase, int l, cx_region *rg) {
  memset(rg, 0, sizeof *rg);
  rg->own = 1;
  rg->phase = phase;
  chunk_box(t, x, rg->lo, rg->hi, rg->last);
  const tree_level *lv = &t->lv[l];
  const int64_t s = lv->size;
  int64_t n0[3], n1[3];
  for (int a = 0; a < 3; a++) {
    n0[a] = rg->lo[a] / s;
    n1[a] = (rg->hi[a] + s - 1) / s;
    if (n1[a] > lv->n[a]) n1[a] = lv->n[a];
  }
  /* along axis a, side 0: the nodes either side of the low plane; side 1: the last node */
  int64_t sl[3][2][2];
  for (int a = 0; a < 3; a++) {
    sl[a][0][0] = n0[a] > 0 ? n0[a] - 1 : 0;
    sl[a][0][1] = n0[a] + 1 < n1[a] ? n0[a] + 1 : n1[a];
    sl[a][1][0] = n1[a] - 1;
    sl[a][1][1] = n1[a];
  }
  if (phase == 3) {
    for (int a = 0; a < 3; a++) {
      rg->r0[0][a] = n0[a];
      rg->r1[0][a] = n1[a];
    }
    rg->nr = 1;
    return;
  }
  for (int a = 0; a < 3; a++) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    if (phase == 2) /* faces normal to a */
      for (int sa = 0; sa <= rg->last[a]; sa++) {
        int r = rg->nr++;
        rg->r0[r][a] = sl[a][sa][0];
        rg->r1[r][a] = sl[a][sa][1];
        rg->r0[r][b] = n0[b];
        rg->r1[r][b] = n1[b];
        rg->r0[r][c] = n0[c];
        rg->r1[r][c] = n1[c];
      }
    else /* edges along a */
      for (int sb = 0; sb <= rg->last[b]; sb++)
        for (int sc = 0; sc <= rg->last[c]; sc++) {
          int r = rg->nr++;
          rg->r0[r][a] = n0[a];
          rg->r1[r][a] = n1[a];
          rg->r0[r][b] = sl[b][sb][0];
          rg->r1[r][b] = sl[b][sb][1];
          rg->r0[r][c] = sl[c][sc][0];
          rg->r1[r][c] = sl[c][sc][1];
        }
  }
}

/* The most points part `phase` of chunk x can code (room for its tokens). */
static int64_t chunk_room(const hoct_tree *t, int64_t x, int phase) {
  int64_t lo[3], hi[3], in[3], room = 0;
  int last[3];
  chunk_box(t, x, lo, hi, last);
  for (int a = 0; a < 3; a++) in[a] = hi[a] - lo[a] - 1 > 0 ? hi[a] - lo[a] - 1 : 0;
  if (phase == 3) return in[0] * in[1] * in[2];
  for (int a = 0; a < 3; a++) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    if (phase == 2) room += (1 + last[a]) * in[b] * in[c];
    else room += (int64_t)(1 + last[b]) * (1 + last[c]) * in[a];
  }
  return room;
}

/* The global region of level l (all its nodes) or of the root's corners. */
static void global_region(const hoct_tree *t, int l, cx_region *rg) {
  memset(rg, 0, sizeof *rg);
  for (int a = 0; a < 3; a++) {
    rg->hi[a] = t->geom.dims[a] - 1;
    rg->r1[0][a] = l >= 0 ? t->lv[l].n[a] : 1;
  }
  rg->nr = 1;
}

/* The nodes (size s, n per axis) whose closed boxes meet [lo, hi] along one axis. */
static void nodes_meeting(int64_t lo, int64_t hi, int64_t s, int64_t n, int64_t *r0, int64_t *r1) {
  *r0 = (lo + s - 1) / s - 1;
  if (*r0 < 0) *r0 = 0;
  *r1 = hi / s;
  if (*r1 > n - 1) *r1 = n - 1;
}

/* A box of chunks: the first per axis and how many; task k of a parallel run over it is its
 * k-th chunk in raster order. */
typedef struct ck_span {
  int64_t c0[3], m[3];
} ck_span;

static size_t span_count(const ck_span *sp) { return (size_t)(sp->m[0] * sp->m[1] * sp->m[2]); }

static int64_t span_chunk(const hoct_tree *t, const ck_span *sp, size_t task) {
  const int64_t *n = t->lv[chunk_level(t)].n;
  int64_t i = (int64_t)task % sp->m[0], j = (int64_t)task / sp->m[0] % sp->m[1],
          k = (int64_t)task / (sp->m[0] * sp->m[1]);
  return sp->c0[0] + i + n[0] * (sp->c0[1] + j + n[1] * (sp->c0[2] + k));
}

/* The most points chunk 0 can code: the corners of the chunk level's nodes. */
static int64_t global_room(const hoct_tree *t) {
  const tree_level *lv = &t->lv[chunk_level(t)];
  return (lv->n[0] + 1) * (lv->n[1] + 1) * (lv->n[2] + 1);
}

/* ---- encoding -------------------------------------------------------------------------- */

static void put_varint(file_wbuf *b, uint64_t v) {
  while (v >= 0x80) {
    file_wbuf_u8(b, (uint8_t)(v | 0x80));
    v >>= 7;
  }
  file_wbuf_u8(b, (uint8_t)v);
}

static uint64_t get_varint(file_rbuf *r) {
  uint64_t v = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    uint8_t b = file_rbuf_u8(r);
    v |= (uint64_t)(b & 0x7f) << shift;
    if (!(b & 0x80)) return v;
  }
  r->failed = 1;
  return 0;
}

/* Frequencies summing to CX_M from the counts of one context, every seen token >= 1. */
static void normalize(const uint64_t *cnt, uint16_t *f) {
  uint64_t tot = 0;
  for (int s = 0; s < CX_NSYM; s++) tot += cnt[s];
  uint32_t sum = 0;
  int best = 0;
  for (int s = 0; s < CX_NSYM; s++) {
    f[s] = 0;
    if (!cnt[s]) continue;
    uint64_t v = (uint64_t)cnt[s] * CX_M / tot;
    f[s] = (uint16_t)(v ? v : 1);
    sum += f[s];
    if (cnt[s] > cnt[best]) best = s;
  }
  if (sum < CX_M) f[best] = (uint16_t)(f[best] + (CX_M - sum));
  while (sum > CX_M) { /* at most CX_NSYM tokens were raised to 1 */
    int m = -1;
    for (int s = 0; s < CX_NSYM; s++)
      if (f[s] > 1 && (m < 0 || f[s] > f[m])) m = s;
    f[m]--;
    sum--;
  }
}

static void tab_starts(cx_tab *tb, int ctx) {
  uint32_t a = 0;
  for (int s = 0; s < CX_NSYM; s++) {
    tb->start[ctx][s] = (uint16_t)a;
    a += tb->freq[ctx][s];
  }
}

/* The tables of the token counts h (CX_NCTX x CX_NSYM) into tb and their bytes into out. */
static void make_tables(const uint64_t *h, cx_tab *tb, file_wbuf *out) {
  for (int c = 0; c < CX_NCTX; c++) {
    const uint64_t *hc = h + (size_t)c * CX_NSYM;
    int last = -1;
    for (int s = 0; s < CX_NSYM; s++)
      if (hc[s]) last = s;
    if (last < 0) {
      put_varint(out, 0);
      continue;
    }
    tb->used[c] = 1;
    normalize(hc, tb->freq[c]);
    tab_starts(tb, c);
    put_varint(out, (uint64_t)last + 1);
    for (int s = 0; s <= last; s++) put_varint(out, tb->freq[c][s]);
  }
}

/* A chunk's record: varints n1 n2 n3 (tokens per part), the rANS size and the raw-bit sizes
 * per part, then the rANS bytes (the 32-bit final state first) and each part's bits. The
 * parts' tokens are coded backwards as one sequence; q = (x * rcp) >> (31 + sh), rcp =
 * ceil(2^(31 + sh) / f), sh = ceil(log2 f), is x / f for every x < 2^31, and x < 2^19 f
 * after the renormalisation. */
static int write_record(const cx_tab *tb, cx_run *const *parts, int np, file_wbuf *out) {
  int64_t total = 0;
  for (int i = 0; i < np; i++) total += parts[i]->n;
  unsigned char *rb = NULL, *p = NULL;
  size_t rlen = 0;
  if (total) {
    rb = util_malloc((size_t)total * 2 + 16);
    if (!rb) return 0;
    uint32_t x = CX_L;
    p = rb + (size_t)total * 2 + 16;
    for (int i = np - 1; i >= 0; i--)
      for (int64_t k = parts[i]->n - 1; k >= 0; k--) {
        int c = parts[i]->ctxs[k], s = parts[i]->toks[k];
        uint32_t f = tb->freq[c][s];
        uint32_t xmax = ((CX_L >> CX_PB) << 8) * f;
        while (x >= xmax) {
          *--p = (unsigned char)x;
          x >>= 8;
        }
        int sh = cx_bitlen(f - 1);
        uint64_t rcp = ((((uint64_t)1 << (31 + sh)) + f - 1) / f);
        uint32_t q = (uint32_t)(((uint64_t)x * rcp) >> (31 + sh));
        x = (q << CX_PB) + (x - q * f) + tb->start[c][s];
      }
    p -= 4;
    p[0] = (unsigned char)x;
    p[1] = (unsigned char)(x >> 8);
    p[2] = (unsigned char)(x >> 16);
    p[3] = (unsigned char)(x >> 24);
    rlen = (size_t)(rb + (size_t)total * 2 + 16 - p);
  }
  for (int i = 0; i < 3; i++) put_varint(out, i < np ? (uint64_t)parts[i]->n : 0);
  put_varint(out, rlen);
  for (int i = 0; i < 3; i++) put_varint(out, i < np ? parts[i]->bits.len : 0);
  if (rlen) file_wbuf_bytes(out, p, rlen);
  for (int i = 0; i < np; i++) file_wbuf_bytes(out, parts[i]->bits.data, parts[i]->bits.len);
  free(rb);
  return !out->failed;
}

typedef struct enc_job {
  hoct_tree *t;
  hoct_type ct;
  const void *orig;
  const iquant *q;
  cx_run *runs;   /* [0]: chunk 0; [1 + 3 (x - first) + part - 1]: part `part` of chunk x */
  int64_t first;  /* the group's first chunk */
  const cx_tab *tb;
  file_wbuf *recs; /* [1 + x] */
  int *ok;
  int phase;
} enc_job;

/* Part `phase` of chunk first + x, every level below the chunks'. */
static void enc_part(void *ctx, size_t x, int worker) {
  (void)worker;
  enc_job *j = ctx;
  const int64_t ch = j->first + (int64_t)x;
  cx_run *run = &j->runs[1 + 3 * x + (size_t)j->phase - 1];
  for (int l = chunk_level(j->t); l < j->t->L; l++) {
    cx_region rg;
    chunk_region(j->t, ch, j->phase, l, &rg);
    code_level(j->t, j->ct, 0, j->orig, j->q, run, l, &rg);
  }
  cx_bitw_flush(&run->bw);
}

static void enc_record(void *ctx, size_t x, int worker) {
  (void)worker;
  enc_job *j = ctx;
  cx_run *parts[3];
  int np = 0;
  if (x == 0) parts[np++] = &j->runs[0];
  else
    for (int p = 0; p < 3; p++) parts[np++] = &j->runs[1 + 3 * (x - 1) + (size_t)p];
  j->ok[x] = write_record(j->tb, parts, np, &j->recs[x]);
}

/* The predictor flags of level l >= the chunk level: the cost sums of every chunk's box. */
typedef struct pref_job {
  const hoct_tree *t;
  hoct_type ct;
  const void *orig;
  int l;
  uint64_t (*cost)[4];
} pref_job;

static void pref_task(void *ctx, size_t x, int worker) {
  (void)worker;
  pref_job *j = ctx;
  int64_t lo[3], hi[3];
  int last[3];
  chunk_box(j->t, (int64_t)x, lo, hi, last);
  memset(j->cost[x], 0, sizeof j->cost[x]);
  tree_prefer_box(j->t, j->ct, j->orig, j->l, lo, hi, j->cost[x]);
}

static int prefer_chunks(const hoct_tree *t, hoct_type ct, const void *orig, int l,
                         util_par_pool **pool, int threads) {
  if (ct == HOCT_FLOAT32) return 0;
  const int64_t nch = t->lv[chunk_level(t)].count;
  uint64_t(*cost)[4] = util_malloc((size_t)nch * sizeof *cost);
  uint64_t sum[4] = {0, 0, 0, 0};
  if (cost) {
    if (!*pool && threads > 1) *pool = util_par_pool_new(threads);
    pref_job j = {t, ct, orig, l, cost};
    util_par_pool_run(*pool, (size_t)nch, pref_task, &j);
    for (int64_t x = 0; x < nch; x++)
      for (int q = 0; q < 4; q++) sum[q] += cost[x][q];
  } else /* out of memory: one box at a time */
    for (int64_t x = 0; x < nch; x++) {
      int64_t lo[3], hi[3];
      int last[3];
      chunk_box(t, x, lo, hi, last);
      tree_prefer_box(t, ct, orig, l, lo, hi, sum);
    }
  free(cost);
  return tree_prefer_pick(sum);
}

/* Writes n bytes at *at of fd, advancing it. */
static int put_at(int fd, const void *p, size_t n, uint64_t *at) {
  for (size_t done = 0; done < n;) {
    ssize_t k = pwrite(fd, (const char *)p + done, n - done, (off_t)(*at + done));
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return 0;
    done += (size_t)k;
  }
  *at += n;
  return 1;
}
static int get_at(int fd, void *p, size_t n, uint64_t at) {
  for (size_t done = 0; done < n;) {
    ssize_t k = pread(fd, (char *)p + done, n - done, (off_t)(at + done));
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return 0;
    done += (size_t)k;
  }
  return 1;
}

/* The tokens of a group's chunks go to the spill file: per part n, tokens, contexts, the raw
 * bits' length and bytes. */
static int spill_group(tree_enc_io *io, cx_run *runs, int64_t first, int64_t m, uint64_t *off) {
  for (int64_t x = 0; x < m; x++) {
    off[first + x] = io->spill_at;
    for (int p = 0; p < 3; p++) {
      cx_run *r = &runs[1 + 3 * x + p];
      uint64_t hd[2] = {(uint64_t)r->n, r->bits.len};
      if (r->bits.failed || !put_at(io->spill_fd, hd, sizeof hd, &io->spill_at) ||
          !put_at(io->spill_fd, r->toks, (size_t)r->n, &io->spill_at) ||
          !put_at(io->spill_fd, r->ctxs, (size_t)r->n, &io->spill_at) ||
          !put_at(io->spill_fd, r->bits.data, r->bits.len, &io->spill_at))
        return 0;
    }
  }
  return 1;
}

/* Chunk x's parts back from the spill file into runs[1..3] (toks and ctxs hold room). */
static int unspill(const tree_enc_io *io, uint64_t at, cx_run *runs) {
  for (int p = 0; p < 3; p++) {
    cx_run *r = &runs[1 + p];
    uint64_t hd[2];
    if (!get_at(io->spill_fd, hd, sizeof hd, at)) return 0;
    at += sizeof hd;
    r->n = (int64_t)hd[0];
    r->bits.len = 0;
    if (!get_at(io->spill_fd, r->toks, (size_t)hd[0], at) ||
        !get_at(io->spill_fd, r->ctxs, (size_t)hd[0], at + hd[0]))
      return 0;
    at += 2 * hd[0];
    unsigned char *b = hd[1] ? util_malloc((size_t)hd[1]) : NULL;
    if (hd[1] && (!b || !get_at(io->spill_fd, b, (size_t)hd[1], at))) {
      free(b);
      return 0;
    }
    at += hd[1];
    file_wbuf_free(&r->bits);
    r->bits.data = b;
    r->bits.len = r->bits.cap = (size_t)hd[1];
  }
  return 1;
}

/* The section: u64 corner count; u64 mode (0: the samples; 1: their indices among the
 * values present, then u64 D and the D values, increasing: varints of the first's zigzag
 * code and of each step less 1); u64 cubic flags; u64 face flags; u64 size + the tables;
 * u32 the chunk level; u64 the chunk count n (1 + the chunk level's nodes); n entries
 * (varint record size, u32 CRC-32 of the record); the n records (write_record).
 *
 * Chunk 0 is coded level by level; then the chunks, part by part, in groups: every chunk at
 * once in memory, or (io) one row of chunks (one j, k) at a time from the last row to the
 * first, so that each row finds the faces and edges it predicts from already coded, and only
 * its own window of samples is needed (bounded.c). Each part codes all its levels in one go:
 * it reads only points of the parts before it and of its own coarser levels, so the tokens
 * are those of any order that respects that. */
static hoct_status encode_chunks(hoct_tree *t, hoct_type ct, const void *orig, void *dec,
                                 const iquant *q, int threads, const int64_t *vals,
                                 int64_t nvals, tree_enc_io *io, file_wbuf *out,
                                 int64_t *count, hoct_error *err) {
  const int c = chunk_level(t);
  const tree_level *cl = &t->lv[c];
  const int64_t nch = cl->count, rowlen = cl->n[0], nrow = cl->n[1] * cl->n[2];
  const int64_t gmax = io ? rowlen : nch, nrun = 1 + 3 * gmax;
  if (!io) memset(t->written, 0, (size_t)hoct_volume_count(&t->geom));
  cx_run *runs = util_calloc((size_t)nrun, sizeof *runs);
  file_wbuf *recs = io ? NULL : util_calloc((size_t)nch + 1, sizeof *recs);
  int *ok = io ? NULL : util_calloc((size_t)nch + 1, sizeof *ok);
  uint64_t *spill = io ? util_calloc((size_t)nch, sizeof *spill) : NULL;
  uint64_t *rsz = io ? util_calloc((size_t)nch + 1, sizeof *rsz) : NULL;
  uint32_t *rcrc = io ? util_calloc((size_t)nch + 1, sizeof *rcrc) : NULL;
  cx_tab *tb = util_calloc(1, sizeof *tb);
  uint64_t *hist = util_calloc((size_t)CX_NCTX * CX_NSYM, sizeof *hist);
  uint8_t *toks = NULL, *ctxs = NULL;
  util_par_pool *pool = NULL;
  file_wbuf tabs = {0}, rec = {0};
  hoct_status st = HOCT_OK;
  if (!runs || !tb || !hist || (io ? !spill || !rsz || !rcrc : !recs || !ok)) goto nomem;
  /* token room: chunk 0, then every chunk (in memory) or the largest row */
  int64_t room = 0, groom = global_room(t);
  if (!io)
    for (int64_t x = 0; x < nch; x++)
      for (int p = 1; p <= 3; p++) room += chunk_room(t, x, p);
  else
    for (int64_t r = 0; r < nrow; r++) {
      int64_t rr = 0;
      for (int64_t x = r * rowlen; x < (r + 1) * rowlen; x++)
        for (int p = 1; p <= 3; p++) rr += chunk_room(t, x, p);
      room = rr > room ? rr : room;
    }
  toks = util_malloc((size_t)(groom + room) + 1);
  ctxs = util_malloc((size_t)(groom + room) + 1);
  if (!toks || !ctxs) goto nomem;
  for (int64_t r = 0; r < nrun; r++) {
    runs[r].dec = dec;
    runs[r].bw.out = &runs[r].bits;
  }
  runs[0].toks = toks;
  runs[0].ctxs = ctxs;
  if (io && (st = io->load(io->ctx, -1, err))) goto done;
  uint64_t cubic = 0, facex = 0;
  for (int l = -1; l < c; l++) {
    if (l >= 0) {
      int pick = prefer_level(t, ct, orig, dec, l);
      if (pick & 1) cubic |= (uint64_t)1 << l;
      if (pick & 2) facex |= (uint64_t)1 << l;
      runs[0].cubic = cubic;
      runs[0].facex = facex;
    }
    cx_region rg;
    global_region(t, l, &rg);
    code_level(t, ct, 0, orig, q, &runs[0], l, &rg);
  }
  cx_bitw_flush(&runs[0].bw);
  if (io) {
    const uint64_t hi = ~(((uint64_t)1 << c) - 1);
    cubic |= io->cubic & hi;
    facex |= io->facex & hi;
  } else
    for (int l = c; l < t->L; l++) {
      int pick = prefer_chunks(t, ct, orig, l, &pool, threads);
      if (pick & 1) cubic |= (uint64_t)1 << l;
      if (pick & 2) facex |= (uint64_t)1 << l;
    }
  if (!pool && threads > 1) pool = util_par_pool_new(threads);
  const int part = io && io->sum; /* one of several processes */
  const int64_t grow0 = part ? io->row0 : 0, grow1 = part ? io->row1 : nrow;
  if (part && io->plane >= 0) {
    /* the low plane of the slab above: its edges, then its faces, every level, into the
     * decoded samples only (another process codes them) */
    if ((st = io->load_plane(io->ctx, io->plane * t->lv[c].size, err))) goto done;
    cx_run dry;
    memset(&dry, 0, sizeof dry);
    dry.dec = dec;
    dry.cubic = cubic;
    dry.facex = facex;
    dry.bw.out = &dry.bits;
    dry.toks = toks + groom;
    dry.ctxs = ctxs + groom;
    for (int p = 1; p <= 2; p++)
      for (int64_t x = io->plane * cl->n[0] * cl->n[1]; x < (io->plane + 1) * cl->n[0] * cl->n[1]; x++)
        for (int l = c; l < t->L; l++) {
          cx_region rg;
          chunk_region(t, x, p, l, &rg);
          rg.zlow = 1;
          dry.n = 0;
          code_level(t, ct, 0, orig, q, &dry, l, &rg);
        }
    file_wbuf_free(&dry.bits);
  }
  for (int64_t g = io ? grow1 - 1 : 0; g >= (io ? grow0 : 0); g--) {
    const int64_t first = io ? g * rowlen : 0, m = io ? rowlen : nch;
    if (io && (st = io->load(io->ctx, g, err))) goto done;
    int64_t at = groom;
    for (int64_t x = 0; x < m; x++)
      for (int p = 1; p <= 3; p++) {
        cx_run *r = &runs[1 + 3 * x + p - 1];
        file_wbuf_free(&r->bits);
        memset(&r->bw, 0, sizeof r->bw);
        r->bw.out = &r->bits;
        r->n = 0;
        r->toks = toks + at;
        r->ctxs = ctxs + at;
        r->cubic = cubic;
        r->facex = facex;
        at += chunk_room(t, first + x, p);
      }
    enc_job j = {t, ct, orig, q, runs, first, NULL, NULL, NULL, 0};
    for (j.phase = 1; j.phase <= 3; j.phase++) util_par_pool_run(pool, (size_t)m, enc_part, &j);
    for (int64_t r = 1; r < 1 + 3 * m; r++) {
      if (runs[r].bits.failed) goto nomem;
      for (int64_t k = 0; k < runs[r].n; k++) hist[runs[r].ctxs[k] * CX_NSYM + runs[r].toks[k]]++;
    }
    if (io) {
      if (!spill_group(io, runs, first, m, spill)) goto ioerr;
      io->done(io->ctx, g);
    }
  }
  if (runs[0].bits.failed) goto nomem;
  if (!io || io->rank0 || !io->sum)
    for (int64_t k = 0; k < runs[0].n; k++) hist[runs[0].ctxs[k] * CX_NSYM + runs[0].toks[k]]++;
  if (io && io->sum && (st = io->sum(io->ctx, hist, (size_t)CX_NCTX * CX_NSYM, err))) goto done;
  *count = 0;
  make_tables(hist, tb, &tabs);
  if (tabs.failed) goto nomem;
  int good = 1;
  if (!io) {
    for (int64_t r = 0; r < nrun; r++) *count += runs[r].n;
    enc_job j = {t, ct, orig, q, runs, 0, tb, recs, ok, 0};
    util_par_pool_run(pool, (size_t)nch + 1, enc_record, &j);
    for (int64_t x = 0; x <= nch; x++) good = good && ok[x];
    if (!good) goto nomem;
  } else {
    /* the records, in order, to the records file: chunk 0, then each chunk's parts read back */
    uint64_t at = 0;
    io->rec_crc = file_crc32(NULL, 0);
    const int64_t xa = io->sum && !io->rank0 ? 1 + grow0 * rowlen : 0, xb = grow1 * rowlen;
    for (int64_t x = 0; x <= nch; x++) {
      cx_run *parts[3];
      int np = 0;
      if (x < xa || (x > 0 && x - 1 < grow0 * rowlen) || x > xb) continue;
      if (x == 0) parts[np++] = &runs[0];
      else {
        runs[1].toks = runs[2].toks = runs[3].toks = NULL;
        int64_t a2 = groom;
        for (int p = 1; p <= 3; p++) {
          runs[p].toks = toks + a2;
          runs[p].ctxs = ctxs + a2;
          a2 += chunk_room(t, x - 1, p);
        }
        if (!unspill(io, spill[x - 1], runs)) goto ioerr;
        for (int p = 0; p < 3; p++) parts[np++] = &runs[1 + p];
      }
      for (int p = 0; p < np; p++) *count += parts[p]->n;
      rec.len = 0;
      if (!write_record(tb, parts, np, &rec)) goto nomem;
      rsz[x] = rec.len;
      rcrc[x] = file_crc32(rec.data, rec.len);
      io->rec_crc = file_crc32_combine(io->rec_crc, rcrc[x], rec.len);
      if (!put_at(io->rec_fd, rec.data, rec.len, &at)) goto ioerr;
    }
    io->rec_bytes = at;
    if (io->sum) { /* every process's records' sizes and checksums, and the count */
      uint64_t *cr = util_malloc(((size_t)nch + 2) * sizeof *cr);
      if (!cr) goto nomem;
      for (int64_t x = 0; x <= nch; x++) cr[x] = rcrc[x];
      cr[nch + 1] = (uint64_t)*count;
      if (!(st = io->sum(io->ctx, rsz, (size_t)nch + 1, err)))
        st = io->sum(io->ctx, cr, (size_t)nch + 2, err);
      for (int64_t x = 0; x <= nch; x++) rcrc[x] = (uint32_t)cr[x];
      *count = (int64_t)cr[nch + 1];
      free(cr);
      if (st) goto done;
      io->rec_crc = file_crc32(NULL, 0);
      for (int64_t x = 0; x <= nch; x++) io->rec_crc = file_crc32_combine(io->rec_crc, rcrc[x], rsz[x]);
    }
  }
  file_wbuf_u64(out, (uint64_t)*count);
  file_wbuf_u64(out, vals ? 1 : 0);
  if (vals) {
    file_wbuf_u64(out, (uint64_t)nvals);
    put_varint(out, ((uint64_t)vals[0] << 1) ^ (uint64_t)(vals[0] >> 63));
    for (int64_t i = 1; i < nvals; i++) put_varint(out, (uint64_t)(vals[i] - vals[i - 1] - 1));
  }
  file_wbuf_u64(out, cubic);
  file_wbuf_u64(out, facex);
  file_wbuf_u64(out, (uint64_t)tabs.len);
  file_wbuf_bytes(out, tabs.data, tabs.len);
  file_wbuf_u32(out, (uint32_t)c);
  file_wbuf_u64(out, (uint64_t)nch + 1);
  for (int64_t x = 0; x <= nch; x++) {
    put_varint(out, io ? rsz[x] : recs[x].len);
    file_wbuf_u32(out, io ? rcrc[x] : file_crc32(recs[x].data, recs[x].len));
  }
  if (!io)
    for (int64_t x = 0; x <= nch; x++) file_wbuf_bytes(out, recs[x].data, recs[x].len);
  if (out->failed) goto nomem;
  goto done;
ioerr:
  st = hoct_fail(err, HOCT_ERR_IO, "cannot write or read back a scratch file: %s",
                 errno ? strerror(errno) : "short transfer");
  goto done;
nomem:
  st = hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
done:
  util_par_pool_free(pool);
  file_wbuf_free(&tabs);
  file_wbuf_free(&rec);
  if (runs)
    for (int64_t r = 0; r < nrun; r++) file_wbuf_free(&runs[r].bits);
  if (recs)
    for (int64_t x = 0; x <= nch; x++) file_wbuf_free(&recs[x]);
  free(runs);
  free(recs);
  free(ok);
  free(spill);
  free(rsz);
  free(rcrc);
  free(tb);
  free(hist);
  free(toks);
  free(ctxs);
  return st;
}

int64_t tree_values_few(hoct_type type, uint16_t *map, int64_t *vals) {
  int bits = tree_type_bits(type);
  if (bits != 8 && bits != 16) return 0;
  int64_t lo = (int64_t)hoct_type_min(type), span = (int64_t)1 << bits;
  int64_t d = 0, first = -1, last = -1;
  for (int64_t v = 0; v < span; v++)
    if (map[v]) {
      if (first < 0) first = v;
      last = v;
      map[v] = (uint16_t)d;
      vals[d++] = v + lo;
    }
  if (d < 2 || 2 * d > last - first + 1) return 0;
  return d;
}

/* The values present in an 8- or 16-bit volume, where they are few (tree_values_few). */
static int64_t values_present(const hoct_volume *vol, int64_t *vals, uint16_t *map) {
  int bits = tree_type_bits(vol->type);
  if (bits != 8 && bits != 16) return 0;
  int64_t lo = (int64_t)hoct_type_min(vol->type), n = hoct_volume_count(vol);
  memset(map, 0, ((size_t)1 << bits) * sizeof *map);
  for (int64_t i = 0; i < n; i++) map[(int64_t)tree_typed_get(vol->type, vol->data, i) - lo] = 1;
  return tree_values_few(vol->type, map, vals);
}

/* ---- decoding ---------------------------------------------------------------------------- */

/* The tables (every used context's frequencies sum to CX_M) and their lookup. */
static int read_tables(const unsigned char *p, size_t n, cx_tab *tb, uint8_t *lut) {
  file_rbuf r;
  file_rbuf_init(&r, p, n);
  for (int c = 0; c < CX_NCTX; c++) {
    uint64_t ns = get_varint(&r);
    if (r.failed || ns > CX_NSYM) return 0;
    if (!ns) continue;
    uint32_t sum = 0;
    for (uint64_t s = 0; s < ns; s++) {
      uint64_t f = get_varint(&r);
      if (r.failed || f > CX_M) return 0;
      tb->freq[c][s] = (uint16_t)f;
      sum += (uint32_t)f;
      if (sum > CX_M) return 0;
    }
    if (sum != CX_M) return 0;
    tb->used[c] = 1;
    tab_starts(tb, c);
    for (int s = 0; s < CX_NSYM; s++)
      if (tb->freq[c][s])
        memset(lut + (size_t)c * CX_M + tb->start[c][s], s, tb->freq[c][s]);
  }
  return r.pos == n;
}

enum { CK_CRC = 1, CK_MALFORMED, CK_DECODE, CK_COUNT };

/* One record of the section and how far it has been decoded. */
typedef struct ck_chunk {
  const unsigned char *rec;
  uint64_t size;
  uint32_t crc;
  uint64_t n[3], rlen, blen[3];
  const unsigned char *rp, *bp[3];
  int checked;       /* the CRC matched and the rANS state is set */
  int done;          /* parts decoded (chunk 0 has one) */
  int why;           /* CK_*: why it failed, 0 while it has not */
  int64_t got;       /* CK_COUNT: the points the structure asked of the failed part */
  int part;          /* the part that failed */
  cx_dec d;
} ck_chunk;

struct tree_chunks {
  char *what;        /* the file, for messages */
  int c;             /* the chunk level */
  int64_t n;         /* records: 1 + the chunk level's nodes */
  ck_chunk *ch;
  cx_tab *tb;
  uint8_t *lut;
  uint64_t cubic, facex;
  int64_t *vals, nvals; /* the values present (mode 1), else NULL */
  hoct_type ct;      /* the coding type: the sample type, or the indices' */
  iquant q;
  hoct_volume *vol;  /* the samples decoded so far (allocated on first use) */
  void *dec;         /* what the coder writes: vol's samples, or the value indices */
  void *di;          /* the value indices (mode 1) */
  int vm;            /* vol's samples and di are reserved address space (boxes): memory
                        only where decoded */
  size_t vbytes, dbytes; /* their sizes */
};

/* Frees the arrays a decode writes (ck_alloc). */
static void ck_arrays_free(hoct_tree *t, tree_chunks *ck) {
  (void)t;
  if (ck->vm) {
    if (ck->vol) util_vm_free(ck->vol->data, ck->vbytes);
    free(ck->vol);
    util_vm_free(ck->di, ck->dbytes);
  } else {
    hoct_volume_free(ck->vol);
    free(ck->di);
  }
  ck->vol = NULL;
  ck->di = NULL;
  ck->vm = 0;
}

void tree_written_free(hoct_tree *t) {
  if (t->written_vm) util_vm_free(t->written, (size_t)hoct_volume_count(&t->geom));
  else free(t->written);
  t->written = NULL;
  t->written_vm = 0;
}

void tree_chunks_free(tree_chunks *ck) {
  if (!ck) return;
  free(ck->what);
  free(ck->ch);
  free(ck->tb);
  free(ck->lut);
  free(ck->vals);
  if (ck->vm) {
    if (ck->vol) util_vm_free(ck->vol->data, ck->vbytes);
    free(ck->vol);
    util_vm_free(ck->di, ck->dbytes);
  } else {
    hoct_volume_free(ck->vol);
    free(ck->di);
  }
  free(ck);
}

static hoct_status malformed(const char *what, const char *part, hoct_error *err) {
  return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner section%s is malformed", what, part);
}

hoct_status tree_codec_open(hoct_tree *t, const unsigned char *data, size_t n, const char *what,
                            hoct_error *err) {
  file_rbuf r;
  file_rbuf_init(&r, data, n);
  uint64_t count = file_rbuf_u64(&r), mode = file_rbuf_u64(&r);
  int bits = tree_type_bits(t->geom.type);
  tree_chunks *ck = util_calloc(1, sizeof *ck);
  if (!ck) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  t->ck = ck;
  ck->what = util_strdup(what);
  ck->ct = t->geom.type;
  if (!ck->what) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  if (!r.failed && mode == 1) {
    /* the values present: at most the type's, increasing, within the type */
    uint64_t nv = file_rbuf_u64(&r);
    if ((bits != 8 && bits != 16) || t->u_nodal != 0 || nv < 2 || nv > ((uint64_t)1 << bits))
      return malformed(what, "'s value table", err);
    ck->vals = util_malloc((size_t)nv * sizeof *ck->vals);
    if (!ck->vals) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
    ck->nvals = (int64_t)nv;
    int64_t tmin = (int64_t)hoct_type_min(t->geom.type), tmax = (int64_t)hoct_type_max(t->geom.type);
    uint64_t z = get_varint(&r);
    ck->vals[0] = (int64_t)(z >> 1) ^ -(int64_t)(z & 1);
    int ok = !r.failed && ck->vals[0] >= tmin && ck->vals[0] <= tmax;
    for (uint64_t i = 1; ok && i < nv; i++) {
      uint64_t step = get_varint(&r);
      ok = !r.failed && step < ((uint64_t)1 << bits) &&
           ck->vals[i - 1] + 1 + (int64_t)step <= tmax;
      if (ok) ck->vals[i] = ck->vals[i - 1] + 1 + (int64_t)step;
    }
    if (!ok) return malformed(what, "'s value table", err);
    ck->ct = nv > 256 ? HOCT_UINT16 : HOCT_UINT8;
    iquant_init(&ck->q, 1, 0, (int64_t)nv - 1);
  } else if (!r.failed && mode != 0)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner section's mode %llu is unknown", what,
                     (unsigned long long)mode);
  else
    tree_iquant(t, &ck->q);
  t->corners_exact = mode == 1;
  ck->cubic = file_rbuf_u64(&r);
  ck->facex = file_rbuf_u64(&r);
  uint64_t tlen = file_rbuf_u64(&r);
  const unsigned char *tp = file_rbuf_bytes(&r, r.failed || tlen > n ? 0 : (size_t)tlen);
  uint32_t level = file_rbuf_u32(&r);
  uint64_t nrec = file_rbuf_u64(&r);
  ck->c = chunk_level(t);
  ck->n = 1 + t->lv[ck->c].count;
  if (r.failed || tlen > n || !tp) return malformed(what, "", err);
  if (t->L < 64 && ((ck->cubic | ck->facex) >> t->L) != 0)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner section flags unknown levels", what);
  if (level != (uint32_t)ck->c || nrec != (uint64_t)ck->n)
    return hoct_fail(err, HOCT_ERR_CORRUPT,
                     "%s: corner section has %llu chunks at level %u, the structure has %lld "
                     "at level %d",
                     what, (unsigned long long)nrec, (unsigned)level, (long long)ck->n, ck->c);
  ck->tb = util_calloc(1, sizeof *ck->tb);
  ck->lut = util_calloc((size_t)CX_NCTX * CX_M, 1);
  ck->ch = util_calloc((size_t)ck->n, sizeof *ck->ch);
  if (!ck->tb || !ck->lut || !ck->ch) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  if (!read_tables(tp, (size_t)tlen, ck->tb, ck->lut))
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner section's code tables are damaged", what);
  uint64_t sum = 0;
  for (int64_t x = 0; x < ck->n; x++) {
    ck->ch[x].size = get_varint(&r);
    ck->ch[x].crc = file_rbuf_u32(&r);
    if (r.failed || ck->ch[x].size > n) return malformed(what, "'s chunk table", err);
    sum += ck->ch[x].size;
  }
  if (sum != n - r.pos) return malformed(what, "'s chunk table", err);
  /* each record's sizes, and counts no larger than its part of the box can hold: checked
   * here, before anything is decoded or allocated for it */
  uint64_t total = 0;
  for (int64_t x = 0; x < ck->n; x++) {
    ck_chunk *c = &ck->ch[x];
    c->rec = data + r.pos;
    file_rbuf rr;
    file_rbuf_init(&rr, c->rec, (size_t)c->size);
    for (int p = 0; p < 3; p++) c->n[p] = get_varint(&rr);
    c->rlen = get_varint(&rr);
    for (int p = 0; p < 3; p++) c->blen[p] = get_varint(&rr);
    int ok = !rr.failed;
    uint64_t nn = 0;
    for (int p = 0; p < 3 && ok; p++) {
      uint64_t room = (uint64_t)(x == 0 ? (p == 0 ? global_room(t) : 0) : chunk_room(t, x - 1, p + 1));
      ok = c->n[p] <= room;
      nn += c->n[p];
    }
    ok = ok && (nn ? c->rlen >= 4 : c->rlen == 0) && c->rlen <= c->size;
    if (ok) c->rp = file_rbuf_bytes(&rr, (size_t)c->rlen);
    for (int p = 0; p < 3 && ok; p++) {
      ok = c->blen[p] <= c->size;
      if (ok) c->bp[p] = file_rbuf_bytes(&rr, (size_t)c->blen[p]);
    }
    if (!ok || rr.failed || rr.pos != c->size) {
      c->why = CK_MALFORMED;
      /* named when it is asked for; the count below cannot be trusted either */
    }
    total += nn;
    r.pos += (size_t)c->size;
  }
  /* a damaged record makes the sum wrong too: report the record, not the sum */
  for (int64_t x = 0; x < ck->n; x++)
    if (ck->ch[x].why) return tree_chunk_fail(t, x, err);
  if (total != count)
    return hoct_fail(err, HOCT_ERR_CORRUPT,
                     "%s: corner section's chunks hold %llu samples, its header says %llu", what,
                     (unsigned long long)total, (unsigned long long)count);
  t->stored_samples = (int64_t)count;
  t->from_nonleaf = hoct_volume_count(&t->geom) - (int64_t)count;
  return HOCT_OK;
}

hoct_status tree_chunk_fail(const hoct_tree *t, int64_t x, hoct_error *err) {
  const tree_chunks *ck = t->ck;
  const ck_chunk *c = &ck->ch[x];
  char where[160];
  if (x == 0) snprintf(where, sizeof where, "corner chunk 0 (the levels above the chunks)");
  else {
    int64_t lo[3], hi[3];
    int last[3];
    chunk_box(t, x - 1, lo, hi, last);
    snprintf(where, sizeof where, "corner chunk %lld of %lld (samples %lld..%lld, %lld..%lld, %lld..%lld)",
             (long long)x, (long long)ck->n - 1, (long long)lo[0], (long long)hi[0],
             (long long)lo[1], (long long)hi[1], (long long)lo[2], (long long)hi[2]);
  }
  static const char *const part[] = {"edges", "faces", "inside"};
  switch (c->why) {
  case CK_CRC:
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: %s fails its checksum", ck->what, where);
  case CK_MALFORMED:
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: %s is malformed", ck->what, where);
  case CK_COUNT:
    return hoct_fail(err, HOCT_ERR_CORRUPT,
                     "%s: %s holds %llu samples in its %s, the structure needs %lld", ck->what,
                     where, (unsigned long long)c->n[c->part - 1],
                     x ? part[c->part - 1] : "levels", (long long)c->got);
  default:
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: %s does not decode", ck->what, where);
  }
}

/* The arrays a decode writes, on first use. */
/* vm: a box, not the whole volume: the arrays are address space that takes memory only
 * where the chunks the boxes need are decoded. */
static hoct_status ck_alloc(hoct_tree *t, int vm, hoct_error *err) {
  tree_chunks *ck = t->ck;
  if (ck->vol) return HOCT_OK;
  int64_t n = hoct_volume_count(&t->geom);
  const size_t is = ck->ct == HOCT_UINT16 ? 2 : 1;
  hoct_status st = HOCT_OK;
  ck->vm = vm;
  ck->vbytes = (size_t)n * hoct_type_size(t->geom.type);
  ck->dbytes = (size_t)n * is;
  if (vm) {
    ck->vol = util_calloc(1, sizeof *ck->vol);
    if (ck->vol) {
      *ck->vol = t->geom;
      ck->vol->data = util_vm_reserve((size_t)n * hoct_type_size(t->geom.type));
    }
    t->written = util_vm_reserve((size_t)n);
    t->written_vm = 1;
    if (ck->vals) ck->di = util_vm_reserve((size_t)n * is);
    if (!ck->vol || !ck->vol->data) st = hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  } else {
    st = hoct_volume_create(t->geom.dims, t->geom.type, &ck->vol, err);
    if (!st) hoct_volume_copy_geometry(ck->vol, &t->geom);
    t->written = util_calloc((size_t)n, 1);
    if (ck->vals) ck->di = util_calloc((size_t)n, is);
  }
  if (st || !t->written || (ck->vals && !ck->di)) {
    /* all or nothing: a later call starts again */
    ck_arrays_free(t, ck);
    tree_written_free(t);
    return st ? st : hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  }
  ck->dec = ck->vals ? ck->di : ck->vol->data;
  return HOCT_OK;
}

/* Decodes part p (1 ..) of record x, whose prerequisites are decoded; on failure records why. */
static void decode_part(hoct_tree *t, tree_chunks *ck, int64_t x, int p) {
  ck_chunk *c = &ck->ch[x];
  if (c->why || c->done >= p) return;
  if (!c->checked) {
    if (file_crc32(c->rec, (size_t)c->size) != c->crc) {
      c->why = CK_CRC;
      return;
    }
    c->d.x = CX_L;
    if (c->rlen) {
      const unsigned char *q = c->rp;
      c->d.x = (uint32_t)q[0] | (uint32_t)q[1] << 8 | (uint32_t)q[2] << 16 | (uint32_t)q[3] << 24;
      c->d.p = q + 4;
      c->d.end = q + c->rlen;
      if (c->d.x < CX_L) c->d.failed = 1;
    }
    c->checked = 1;
  }
  cx_run u;
  memset(&u, 0, sizeof u);
  u.dec = ck->dec;
  u.tab = ck->tb;
  u.lut = ck->lut;
  u.cubic = ck->cubic;
  u.facex = ck->facex;
  u.d = c->d;
  u.br.p = c->bp[p - 1];
  u.br.end = c->bp[p - 1] + c->blen[p - 1];
  int64_t got = 0;
  cx_region rg;
  for (int l = x ? ck->c : -1; l < (x ? t->L : ck->c) && !u.d.failed && !u.br.failed; l++) {
    if (x) chunk_region(t, x - 1, p, l, &rg);
    else global_region(t, l, &rg);
    got += code_level(t, ck->ct, 1, NULL, &ck->q, &u, l, &rg);
  }
  int end = x == 0 || p == 3;
  c->part = p;
  if (u.d.failed || u.br.failed) c->why = CK_DECODE;
  else if (got != (int64_t)c->n[p - 1]) {
    c->why = CK_COUNT;
    c->got = got;
  } else if (u.br.p != u.br.end || u.br.acc != 0 || (end && (u.d.x != CX_L || u.d.p != u.d.end)))
    c->why = CK_DECODE;
  c->d = u.d;
  if (!c->why) c->done = p;
}

/* Index values into samples, where coded, over the box [lo, hi]. */
static void map_values(hoct_tree *t, const int64_t lo[3], const int64_t hi[3]) {
  tree_chunks *ck = t->ck;
  if (!ck->vals) return;
  const int64_t nx = t->geom.dims[0], nxy = nx * t->geom.dims[1];
  for (int64_t z = lo[2]; z <= hi[2]; z++)
    for (int64_t y = lo[1]; y <= hi[1]; y++)
      for (int64_t i = lo[0] + nx * y + nxy * z, e = i + hi[0] - lo[0]; i <= e; i++)
        if (t->written[i] == 1)
          tree_typed_set(t->geom.type, ck->vol->data, i,
                    ck->vals[ck->ct == HOCT_UINT16 ? ((uint16_t *)ck->di)[i]
                                                   : ((uint8_t *)ck->di)[i]]);
}

/* The same over chunk 0's points: the corners of the chunk level's nodes, which terminal
 * nodes above that level interpolate from wherever the box is. */
static void map_lattice(hoct_tree *t) {
  tree_chunks *ck = t->ck;
  if (!ck->vals) return;
  const tree_level *lv = &t->lv[ck->c];
  for (int64_t k = 0; k <= lv->n[2]; k++)
    for (int64_t j = 0; j <= lv->n[1]; j++)
      for (int64_t i = 0; i <= lv->n[0]; i++) {
        int64_t p[3] = {i * lv->size, j * lv->size, k * lv->size};
        for (int a = 0; a < 3; a++)
          if (p[a] > t->geom.dims[a] - 1) p[a] = t->geom.dims[a] - 1;
        map_values(t, p, p);
      }
}

/* Decoding part p of a span of chunks, in parallel. */
typedef struct dec_job {
  hoct_tree *t;
  int p;
  ck_span sp;
} dec_job;

static void dec_task(void *ctx, size_t task, int worker) {
  (void)worker;
  dec_job *j = ctx;
  decode_part(j->t, j->t->ck, 1 + span_chunk(j->t, &j->sp, task), j->p);
}

static void fill_clipped(hoct_tree *t, hoct_volume *d, util_par_pool *pool, const tree_box *clip);

hoct_status tree_codec_box(hoct_tree *t, const int64_t lo[3], const int64_t hi[3],
                           hoct_error *err) {
  tree_chunks *ck = t->ck;
  const int whole = lo[0] == 0 && lo[1] == 0 && lo[2] == 0 && hi[0] == t->geom.dims[0] - 1 &&
                    hi[1] == t->geom.dims[1] - 1 && hi[2] == t->geom.dims[2] - 1;
  hoct_status st = ck_alloc(t, !whole, err);
  if (st) return st;
  if (!ck->ch[0].done) {
    decode_part(t, ck, 0, 1);
    if (ck->ch[0].why) return tree_chunk_fail(t, 0, err);
    map_lattice(t);
  }
  /* The chunks whose insides meet the box (integer types: a terminal node beyond a face of
   * the box gives the face's samples from its face's corners alone, exactly; float32: their
   * closed boxes, since a float interpolation is exact only with every corner), after the
   * owners of their faces and then of those faces' edges, one chunk further up each axis:
   * each part p of a chunk reads parts p - 1 of its upper neighbours */
  const tree_level *lv = &t->lv[ck->c];
  const int64_t s = lv->size;
  int64_t c0[3], c1[3];
  for (int a = 0; a < 3; a++) {
    /* an inside (i s, (i + 1) s) meets [lo, hi] where a closed box meets [lo + 1, hi - 1] */
    if (t->geom.type == HOCT_FLOAT32) nodes_meeting(lo[a], hi[a], s, lv->n[a], &c0[a], &c1[a]);
    else nodes_meeting(lo[a] + 1, hi[a] - 1, s, lv->n[a], &c0[a], &c1[a]);
  }
  util_par_pool *pool = t->threads > 1 ? util_par_pool_new(t->threads) : NULL;
  for (int p = 1; p <= 3 && !st; p++) {
    dec_job j = {t, p, {{0, 0, 0}, {0, 0, 0}}};
    for (int a = 0; a < 3; a++) {
      int64_t e1 = c1[a] + (3 - p);
      j.sp.c0[a] = c0[a];
      j.sp.m[a] = (e1 > lv->n[a] - 1 ? lv->n[a] - 1 : e1) - c0[a] + 1;
    }
    size_t n = span_count(&j.sp);
    util_par_pool_run(pool, n, dec_task, &j);
    for (size_t k = 0; k < n && !st; k++) { /* the first damaged chunk, in raster order */
      int64_t x = span_chunk(t, &j.sp, k);
      if (ck->ch[1 + x].why) st = tree_chunk_fail(t, 1 + x, err);
      /* index values into samples over the chunks' closed boxes, on this thread:
       * neighbouring boxes share their faces */
      if (!st && p == 3 && ck->vals) {
        int64_t blo[3], bhi[3];
        int last[3];
        chunk_box(t, x, blo, bhi, last);
        map_values(t, blo, bhi);
      }
    }
  }
  if (!st) {
    tree_box clip = {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]};
    fill_clipped(t, ck->vol, pool, &clip);
  }
  util_par_pool_free(pool);
  return st;
}

hoct_status tree_codec_decode_all(hoct_tree *t, hoct_error *err) {
  const int64_t lo[3] = {0, 0, 0},
                hi[3] = {t->geom.dims[0] - 1, t->geom.dims[1] - 1, t->geom.dims[2] - 1};
  hoct_status st = tree_codec_box(t, lo, hi, err);
  if (st) return st;
  tree_chunks *ck = t->ck;
  if (ck->vm) { /* after boxes: into an ordinary volume, which a tree owns */
    hoct_volume *v;
    if ((st = hoct_volume_create(t->geom.dims, t->geom.type, &v, err))) return st;
    hoct_volume_copy_geometry(v, &t->geom);
    memcpy(v->data, ck->vol->data, (size_t)hoct_volume_count(v) * hoct_type_size(v->type));
    ck_arrays_free(t, ck);
    t->decoded = v;
  } else {
    t->decoded = ck->vol;
    ck->vol = NULL;
  }
  tree_written_free(t);
  return HOCT_OK;
}

const hoct_volume *tree_codec_partial(const hoct_tree *t) { return t->ck ? t->ck->vol : NULL; }

const char *tree_codec_path(const hoct_tree *t) { return t->ck ? t->ck->what : NULL; }

void tree_codec_reset(hoct_tree *t) {
  tree_chunks *ck = t->ck;
  if (!ck) return;
  for (int64_t x = 0; x < ck->n; x++) {
    ck->ch[x].done = 0;
    ck->ch[x].checked = 0;
    memset(&ck->ch[x].d, 0, sizeof ck->ch[x].d);
  }
  ck_arrays_free(t, ck);
  tree_written_free(t);
}

/* ---- encoding entry ---------------------------------------------------------------------- */

/* The indices of the values present, coded losslessly as 8- or 16-bit samples: the smaller
 * section of the two is kept (t->corners_exact says which); decoded corners are then exact. */
static hoct_status try_packed(hoct_tree *t, const hoct_volume *vol, int threads,
                              hoct_error *err) {
  int64_t n = hoct_volume_count(vol);
  int64_t *vals = util_malloc(65536 * sizeof *vals);
  uint16_t *map = util_malloc(65536 * sizeof *map);
  void *oi = NULL, *di = NULL;
  file_wbuf alt = {0};
  hoct_status st = HOCT_OK;
  int64_t d = vals && map ? values_present(vol, vals, map) : 0;
  if (!vals || !map) st = hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  int wide = d > 256;
  if (!st && d) {
    oi = util_malloc((size_t)n * (wide ? 2 : 1));
    di = util_calloc((size_t)n, wide ? 2 : 1);
    if (!oi || !di) st = hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  }
  if (!st && d) {
    int64_t lo = (int64_t)hoct_type_min(vol->type);
    for (int64_t i = 0; i < n; i++) {
      uint16_t k = map[(int64_t)tree_typed_get(vol->type, vol->data, i) - lo];
      if (wide) ((uint16_t *)oi)[i] = k;
      else ((uint8_t *)oi)[i] = (uint8_t)k;
    }
    iquant q;
    iquant_init(&q, 1, 0, d - 1);
    int64_t count = 0;
    st = encode_chunks(t, wide ? HOCT_UINT16 : HOCT_UINT8, oi, di, &q, threads, vals, d, NULL, &alt,
                       &count, err);
    if (!st && alt.len < t->sec_corners.len) {
      file_wbuf tmp = t->sec_corners;
      t->sec_corners = alt;
      alt = tmp;
      t->corners_exact = 1;
      for (int64_t i = 0; i < n; i++)
        if (t->written[i])
          tree_typed_set(vol->type, t->decoded->data, i,
                    vals[wide ? ((uint16_t *)di)[i] : ((uint8_t *)di)[i]]);
    }
  }
  file_wbuf_free(&alt);
  free(vals);
  free(map);
  free(oi);
  free(di);
  return st;
}

hoct_status tree_codec_encode(hoct_tree *t, const hoct_volume *vol, int threads,
                              hoct_error *err) {
  int64_t n = hoct_volume_count(&t->geom);
  t->written = util_calloc((size_t)n, 1);
  if (!t->written) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  hoct_status st = hoct_volume_create(t->geom.dims, t->geom.type, &t->decoded, err);
  if (st) return st;
  hoct_volume_copy_geometry(t->decoded, &t->geom);
  t->corners_exact = 0;
  iquant q;
  tree_iquant(t, &q);
  int64_t count = 0;
  st = encode_chunks(t, vol->type, vol->data, t->decoded->data, &q, threads, NULL, 0, NULL,
                     &t->sec_corners, &count, err);
  t->stored_samples = count;
  /* with an exact octree (u_nodal = 0), where the values present are few */
  if (!st && vol->type != HOCT_FLOAT32 && t->u_nodal == 0) st = try_packed(t, vol, threads, err);
  return st;
}

/* ---- filling the rest: each terminal node interpolates its samples ------------------- */

/* fill_T of each type (tree/codec_fill_tmpl.h) */
#define T uint8_t
#define ROWT int32_t
#define CTYPE int64_t
#define FILL_FLOAT 0
#include "tree/codec_fill_tmpl.h"
#define T int8_t
#define ROWT int32_t
#define CTYPE int64_t
#define FILL_FLOAT 0
#include "tree/codec_fill_tmpl.h"
#define T uint16_t
#define ROWT int32_t
#define CTYPE int64_t
#define FILL_FLOAT 0
#include "tree/codec_fill_tmpl.h"
#define T int16_t
#define ROWT int32_t
#define CTYPE int64_t
#define FILL_FLOAT 0
#include "tree/codec_fill_tmpl.h"
#define T int32_t
#define ROWT int32_t
#define CTYPE int64_t
#define FILL_FLOAT 0
#include "tree/codec_fill_tmpl.h"
#define T float
#define ROWT float
#define CTYPE double
#define FILL_FLOAT 1
#include "tree/codec_fill_tmpl.h"
#undef NAME

/* Fills the samples in clip that are not coded from the terminal nodes that meet it, finest
 * first: a sample on a face shared by terminal nodes of different levels takes the finer
 * node's value. */
static void fill_box(hoct_tree *t, hoct_volume *d, const tree_box *clip) {
  const int64_t cl[3] = {clip->x0, clip->y0, clip->z0}, ch[3] = {clip->x1, clip->y1, clip->z1};
  for (int a = 0; a < 3; a++)
    if (cl[a] > ch[a]) return;
  for (int l = t->L - 1; l >= 0; l--) {
    const tree_level *lv = &t->lv[l];
    const int64_t s = lv->size;
    int64_t r0[3], r1[3];
    for (int a = 0; a < 3; a++) nodes_meeting(cl[a], ch[a], s, lv->n[a], &r0[a], &r1[a]);
    for (int64_t k = r0[2]; k <= r1[2]; k++)
      for (int64_t j = r0[1]; j <= r1[1]; j++)
        for (int64_t i = r0[0]; i <= r1[0]; i++) {
          if (!tree_bit(lv->terminal, tree_node_index(lv, i, j, k))) continue;
          switch (t->geom.type) {
          case HOCT_UINT8: fill_uint8_t(t, d, l, i, j, k, clip); break;
          case HOCT_INT8: fill_int8_t(t, d, l, i, j, k, clip); break;
          case HOCT_UINT16: fill_uint16_t(t, d, l, i, j, k, clip); break;
          case HOCT_INT16: fill_int16_t(t, d, l, i, j, k, clip); break;
          case HOCT_INT32: fill_int32_t(t, d, l, i, j, k, clip); break;
          case HOCT_FLOAT32: fill_float(t, d, l, i, j, k, clip); break;
          }
        }
  }
}

typedef struct fill_job {
  hoct_tree *t;
  hoct_volume *d;
  tree_box clip;
  ck_span sp; /* the chunks in clip */
} fill_job;

/* the inside of one chunk (its closed box less its faces) within the clip: no other
 * chunk's task writes there */
static void fill_task(void *ctx, size_t task, int worker) {
  (void)worker;
  fill_job *j = ctx;
  int64_t lo[3], hi[3];
  int last[3];
  chunk_box(j->t, span_chunk(j->t, &j->sp, task), lo, hi, last);
  const tree_box *c = &j->clip;
  tree_box b = {lo[0] + 1 > c->x0 ? lo[0] + 1 : c->x0, lo[1] + 1 > c->y0 ? lo[1] + 1 : c->y0,
                lo[2] + 1 > c->z0 ? lo[2] + 1 : c->z0, hi[0] - 1 < c->x1 ? hi[0] - 1 : c->x1,
                hi[1] - 1 < c->y1 ? hi[1] - 1 : c->y1, hi[2] - 1 < c->z1 ? hi[2] - 1 : c->z1};
  fill_box(j->t, j->d, &b);
}

/* fill_box over clip: the chunks' insides in parallel, then the planes of their faces. */
static void fill_clipped(hoct_tree *t, hoct_volume *d, util_par_pool *pool, const tree_box *clip) {
  const tree_level *lv = &t->lv[chunk_level(t)];
  const int64_t s = lv->size;
  const int64_t cl[3] = {clip->x0, clip->y0, clip->z0}, ch[3] = {clip->x1, clip->y1, clip->z1};
  fill_job j = {t, d, *clip, {{0, 0, 0}, {0, 0, 0}}};
  for (int a = 0; a < 3; a++) {
    j.sp.c0[a] = cl[a] / s;
    int64_t e = ch[a] / s < lv->n[a] - 1 ? ch[a] / s : lv->n[a] - 1;
    j.sp.m[a] = e - j.sp.c0[a] + 1;
  }
  util_par_pool_run(pool, span_count(&j.sp), fill_task, &j);
  for (int a = 0; a < 3; a++)
    for (int64_t p = j.sp.c0[a] * s;; p += s) {
      int64_t q = p > t->geom.dims[a] - 1 ? t->geom.dims[a] - 1 : p;
      if (q > ch[a]) break;
      if (q >= cl[a]) {
        int64_t lo[3] = {cl[0], cl[1], cl[2]}, hi[3] = {ch[0], ch[1], ch[2]};
        lo[a] = hi[a] = q;
        tree_box b = {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]};
        fill_box(t, d, &b);
      }
      if (q == t->geom.dims[a] - 1) break;
    }
}

hoct_status tree_fill(hoct_tree *t, int threads, hoct_error *err) {
  (void)err;
  tree_box all = {0, 0, 0, t->geom.dims[0] - 1, t->geom.dims[1] - 1, t->geom.dims[2] - 1};
  util_par_pool *pool = threads > 1 ? util_par_pool_new(threads) : NULL;
  fill_clipped(t, t->decoded, pool, &all);
  util_par_pool_free(pool);
  t->from_nonleaf = hoct_volume_count(&t->geom) - t->stored_samples;
  tree_written_free(t);
  return HOCT_OK;
}

hoct_status tree_codec_encode_io(hoct_tree *t, hoct_type ct, const void *orig, void *dec,
                                 int threads, const int64_t *vals, int64_t nvals,
                                 tree_enc_io *io, file_wbuf *out, int64_t *count,
                                 hoct_error *err) {
  iquant q;
  if (vals) iquant_init(&q, 1, 0, nvals - 1);
  else tree_iquant(t, &q);
  return encode_chunks(t, ct, orig, dec, &q, threads, vals, nvals, io, out, count, err);
}

int tree_chunk_level(const hoct_tree *t) { return chunk_level(t); }
