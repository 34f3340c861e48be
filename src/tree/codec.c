/* The compressed volume: the corner samples that terminal nodes need, each stored once.
 *
 * Levels are coded top-down. Each new corner is predicted from samples the decoder already
 * has (codec_lvl_tmpl.h: its lattice neighbours of the same level, coded before it, and the
 * parent's corners); the residual is quantized with step 2q + 1 (q = u_quant, integer types),
 * so the stored corner is within q of the original, and the decoder repeats the same steps.
 * Residuals are entropy coded by context (codec_ans.h). float32 uses q = 0: the residual is
 * the difference of order-preserving bit patterns, so corners are bit-exact; it keeps the
 * simpler trilinear prediction of the parent's corners (run_levels). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "tree/tree_internal.h"
#include "tree/codec_ans.h"
#include "util/alloc.h"
#include "util/exact.h"

/* Everything a pass of the entropy coder needs. Encoding: the tokens and their contexts in
 * coding order (coded backwards by rANS at the end), the histograms, the raw-bit stream.
 * Decoding: the tables, the rANS state, the raw-bit reader. */
typedef struct cx_run {
  void *dec;         /* the decoded samples being coded (integer types) */
  uint8_t *toks, *ctxs;
  uint64_t *hist;    /* CX_NCTX x CX_NSYM */
  cx_bitw bw;
  file_wbuf bits;
  const cx_tab *tab;
  const uint8_t *lut;
  cx_dec d;
  cx_bitr br;
  uint64_t cubic;    /* bit l: level l predicts edge midpoints by the cubic */
  uint64_t facex;    /* bit l: level l's face centres less their corners' curvature */
  int64_t n;         /* float32 path: points coded */
  uint64_t q1, q2;   /* float32 path: the last residual magnitudes */
} cx_run;

typedef struct coder {
  hoct_tree *t;
  const hoct_volume *orig; /* NULL when decoding */
  cx_run *run;
  int64_t step;
  double tmin, tmax;
  int failed;
  int lc;         /* the level class of the node being coded */
} coder;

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

/* the float32 path's residuals: the same tokens, a context from the last two residuals */
static void put_residual(coder *c, int64_t r, int pc) {
  cx_run *u = c->run;
  uint64_t z = ((uint64_t)r << 1) ^ (uint64_t)(r >> 63);
  int ctx = cx_ctx(c->lc, pc, (uint64_t)cx_bitlen(u->q1 + u->q2) / 3);
  int nb;
  uint64_t bits;
  int tok = cx_token(z, &nb, &bits);
  if (nb) cx_bitw_put(&u->bw, bits, nb);
  u->toks[u->n] = (uint8_t)tok;
  u->ctxs[u->n] = (uint8_t)ctx;
  u->hist[ctx * CX_NSYM + tok]++;
  u->n++;
  u->q2 = u->q1;
  u->q1 = z >> 1;
}

static int64_t get_residual(coder *c, int pc) {
  cx_run *u = c->run;
  int ctx = cx_ctx(c->lc, pc, (uint64_t)cx_bitlen(u->q1 + u->q2) / 3);
  if (!u->tab->used[ctx]) { c->failed = 1; return 0; }
  int tok = cx_get(&u->d, u->tab, u->lut, ctx);
  uint64_t z = (uint64_t)tok;
  if (tok >= 16) {
    int n = ((tok - 16) >> 1) + 4;
    if (n > 40) { c->failed = 1; return 0; }
    z = ((uint64_t)(2 | (tok & 1)) << (n - 1)) | cx_bitr_get(&u->br, n - 1);
  }
  if (u->d.failed || u->br.failed) { c->failed = 1; return 0; }
  u->q2 = u->q1;
  u->q1 = z >> 1;
  u->n++;
  return (int64_t)(z >> 1) ^ -(int64_t)(z & 1);
}

/* the 19 points of a node's child lattice that are not its corners, in coding order: edge
 * midpoints, face centres, the centre, each class in raster order (x fastest) */
static const signed char lv_pts[19][3] = {
  {1, 0, 0}, {0, 1, 0}, {2, 1, 0}, {1, 2, 0}, {0, 0, 1}, {2, 0, 1}, {0, 2, 1}, {2, 2, 1},
  {1, 0, 2}, {0, 1, 2}, {2, 1, 2}, {1, 2, 2},
  {1, 1, 0}, {1, 0, 1}, {0, 1, 1}, {2, 1, 1}, {1, 2, 1}, {1, 1, 2},
  {1, 1, 1}};

/* A node's interpolation over its decoded corners, set up once per node. */
typedef struct node_interp {
  tree_box b;
  int isfloat;
  tree_corners_i ki;
  tree_corners_f kf;
} node_interp;

static void interp_node(const hoct_tree *t, const tree_box *b, node_interp *ni) {
  const hoct_volume *d = t->decoded;
  int64_t nx = d->dims[0], nxy = nx * d->dims[1];
  ni->b = *b;
  ni->isfloat = d->type == HOCT_FLOAT32;
  if (ni->isfloat) {
    double c[8];
    for (int q = 0; q < 8; q++)
      c[q] = ((const float *)d->data)[((q & 1) ? b->x1 : b->x0) + nx * ((q & 2) ? b->y1 : b->y0) +
                                      nxy * ((q & 4) ? b->z1 : b->z0)];
    tree_interp_setup_f(&ni->kf, b, c);
    return;
  }
  int64_t c[8];
  for (int q = 0; q < 8; q++)
    c[q] = (int64_t)tree_typed_get(d->type, d->data, ((q & 1) ? b->x1 : b->x0) + nx * ((q & 2) ? b->y1 : b->y0) +
                                      nxy * ((q & 4) ? b->z1 : b->z0));
  tree_interp_setup_i(&ni->ki, b, c, tree_type_bits(d->type));
}

/* Not one ?: expression: its type would be float, and an int32 prediction beyond 2^24 would
 * lose its low bits (the decoder then disagreed with the encoder's integer prediction). */
static double interp_at(const node_interp *ni, int64_t x, int64_t y, int64_t z) {
  if (ni->isfloat) return tree_interp_point_f(&ni->kf, &ni->b, x, y, z);
  return tree_interp_point_i(&ni->ki, &ni->b, x, y, z);
}

/* Codes (or decodes) one float32 point, predicted by pred; skips points already coded. */
static void code_point(coder *c, int64_t x, int64_t y, int64_t z, double pred, int pc) {
  hoct_tree *t = c->t;
  const int64_t *dims = t->geom.dims;
  int64_t idx = x + dims[0] * (y + dims[1] * z);
  if (t->written[idx]) return;
  t->written[idx] = 1;
  hoct_volume *d = t->decoded;
  int64_t po = f_ord((float)pred);
  int64_t r;
  if (c->orig) {
    r = (int64_t)f_ord(((const float *)c->orig->data)[idx]) - po;
    put_residual(c, r, pc);
  } else {
    r = get_residual(c, pc);
    if (po + r < 0 || po + r > 0xffffffffLL) { c->failed = 1; r = 0; }
    /* a build never stores NaN or Inf: a file that decodes to one is damaged */
    else if (!isfinite(f_unord((uint32_t)(po + r)))) c->failed = 1;
  }
  ((float *)d->data)[idx] = f_unord((uint32_t)(po + r));
  t->stored_samples++;
}

/* The float32 coder: the root's corners, then level by level
 * every active, non-terminal node codes the corners of its children (the 3 x 3 x 3 lattice
 * of the child boxes, fewer where clipped) that are not coded yet, each predicted by that
 * node's interpolation. The children of such a node are exactly the active nodes one level
 * down, so this stores every corner of every active node, and nothing else, once. */
static void run_levels(coder *c) {
  hoct_tree *t = c->t;
  tree_box r;
  tree_node_box(t, 0, 0, 0, 0, &r);
  c->lc = 2;
  for (int q = 0; q < 8; q++)
    code_point(c, q & 1 ? r.x1 : r.x0, q & 2 ? r.y1 : r.y0, q & 4 ? r.z1 : r.z0, 0, 0);
  for (int l = 0; l < t->L && !c->failed; l++) {
    const tree_level *lv = &t->lv[l];
    int64_t half = lv->size / 2;
    c->lc = lv->size == 2 ? 0 : lv->size == 4 ? 1 : 2;
    for (int64_t k = 0; k < lv->n[2]; k++)
      for (int64_t j = 0; j < lv->n[1]; j++)
        for (int64_t i = 0; i < lv->n[0]; i++) {
          int64_t idx = tree_node_index(lv, i, j, k);
          if (!tree_bit(lv->active, idx) || tree_bit(lv->terminal, idx)) continue;
          tree_box b;
          tree_node_box(t, l, i, j, k, &b);
          node_interp ni;
          interp_node(t, &b, &ni);
          int64_t xs[3] = {b.x0, b.x0 + half, b.x1}, ys[3] = {b.y0, b.y0 + half, b.y1},
                  zs[3] = {b.z0, b.z0 + half, b.z1};
          for (int cz = 0; cz < 3; cz++) {
            if (cz == 1 && zs[1] >= b.z1) continue;
            for (int cy = 0; cy < 3; cy++) {
              if (cy == 1 && ys[1] >= b.y1) continue;
              for (int cx = 0; cx < 3; cx++) {
                if (cx == 1 && xs[1] >= b.x1) continue;
                int nodd = (cx == 1) + (cy == 1) + (cz == 1);
                if (!nodd) continue; /* the node's own corners */
                double pred = interp_at(&ni, xs[cx], ys[cy], zs[cz]);
                code_point(c, xs[cx], ys[cy], zs[cz], pred, nodd - 1);
              }
            }
          }
          if (c->failed) return;
        }
  }
}

/* ---- the coder for integer types, specialised per sample type (codec_lvl_tmpl.h) ------- */
typedef struct iquant {
  int64_t step, h;  /* quantization: (|r| + h) / step, h = (step - 1) / 2 */
  uint64_t mul;     /* with fast: (a * mul) >> ksh == a / step for 0 <= a < 2^24 */
  int ksh, fast;
  int64_t tmin, tmax;
} iquant;

static void iquant_init(iquant *e, const coder *c) {
  e->step = c->step;
  e->h = (c->step - 1) / 2;
  e->tmin = (int64_t)c->tmin;
  e->tmax = (int64_t)c->tmax;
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

/* enc_levels_T and dec_levels_T of each integer type (tree/codec_tmpl.h); quantization mode
 * 0: step 1 (lossless); 1: the multiply always applies (8- and 16-bit samples, where
 * a < 2^16 + 2^20); 2: the multiply where it applies, else a division */

#define NAME(f) TREE_CAT(f, T)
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

static hoct_status coder_init(coder *c, hoct_tree *t, hoct_error *err) {
  memset(c, 0, sizeof *c);
  c->t = t;
  c->step = 2 * (int64_t)t->u_quant + 1;
  c->tmin = hoct_type_min(t->geom.type);
  c->tmax = hoct_type_max(t->geom.type);
  int64_t n = hoct_volume_count(&t->geom);
  t->written = util_calloc((size_t)n, 1);
  if (!t->written) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  hoct_status st = hoct_volume_create(t->geom.dims, t->geom.type, &t->decoded, err);
  if (st) return st;
  hoct_volume_copy_geometry(t->decoded, &t->geom);
  t->stored_samples = 0;
  return HOCT_OK;
}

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

/* The section: u64 corner count; u64 mode (0: the samples; 1: their indices among the
 * values present, then u64 D and the D values, increasing: varints of the first's zigzag
 * code and of each step less 1); u64 cubic flags; u64 face flags; u64 size + the tables;
 * u64 size + the rANS bytes; u64 size + the raw bits. */
static hoct_status write_section(file_wbuf *out, cx_run *u, int64_t count, const int64_t *vals,
                                 int64_t nvals, hoct_error *err) {
  cx_tab *tb = util_calloc(1, sizeof *tb);
  unsigned char *rb = util_malloc((size_t)count * 2 + 16);
  file_wbuf tabs = {0};
  if (!tb || !rb) {
    free(tb);
    free(rb);
    return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  }
  for (int c = 0; c < CX_NCTX; c++) {
    const uint64_t *h = u->hist + (size_t)c * CX_NSYM;
    int last = -1;
    for (int s = 0; s < CX_NSYM; s++)
      if (h[s]) last = s;
    if (last < 0) {
      put_varint(&tabs, 0);
      continue;
    }
    tb->used[c] = 1;
    normalize(h, tb->freq[c]);
    tab_starts(tb, c);
    put_varint(&tabs, (uint64_t)last + 1);
    for (int s = 0; s <= last; s++) put_varint(&tabs, tb->freq[c][s]);
  }
  /* backwards; q = (x * rcp) >> (31 + sh), rcp = ceil(2^(31 + sh) / f), sh = ceil(log2 f),
   * is x / f for every x < 2^31, and x < 2^19 f after the renormalisation */
  uint32_t x = CX_L;
  unsigned char *p = rb + (size_t)count * 2 + 16;
  for (int64_t i = count - 1; i >= 0; i--) {
    int c = u->ctxs[i], s = u->toks[i];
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
  size_t rlen = (size_t)(rb + (size_t)count * 2 + 16 - p);
  file_wbuf_u64(out, (uint64_t)count);
  file_wbuf_u64(out, vals ? 1 : 0);
  if (vals) {
    file_wbuf_u64(out, (uint64_t)nvals);
    put_varint(out, ((uint64_t)vals[0] << 1) ^ (uint64_t)(vals[0] >> 63));
    for (int64_t i = 1; i < nvals; i++) put_varint(out, (uint64_t)(vals[i] - vals[i - 1] - 1));
  }
  file_wbuf_u64(out, u->cubic);
  file_wbuf_u64(out, u->facex);
  file_wbuf_u64(out, (uint64_t)tabs.len);
  file_wbuf_bytes(out, tabs.data, tabs.len);
  file_wbuf_u64(out, (uint64_t)rlen);
  file_wbuf_bytes(out, p, rlen);
  file_wbuf_u64(out, (uint64_t)u->bits.len);
  file_wbuf_bytes(out, u->bits.data, u->bits.len);
  int failed = tabs.failed || u->bits.failed || out->failed;
  file_wbuf_free(&tabs);
  free(tb);
  free(rb);
  return failed ? hoct_fail(err, HOCT_ERR_NOMEM, "out of memory") : HOCT_OK;
}

/* The values present in an 8- or 16-bit volume, where they are few for their range (at most
 * half the integers between the least and the largest), as stent's are: the count, the
 * values in vals (increasing) and each value's index in map (by value - type minimum); 0
 * where the volume is not such. */
static int64_t values_present(const hoct_volume *vol, int64_t *vals, uint16_t *map) {
  int bits = tree_type_bits(vol->type);
  if (bits != 8 && bits != 16) return 0;
  int64_t lo = (int64_t)hoct_type_min(vol->type), span = (int64_t)1 << bits;
  int64_t n = hoct_volume_count(vol);
  memset(map, 0, (size_t)span * sizeof *map);
  for (int64_t i = 0; i < n; i++) map[(int64_t)tree_typed_get(vol->type, vol->data, i) - lo] = 1;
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

static void run_reset(cx_run *u) {
  memset(u->hist, 0, (size_t)CX_NCTX * CX_NSYM * sizeof *u->hist);
  u->bits.len = 0;
  u->bits.failed = 0;
  memset(&u->bw, 0, sizeof u->bw);
  u->bw.out = &u->bits;
  u->cubic = u->facex = 0;
  u->n = 0;
}

static void typed_set(hoct_type type, void *arr, int64_t i, int64_t v) {
  switch (type) {
  case HOCT_UINT8: ((uint8_t *)arr)[i] = (uint8_t)v; break;
  case HOCT_INT8: ((int8_t *)arr)[i] = (int8_t)v; break;
  case HOCT_UINT16: ((uint16_t *)arr)[i] = (uint16_t)v; break;
  case HOCT_INT16: ((int16_t *)arr)[i] = (int16_t)v; break;
  default: break;
  }
}

/* The indices of the values present, coded losslessly as 8- or 16-bit samples: the smaller
 * section of the two is kept (t->corners_exact says which); decoded corners are then exact. */
static hoct_status try_packed(hoct_tree *t, const hoct_volume *vol, cx_run *u, hoct_error *err) {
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
    memset(t->written, 0, (size_t)hoct_volume_count(&t->geom));
    run_reset(u);
    u->dec = di;
    iquant q;
    memset(&q, 0, sizeof q);
    q.step = 1;
    q.tmin = 0;
    q.tmax = d - 1;
    int64_t count = wide ? enc_exact_uint16_t(t, oi, &q, u) : enc_exact_uint8_t(t, oi, &q, u);
    cx_bitw_flush(&u->bw);
    st = write_section(&alt, u, count, vals, d, err);
    if (!st && alt.len < t->sec_corners.len) {
      file_wbuf tmp = t->sec_corners;
      t->sec_corners = alt;
      alt = tmp;
      t->corners_exact = 1;
      for (int64_t i = 0; i < n; i++)
        if (t->written[i])
          typed_set(vol->type, t->decoded->data, i,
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

hoct_status tree_codec_encode(hoct_tree *t, const hoct_volume *vol, int level, hoct_error *err) {
  (void)level;
  coder c;
  hoct_status st = coder_init(&c, t, err);
  if (st) return st;
  c.orig = vol;
  cx_run u;
  memset(&u, 0, sizeof u);
  size_t n = (size_t)hoct_volume_count(vol);
  u.toks = util_malloc(n);
  u.ctxs = util_malloc(n);
  u.hist = util_calloc((size_t)CX_NCTX * CX_NSYM, sizeof *u.hist);
  u.bw.out = &u.bits;
  u.dec = t->decoded->data;
  t->corners_exact = 0;
  if (!u.toks || !u.ctxs || !u.hist) st = hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  int64_t count = 0;
  if (!st && vol->type != HOCT_FLOAT32) {
    iquant q;
    iquant_init(&q, &c);
    switch (vol->type) {
    case HOCT_UINT8: count = enc_levels_uint8_t(t, vol->data, &q, &u); break;
    case HOCT_INT8: count = enc_levels_int8_t(t, vol->data, &q, &u); break;
    case HOCT_UINT16: count = enc_levels_uint16_t(t, vol->data, &q, &u); break;
    case HOCT_INT16: count = enc_levels_int16_t(t, vol->data, &q, &u); break;
    default: count = enc_levels_int32_t(t, vol->data, &q, &u); break;
    }
    t->stored_samples = count;
  } else if (!st) {
    c.run = &u;
    run_levels(&c);
    count = u.n;
  }
  if (!st) {
    cx_bitw_flush(&u.bw);
    st = write_section(&t->sec_corners, &u, count, NULL, 0, err);
  }
  /* with an exact octree (u_nodal = 0), where the values present are few */
  if (!st && vol->type != HOCT_FLOAT32 && t->u_nodal == 0) st = try_packed(t, vol, &u, err);
  file_wbuf_free(&u.bits);
  free(u.toks);
  free(u.ctxs);
  free(u.hist);
  return st;
}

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

hoct_status tree_codec_decode(hoct_tree *t, const unsigned char *data, size_t n,
                              const char *what, hoct_error *err) {
  file_rbuf r;
  file_rbuf_init(&r, data, n);
  uint64_t count = file_rbuf_u64(&r), mode = file_rbuf_u64(&r), nvals = 0;
  int64_t *vals = NULL;
  int bits = tree_type_bits(t->geom.type);
  if (!r.failed && mode == 1) {
    /* the values present: at most the type's, increasing, within the type */
    nvals = file_rbuf_u64(&r);
    if ((bits != 8 && bits != 16) || t->u_nodal != 0 || nvals < 2 ||
        nvals > ((uint64_t)1 << bits))
      return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner section's value table is malformed",
                       what);
    vals = util_malloc((size_t)nvals * sizeof *vals);
    if (!vals) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
    int64_t tmin = (int64_t)hoct_type_min(t->geom.type), tmax = (int64_t)hoct_type_max(t->geom.type);
    uint64_t z = get_varint(&r);
    vals[0] = (int64_t)(z >> 1) ^ -(int64_t)(z & 1);
    int ok = !r.failed && vals[0] >= tmin && vals[0] <= tmax;
    for (uint64_t i = 1; ok && i < nvals; i++) {
      uint64_t step = get_varint(&r);
      ok = !r.failed && step < ((uint64_t)1 << bits) && vals[i - 1] + 1 + (int64_t)step <= tmax;
      if (ok) vals[i] = vals[i - 1] + 1 + (int64_t)step;
    }
    if (!ok) {
      free(vals);
      return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner section's value table is malformed",
                       what);
    }
  } else if (!r.failed && mode != 0)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner section's mode %llu is unknown", what,
                     (unsigned long long)mode);
  uint64_t cubic = file_rbuf_u64(&r), facex = file_rbuf_u64(&r);

  uint64_t tlen = file_rbuf_u64(&r);
  const unsigned char *tp = file_rbuf_bytes(&r, r.failed || tlen > n ? 0 : (size_t)tlen);
  uint64_t rlen = file_rbuf_u64(&r);
  const unsigned char *rp = file_rbuf_bytes(&r, r.failed || rlen > n ? 0 : (size_t)rlen);
  uint64_t blen = file_rbuf_u64(&r);
  const unsigned char *bp = file_rbuf_bytes(&r, r.failed || blen > n ? 0 : (size_t)blen);
  hoct_status st = HOCT_OK;
  if (r.failed || tlen > n || rlen > n || blen > n || !tp || !rp || !bp || r.pos != n || rlen < 4)
    st = hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner section is malformed", what);
  else if (t->L < 64 && ((cubic | facex) >> t->L) != 0)
    st = hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner section flags unknown levels", what);
  if (st) {
    free(vals);
    return st;
  }
  int64_t nsamp = hoct_volume_count(&t->geom);
  int wide = nvals > 256;
  cx_tab *tb = util_calloc(1, sizeof *tb);
  uint8_t *lut = util_calloc((size_t)CX_NCTX * CX_M, 1);
  void *di = vals ? util_calloc((size_t)nsamp, wide ? 2 : 1) : NULL;
  if (!tb || !lut || (vals && !di)) {
    free(tb);
    free(lut);
    free(vals);
    free(di);
    return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  }
  if (!read_tables(tp, (size_t)tlen, tb, lut))
    st = hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner section's code tables are damaged", what);
  coder c;
  if (!st) st = coder_init(&c, t, err);
  if (!st) {
    cx_run u;
    memset(&u, 0, sizeof u);
    u.tab = tb;
    u.lut = lut;
    u.cubic = cubic;
    u.facex = facex;
    u.d.x = (uint32_t)rp[0] | (uint32_t)rp[1] << 8 | (uint32_t)rp[2] << 16 | (uint32_t)rp[3] << 24;
    u.d.p = rp + 4;
    u.d.end = rp + rlen;
    u.br.p = bp;
    u.br.end = bp + blen;
    int64_t got = 0;
    if (u.d.x < CX_L) u.d.failed = 1;
    if (!u.d.failed) {
      if (vals) {
        iquant q;
        memset(&q, 0, sizeof q);
        q.step = 1;
        q.tmax = (int64_t)nvals - 1;
        u.dec = di;
        got = wide ? dec_levels_uint16_t(t, NULL, &q, &u) : dec_levels_uint8_t(t, NULL, &q, &u);
        t->stored_samples = got;
        for (int64_t i = 0; i < nsamp; i++)
          if (t->written[i])
            typed_set(t->geom.type, t->decoded->data, i,
                      vals[wide ? ((uint16_t *)di)[i] : ((uint8_t *)di)[i]]);
      } else if (t->geom.type != HOCT_FLOAT32) {
        iquant q;
        iquant_init(&q, &c);
        u.dec = t->decoded->data;
        switch (t->geom.type) {
        case HOCT_UINT8: got = dec_levels_uint8_t(t, NULL, &q, &u); break;
        case HOCT_INT8: got = dec_levels_int8_t(t, NULL, &q, &u); break;
        case HOCT_UINT16: got = dec_levels_uint16_t(t, NULL, &q, &u); break;
        case HOCT_INT16: got = dec_levels_int16_t(t, NULL, &q, &u); break;
        default: got = dec_levels_int32_t(t, NULL, &q, &u); break;
        }
        t->stored_samples = got;
      } else {
        c.run = &u;
        run_levels(&c);
        got = u.n;
        if (c.failed) u.d.failed = 1;
      }
    }
    /* the stream ends where the encoder began: the state back at L, every byte used, the
     * raw bits used up to their last byte's zero padding */
    /* the traversal is the structure's: it codes every corner the cut implies, once (the
     * count is bounded by the structure before anything is allocated, tree_file.c) */
    if (!u.d.failed && !u.br.failed && got != (int64_t)count)
      st = hoct_fail(err, HOCT_ERR_CORRUPT,
                     "%s: corner section holds %llu samples, the structure needs %lld", what,
                     (unsigned long long)count, (long long)got);
    else if (u.d.failed || u.br.failed || u.d.x != CX_L || u.d.p != u.d.end ||
             u.br.p != u.br.end || u.br.acc != 0)
      st = hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner samples do not decode", what);
  }
  free(tb);
  free(lut);
  free(vals);
  free(di);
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

hoct_status tree_fill(hoct_tree *t, hoct_error *err) {
  (void)err;
  int64_t n = 0;
  /* finest first: a sample on a face shared by terminal nodes of different levels takes the
   * finer node's value */
  for (int l = t->L - 1; l >= 0; l--) {
    const tree_level *lv = &t->lv[l];
    for (int64_t k = 0; k < lv->n[2]; k++)
      for (int64_t j = 0; j < lv->n[1]; j++)
        for (int64_t i = 0; i < lv->n[0]; i++) {
          if (!tree_bit(lv->terminal, tree_node_index(lv, i, j, k))) continue;
          switch (t->geom.type) {
          case HOCT_UINT8: n += fill_uint8_t(t, l, i, j, k); break;
          case HOCT_INT8: n += fill_int8_t(t, l, i, j, k); break;
          case HOCT_UINT16: n += fill_uint16_t(t, l, i, j, k); break;
          case HOCT_INT16: n += fill_int16_t(t, l, i, j, k); break;
          case HOCT_INT32: n += fill_int32_t(t, l, i, j, k); break;
          case HOCT_FLOAT32: n += fill_float(t, l, i, j, k); break;
          }
        }
  }
  t->from_nonleaf = n;
  free(t->written);
  t->written = NULL;
  return HOCT_OK;
}
