/* The seam pass of one integer sample type (see bricks.c's seam_pass), included by bricks.c
 * once per type. Placeholders (#defined by the includer; #undef'd at the end): T, the sample type;
 * NAME(f), f suffixed with the type. Uses bricks.c's SEAM_FN. */

/* One face texel against the decoded sample, as integers (exact in double too, so the same
 * seam as in double): a statement on the loop's locals */
#define SEAM_INT_TEXEL(xx)                                \
  do {                                                    \
    int64_t dd = (int64_t)ro[xx] - (int64_t)rd[px[xx]];   \
    if (dd) {                                             \
      (*count)++;                                         \
      dd = dd < 0 ? -dd : dd;                             \
      mx = dd > mx ? dd : mx;                             \
    }                                                     \
  } while (0)

/* The seam of a brick o of T0 x T1 x T2 texels (border b) against the decoded volume d (rows
 * of nx samples, slices of nxy) at the texel positions px, py, pz into *seam; *count (not
 * reset) counts the face texels that differ. */
SEAM_FN void NAME(seam)(const T *o, const T *d, const int64_t *px, const int64_t *py,
                        const int64_t *pz, int64_t T0, int64_t T1, int64_t T2, int64_t nx,
                        int64_t nxy, int64_t b, int64_t *count, double *seam) {
  int64_t mx = 0;
  for (int64_t z = b; z <= T2 - 1 - b; z++) {
    const T *oz = o + T0 * T1 * z, *dz = d + nxy * pz[z];
    const int zf = z == b || z == T2 - 1 - b;
    for (int64_t y = b; y <= T1 - 1 - b; y++) {
      const T *ro = oz + T0 * y, *rd = dz + nx * py[y];
      if (zf || y == b || y == T1 - 1 - b) {
        for (int64_t xx = b; xx <= T0 - 1 - b; xx++) SEAM_INT_TEXEL(xx);
      } else {
        SEAM_INT_TEXEL(b);
        SEAM_INT_TEXEL(T0 - 1 - b);
      }
    }
  }
  *seam = (double)mx;
}
#undef SEAM_INT_TEXEL
#undef NAME
#undef T
