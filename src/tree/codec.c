/* The compressed volume: the corner samples that terminal nodes need, each stored once.
 *
 * Levels are coded top-down. At level k the new lattice points are the corners of active
 * level-k nodes (at or above the cut) that are not on the coarser lattice. Each is predicted
 * by the shared interpolation of its parent's (already decoded) corners; the residual is
 * quantized with step 2q + 1 (q = u_quant, integer types), so the stored corner is within q of
 * the original, and the decoder repeats the same steps. Residuals go through zigzag coding
 * into one byte each (255 escapes to a varint side stream), then zstd.
 * float32 uses q = 0: the residual is the difference of order-preserving bit patterns, so
 * corners are bit-exact. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "tree_internal.h"

typedef struct coder {
  hoct_tree *t;
  const hoct_volume *orig; /* NULL when decoding */
  hoct_wbuf bytes, esc;    /* encoding */
  const unsigned char *bp, *ep; /* decoding */
  size_t bn, en, bi, ei;
  int64_t step;
  double tmin, tmax;
  int failed;
  int counting;   /* only count the points */
  int64_t count;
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

static void put_residual(coder *c, int64_t r) {
  uint64_t z = ((uint64_t)r << 1) ^ (uint64_t)(r >> 63);
  if (z < 255) {
    hoct_wbuf_u8(&c->bytes, (uint8_t)z);
    return;
  }
  hoct_wbuf_u8(&c->bytes, 255);
  z -= 255;
  while (z >= 0x80) {
    hoct_wbuf_u8(&c->esc, (uint8_t)(z | 0x80));
    z >>= 7;
  }
  hoct_wbuf_u8(&c->esc, (uint8_t)z);
}

static int64_t get_residual(coder *c) {
  if (c->bi >= c->bn) { c->failed = 1; return 0; }
  uint64_t z = c->bp[c->bi++];
  if (z == 255) {
    uint64_t v = 0;
    int shift = 0;
    for (;;) {
      if (c->ei >= c->en || shift > 63) { c->failed = 1; return 0; }
      uint8_t b = c->ep[c->ei++];
      v |= (uint64_t)(b & 0x7f) << shift;
      shift += 7;
      if (!(b & 0x80)) break;
    }
    z = v + 255;
  }
  return (int64_t)(z >> 1) ^ -(int64_t)(z & 1);
}

static int leaf_active(const hoct_tree *t, int64_t i, int64_t j, int64_t k) {
  if (t->L == 0) return 1;
  const hoct_level *p = &t->lv[t->L - 1];
  int64_t pi = hoct_node_index(p, i >> 1, j >> 1, k >> 1);
  return hoct_bit(p->active, pi) && !hoct_bit(p->terminal, pi);
}

static int node_active(const hoct_tree *t, int l, int64_t i, int64_t j, int64_t k) {
  if (l == t->L) return leaf_active(t, i, j, k);
  const hoct_level *lv = &t->lv[l];
  return hoct_bit(lv->active, hoct_node_index(lv, i, j, k));
}

static double sample_get(const hoct_volume *v, int64_t idx) {
  switch (v->type) {
  case HOCT_UINT8: return ((const uint8_t *)v->data)[idx];
  case HOCT_INT8: return ((const int8_t *)v->data)[idx];
  case HOCT_UINT16: return ((const uint16_t *)v->data)[idx];
  case HOCT_INT16: return ((const int16_t *)v->data)[idx];
  case HOCT_INT32: return ((const int32_t *)v->data)[idx];
  case HOCT_FLOAT32: return ((const float *)v->data)[idx];
  }
  return 0;
}

static void sample_set(hoct_volume *v, int64_t idx, double x) {
  switch (v->type) {
  case HOCT_UINT8: ((uint8_t *)v->data)[idx] = (uint8_t)x; break;
  case HOCT_INT8: ((int8_t *)v->data)[idx] = (int8_t)x; break;
  case HOCT_UINT16: ((uint16_t *)v->data)[idx] = (uint16_t)x; break;
  case HOCT_INT16: ((int16_t *)v->data)[idx] = (int16_t)x; break;
  case HOCT_INT32: ((int32_t *)v->data)[idx] = (int32_t)x; break;
  case HOCT_FLOAT32: ((float *)v->data)[idx] = (float)x; break;
  }
}

/* Prediction of lattice point (x, y, z) from the parent of active node (ci, cj, ck) at level
 * l, using the decoded corners. */
static double predict(const hoct_tree *t, int l, int64_t ci, int64_t cj, int64_t ck, int64_t x,
                      int64_t y, int64_t z) {
  if (l == 0) return 0;
  hoct_box b;
  hoct_node_box(t, l - 1, ci >> 1, cj >> 1, ck >> 1, &b);
  const hoct_volume *d = t->decoded;
  int64_t nx = d->dims[0], nxy = nx * d->dims[1];
  if (d->type == HOCT_FLOAT32) {
    double c[8];
    for (int q = 0; q < 8; q++)
      c[q] = ((const float *)d->data)[((q & 1) ? b.x1 : b.x0) + nx * ((q & 2) ? b.y1 : b.y0) +
                                      nxy * ((q & 4) ? b.z1 : b.z0)];
    hoct_corners_f k;
    hoct_interp_setup_f(&k, &b, c);
    return hoct_interp_point_f(&k, &b, x, y, z);
  }
  int64_t c[8];
  for (int q = 0; q < 8; q++)
    c[q] = (int64_t)sample_get(d, ((q & 1) ? b.x1 : b.x0) + nx * ((q & 2) ? b.y1 : b.y0) +
                                      nxy * ((q & 4) ? b.z1 : b.z0));
  hoct_corners_i k;
  hoct_interp_setup_i(&k, &b, c, hoct_type_bits(d->type));
  return hoct_interp_point_i(&k, &b, x, y, z);
}

/* Codes (or decodes) one lattice point. */
static void code_point(coder *c, int l, int64_t ci, int64_t cj, int64_t ck, int64_t x,
                       int64_t y, int64_t z) {
  if (c->counting) {
    c->count++;
    return;
  }
  hoct_tree *t = c->t;
  hoct_volume *d = t->decoded;
  int64_t idx = x + d->dims[0] * (y + d->dims[1] * z);
  double pred = predict(t, l, ci, cj, ck, x, y, z);
  double rec;
  if (d->type == HOCT_FLOAT32) {
    int64_t po = f_ord((float)pred);
    int64_t r;
    if (c->orig) {
      r = (int64_t)f_ord(((const float *)c->orig->data)[idx]) - po;
      put_residual(c, r);
    } else {
      r = get_residual(c);
      if (po + r < 0 || po + r > 0xffffffffLL) { c->failed = 1; r = 0; }
    }
    rec = f_unord((uint32_t)(po + r));
  } else {
    int64_t p = (int64_t)pred, qr;
    if (c->orig) {
      int64_t r = (int64_t)sample_get(c->orig, idx) - p;
      int64_t h = (c->step - 1) / 2;
      qr = r >= 0 ? (r + h) / c->step : -((-r + h) / c->step);
      put_residual(c, qr);
    } else {
      qr = get_residual(c);
      if (qr > ((int64_t)1 << 40) || qr < -((int64_t)1 << 40)) { c->failed = 1; qr = 0; }
    }
    rec = (double)(p + qr * c->step);
    if (rec < c->tmin) rec = c->tmin;
    if (rec > c->tmax) rec = c->tmax;
  }
  sample_set(d, idx, rec);
  hoct_bit_set(t->written, idx);
  t->stored_samples++;
}

static int on_coarse(int64_t i, int64_t n) { return (i & 1) == 0 || i == n; }

static void run_levels(coder *c) {
  hoct_tree *t = c->t;
  const int64_t *dims = t->geom.dims;
  for (int l = 0; l <= t->L && !c->failed; l++) {
    const hoct_level *lv = &t->lv[l];
    int64_t s = lv->size;
    for (int64_t k = 0; k <= lv->n[2]; k++) {
      int64_t z = k * s < dims[2] - 1 ? k * s : dims[2] - 1;
      for (int64_t j = 0; j <= lv->n[1]; j++) {
        int64_t y = j * s < dims[1] - 1 ? j * s : dims[1] - 1;
        for (int64_t i = 0; i <= lv->n[0]; i++) {
          if (l > 0 && on_coarse(i, lv->n[0]) && on_coarse(j, lv->n[1]) &&
              on_coarse(k, lv->n[2]))
            continue;
          /* the first active node having this point as a corner, in a fixed order */
          int found = 0;
          int64_t fi = 0, fj = 0, fk = 0;
          for (int64_t ck = k - 1; ck <= k && !found; ck++) {
            if (ck < 0 || ck >= lv->n[2]) continue;
            for (int64_t cj = j - 1; cj <= j && !found; cj++) {
              if (cj < 0 || cj >= lv->n[1]) continue;
              for (int64_t ci = i - 1; ci <= i && !found; ci++) {
                if (ci < 0 || ci >= lv->n[0]) continue;
                if (node_active(t, l, ci, cj, ck)) { found = 1; fi = ci; fj = cj; fk = ck; }
              }
            }
          }
          if (!found) continue;
          int64_t x = i * s < dims[0] - 1 ? i * s : dims[0] - 1;
          code_point(c, l, fi, fj, fk, x, y, z);
          if (c->failed) return;
        }
      }
    }
  }
}

static hoct_status coder_init(coder *c, hoct_tree *t, hoct_error *err) {
  memset(c, 0, sizeof *c);
  c->t = t;
  c->step = 2 * (int64_t)t->u_quant + 1;
  c->tmin = hoct_type_min(t->geom.type);
  c->tmax = hoct_type_max(t->geom.type);
  int64_t n = hoct_volume_count(&t->geom);
  t->written = calloc((size_t)(n / 8 + 1), 1);
  if (!t->written) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  hoct_status st = hoct_volume_create(&t->decoded, t->geom.dims, t->geom.type, err);
  if (st) return st;
  hoct_volume_copy_geometry(t->decoded, &t->geom);
  t->stored_samples = 0;
  return HOCT_OK;
}

hoct_status hoct_codec_encode(hoct_tree *t, const hoct_volume *vol, int level, hoct_error *err) {
  coder c;
  hoct_status st = coder_init(&c, t, err);
  if (st) return st;
  c.orig = vol;
  run_levels(&c);
  hoct_wbuf *out = &t->sec_corners;
  hoct_wbuf_u64(out, (uint64_t)t->stored_samples);
  hoct_wbuf_u64(out, (uint64_t)c.esc.len);
  hoct_wbuf tmp = {0};
  st = hoct_zstd_compress(&tmp, c.bytes.data, c.bytes.len, level, err);
  if (!st) {
    hoct_wbuf_u64(out, (uint64_t)tmp.len);
    hoct_wbuf_bytes(out, tmp.data, tmp.len);
    tmp.len = 0;
    st = hoct_zstd_compress(&tmp, c.esc.data, c.esc.len, level, err);
  }
  if (!st) {
    hoct_wbuf_u64(out, (uint64_t)tmp.len);
    hoct_wbuf_bytes(out, tmp.data, tmp.len);
  }
  int failed = c.bytes.failed || c.esc.failed || out->failed;
  hoct_wbuf_free(&tmp);
  hoct_wbuf_free(&c.bytes);
  hoct_wbuf_free(&c.esc);
  if (st) return st;
  if (failed) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  return HOCT_OK;
}

/* The decoder knows how many corners the structure implies before it reads them. */
static int64_t count_corners(hoct_tree *t) {
  coder c;
  memset(&c, 0, sizeof c);
  c.t = t;
  c.counting = 1;
  run_levels(&c);
  return c.count;
}

hoct_status hoct_codec_decode(hoct_tree *t, const unsigned char *data, size_t n,
                              const char *what, hoct_error *err) {
  hoct_rbuf r;
  hoct_rbuf_init(&r, data, n);
  uint64_t count = hoct_rbuf_u64(&r), esc_len = hoct_rbuf_u64(&r);
  uint64_t blen = hoct_rbuf_u64(&r);
  const unsigned char *bz = hoct_rbuf_bytes(&r, r.failed ? 0 : (size_t)(blen <= n ? blen : n + 1));
  uint64_t elen = hoct_rbuf_u64(&r);
  const unsigned char *ez = hoct_rbuf_bytes(&r, r.failed ? 0 : (size_t)(elen <= n ? elen : n + 1));
  if (r.failed || !bz || !ez || r.pos != n)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner section is malformed", what);
  int64_t expect = count_corners(t);
  if ((int64_t)count != expect)
    return hoct_fail(err, HOCT_ERR_CORRUPT,
                     "%s: corner section holds %llu samples, the structure needs %lld", what,
                     (unsigned long long)count, (long long)expect);
  if (esc_len > 10 * count)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner escape stream too long", what);
  coder c;
  hoct_status st = coder_init(&c, t, err);
  if (st) return st;
  unsigned char *bytes = malloc(count ? count : 1), *esc = malloc(esc_len ? esc_len : 1);
  if (!bytes || !esc) {
    free(bytes);
    free(esc);
    return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  }
  st = hoct_zstd_decompress(bz, blen, bytes, count, what, err);
  if (!st) st = hoct_zstd_decompress(ez, elen, esc, esc_len, what, err);
  if (!st) {
    c.bp = bytes; c.bn = count; c.ep = esc; c.en = esc_len;
    run_levels(&c);
    if (c.failed || c.bi != c.bn || c.ei != c.en)
      st = hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner samples do not decode", what);
  }
  free(bytes);
  free(esc);
  return st;
}

/* ---- filling the rest: each terminal node interpolates its samples ------------------- */

#define FILL(T, ROWT, SETUP, ROW, CTYPE)                                                  \
  static int64_t fill_##T(hoct_tree *t, int l, int64_t i, int64_t j, int64_t k) {         \
    hoct_volume *d = t->decoded;                                                          \
    T *p = (T *)d->data;                                                                  \
    int64_t nx = d->dims[0], nxy = nx * d->dims[1], n = 0;                                \
    hoct_box b;                                                                           \
    hoct_node_box(t, l, i, j, k, &b);                                                     \
    CTYPE c[8];                                                                           \
    for (int q = 0; q < 8; q++)                                                           \
      c[q] = (CTYPE)p[((q & 1) ? b.x1 : b.x0) + nx * ((q & 2) ? b.y1 : b.y0) +            \
                      nxy * ((q & 4) ? b.z1 : b.z0)];                                     \
    SETUP;                                                                                \
    ROWT buf[512];                                                                        \
    for (int64_t z = b.z0; z <= b.z1; z++)                                                \
      for (int64_t y = b.y0; y <= b.y1; y++) {                                            \
        int face = z == b.z0 || z == b.z1 || y == b.y0 || y == b.y1;                      \
        for (int64_t xa = b.x0; xa <= b.x1; xa += 512) {                                  \
          int64_t xb = xa + 511 < b.x1 ? xa + 511 : b.x1;                                 \
          ROW;                                                                            \
          for (int64_t x = xa; x <= xb; x++) {                                            \
            int64_t idx = x + nx * y + nxy * z;                                           \
            if (face || x == b.x0 || x == b.x1) {                                         \
              if (hoct_bit(t->written, idx)) continue;                                    \
              hoct_bit_set(t->written, idx);                                              \
            }                                                                             \
            p[idx] = (T)buf[x - xa];                                                      \
            n++;                                                                          \
          }                                                                               \
        }                                                                                 \
      }                                                                                   \
    return n;                                                                             \
  }

#define ISETUP hoct_corners_i kk; hoct_interp_setup_i(&kk, &b, c, hoct_type_bits(d->type))
#define IROW hoct_interp_row_i(&kk, &b, y, z, xa, xb, buf)
FILL(uint8_t, int32_t, ISETUP, IROW, int64_t)
FILL(int8_t, int32_t, ISETUP, IROW, int64_t)
FILL(uint16_t, int32_t, ISETUP, IROW, int64_t)
FILL(int16_t, int32_t, ISETUP, IROW, int64_t)
FILL(int32_t, int32_t, ISETUP, IROW, int64_t)
FILL(float, float, hoct_corners_f kk; hoct_interp_setup_f(&kk, &b, c),
     hoct_interp_row_f(&kk, &b, y, z, xa, xb, buf), double)

hoct_status hoct_tree_fill(hoct_tree *t, hoct_error *err) {
  (void)err;
  int64_t n = 0;
  /* finest first: a sample on a face shared by terminal nodes of different levels takes the
   * finer node's value */
  for (int l = t->L - 1; l >= 0; l--) {
    const hoct_level *lv = &t->lv[l];
    for (int64_t k = 0; k < lv->n[2]; k++)
      for (int64_t j = 0; j < lv->n[1]; j++)
        for (int64_t i = 0; i < lv->n[0]; i++) {
          if (!hoct_bit(lv->terminal, hoct_node_index(lv, i, j, k))) continue;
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
