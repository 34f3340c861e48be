/* surface_internal.h: helpers shared by the files of the surface stage (not public). */
#ifndef HOCT_SURFACE_INTERNAL_H
#define HOCT_SURFACE_INTERNAL_H

#include "hoct/surface.h"

/* gcd of |a| and |b| (0 when both are 0). */
int64_t hoct_gcd64_(int64_t a, int64_t b);

/* gcd of |a| and |b| in 128 bits (0 when both are 0). */
static inline __int128 hoct_gcd128_(__int128 a, __int128 b) {
  if (a < 0) a = -a;
  if (b < 0) b = -b;
  while (b) {
    __int128 t = a % b;
    a = b;
    b = t;
  }
  return a;
}

/* The generated table (discmc_table.c in the build folder, written by gen/discmc_gen.c). */
extern const hoct_discmc_case hoct_discmc_table_[256];

/* A point in homogeneous 128-bit form, for the exact intermediate steps of clipping. */
typedef struct hoct_hpoint_ {
  __int128 x[3];
  __int128 w;
} hoct_hpoint_;

/* Reduces a homogeneous point (w != 0) to w > 0 and gcd 1; returns 0 when it does not fit in
 * 64 bits. */
int hoct_hpoint_reduce_(const hoct_hpoint_ *h, hoct_xpoint *out);

#endif
