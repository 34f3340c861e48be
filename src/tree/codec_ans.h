/* The corner codec's entropy coder (codec.c only): a static-model rANS coder over a
 * context-selected table per residual, and a bit stream for the low bits.
 *
 * A residual q is coded as z = zigzag(q) split into a token and raw bits (an exp-Golomb-like
 * binarisation with one mantissa bit in the token): z < 16 is its own token; otherwise, with
 * n = floor(log2 z) >= 4, the token is 16 + 2 (n - 4) + (bit n - 1 of z), and the n - 1 bits
 * below it go to the bit stream. Tokens are coded by rANS (32-bit state, bytes, 12-bit
 * probabilities) with one frequency table per context, the tables fitted to the file and
 * stored in it. The encoder divides by a frequency with a multiply (exact for x < 2^31); the
 * decoder needs one table lookup and a multiply per token. */
#ifndef HOCT_CODEC_ANS_H
#define HOCT_CODEC_ANS_H

#include <stdint.h>
#include <string.h>
#include "file/container.h"

#define CX_NSYM 136             /* tokens: n <= 63 */
#define CX_PB 12                /* probability bits */
#define CX_M (1u << CX_PB)
#define CX_L (1u << 23)         /* the state stays in [L, 256 L) */
#define CX_NACT 12              /* activity classes */
#define CX_NCTX (3 * 3 * CX_NACT) /* level class x point class x activity */

static inline int cx_bitlen(uint64_t v) { return v ? 64 - __builtin_clzll(v) : 0; }

/* The context of a point: lc 0 (nodes of size 2), 1 (size 4), 2 (larger); pc 0 (edge
 * midpoint), 1 (face centre), 2 (node centre); e an activity estimate in steps. */
static inline int cx_ctx(int lc, int pc, uint64_t e) {
  int a = cx_bitlen(e);
  return (lc * 3 + pc) * CX_NACT + (a < CX_NACT - 1 ? a : CX_NACT - 1);
}

static inline int cx_token(uint64_t z, int *nb, uint64_t *bits) {
  if (z < 16) {
    *nb = 0;
    *bits = 0;
    return (int)z;
  }
  int n = 63 - __builtin_clzll(z);
  *nb = n - 1;
  *bits = z & (((uint64_t)1 << (n - 1)) - 1);
  return 16 + 2 * (n - 4) + (int)((z >> (n - 1)) & 1);
}

/* ---- the raw-bit stream, least significant bit first ---- */
typedef struct cx_bitw {
  file_wbuf *out;
  uint64_t acc;
  int n;
} cx_bitw;

static inline void cx_bitw_put32(cx_bitw *w, uint64_t v, int nb) {
  w->acc |= v << w->n;
  w->n += nb;
  if (w->n >= 32) {
    file_wbuf_u32(w->out, (uint32_t)w->acc);
    w->acc >>= 32;
    w->n -= 32;
  }
}
static inline void cx_bitw_put(cx_bitw *w, uint64_t v, int nb) {
  if (nb > 32) {
    cx_bitw_put32(w, v & 0xffffffffu, 32);
    v >>= 32;
    nb -= 32;
  }
  if (nb) cx_bitw_put32(w, v, nb);
}
static inline void cx_bitw_flush(cx_bitw *w) {
  while (w->n > 0) {
    file_wbuf_u8(w->out, (uint8_t)w->acc);
    w->acc >>= 8;
    w->n -= 8;
  }
  w->n = 0;
  w->acc = 0;
}

typedef struct cx_bitr {
  const unsigned char *p, *end;
  uint64_t acc;
  int n, failed;
} cx_bitr;

static inline uint64_t cx_bitr_get32(cx_bitr *r, int nb) {
  while (r->n < nb) {
    if (r->p < r->end) r->acc |= (uint64_t)*r->p++ << r->n;
    else r->failed = 1;
    r->n += 8;
  }
  uint64_t v = r->acc & (((uint64_t)1 << nb) - 1);
  r->acc >>= nb;
  r->n -= nb;
  return v;
}
static inline uint64_t cx_bitr_get(cx_bitr *r, int nb) {
  if (nb > 32) {
    uint64_t lo = cx_bitr_get32(r, 32);
    return lo | cx_bitr_get32(r, nb - 32) << 32;
  }
  return nb ? cx_bitr_get32(r, nb) : 0;
}

/* ---- the tables and the rANS state ---- */
typedef struct cx_tab {
  uint16_t freq[CX_NCTX][CX_NSYM], start[CX_NCTX][CX_NSYM];
  uint8_t used[CX_NCTX];
} cx_tab;

/* Decoding one token of context ctx (lut: CX_M symbols per context). */
typedef struct cx_dec {
  uint32_t x;
  const unsigned char *p, *end;
  int failed;
} cx_dec;

static inline int cx_get(cx_dec *d, const cx_tab *tb, const uint8_t *lut, int ctx) {
  uint32_t slot = d->x & (CX_M - 1);
  int s = lut[(size_t)ctx * CX_M + slot];
  d->x = (uint32_t)tb->freq[ctx][s] * (d->x >> CX_PB) + slot - tb->start[ctx][s];
  while (d->x < CX_L) {
    if (d->p < d->end) d->x = d->x << 8 | *d->p++;
    else {
      d->failed = 1;
      d->x = CX_L;
    }
  }
  return s;
}

#endif
