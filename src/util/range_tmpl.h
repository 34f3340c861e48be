/* The smallest and largest of n samples of one type (hoct_volume_range), included by
 * util/volume.c once per type. Placeholders (#defined by the includer; #undef'd at the end): T,
 * the sample type; NAME(f), f suffixed with the type. */

static void NAME(range)(const T *p, int64_t n, double *min, double *max) {
  T lo = p[0], hi = p[0];
  for (int64_t i = 1; i < n; i++) {
    if (p[i] < lo) lo = p[i];
    if (p[i] > hi) hi = p[i];
  }
  *min = lo;
  *max = hi;
}
#undef T
