/* util/exact.h: exact integer arithmetic that every stage uses: products checked against a
 * limit, gcds in 64 and 128 bits. The surface's planes and points are integers and the mesh's
 * merge is exact, so these are on the inner loops: all are inline. */
#ifndef HOCT_UTIL_EXACT_H
#define HOCT_UTIL_EXACT_H

#include <stdint.h>

/* 128-bit integers (GCC and Clang), for products of two 64-bit coordinates. */
typedef __int128 util_i128;

/* a * b into *out unless either is negative, or the product overflows int64 or exceeds limit;
 * returns 1 when ok. The check comes before the product, so nothing wraps. */
static inline int util_mul_ok(int64_t a, int64_t b, int64_t limit, int64_t *out) {
  if (a < 0 || b < 0) return 0;
  if (a != 0 && b > limit / a) return 0;
  if (a * b > limit) return 0;
  *out = a * b;
  return 1;
}

/* gcd of |a| and |b| (0 when both are 0). */
static inline int64_t util_gcd64(int64_t a, int64_t b) {
  if (a < 0) a = -a;
  if (b < 0) b = -b;
  while (b) {
    int64_t t = a % b;
    a = b;
    b = t;
  }
  return a;
}

/* gcd of |a| and |b| in 128 bits (0 when both are 0). */
static inline util_i128 util_gcd128(util_i128 a, util_i128 b) {
  if (a < 0) a = -a;
  if (b < 0) b = -b;
  while (b) {
    util_i128 t = a % b;
    a = b;
    b = t;
  }
  return a;
}

/* Binary gcd of unsigned a and b (Stein's: no divisions, for the mesh's line keys). */
static inline uint64_t util_gcd_u64(uint64_t a, uint64_t b) {
  if (!a) return b;
  if (!b) return a;
  int s = __builtin_ctzll(a | b);
  a >>= __builtin_ctzll(a);
  do {
    b >>= __builtin_ctzll(b);
    if (a > b) {
      uint64_t t = a;
      a = b;
      b = t;
    }
    b -= a;
  } while (b);
  return a << s;
}

#endif
