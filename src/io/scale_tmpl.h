/* NIfTI scaling of one sample type, included by io/nifti.c once per type. Placeholders
 * (#defined by the includer; T is #undef'd at the end): T, the stored type; NAME(f), f
 * suffixed with the type; SCALE_FLOAT, defined for float (which has no fits: float data stays
 * float, so it is never asked). Both loops run from the end, so that dst may be src, or overlap
 * it from the start when float is wider than T. */

#ifndef SCALE_FLOAT
/* 1 when every src[i] * slope + inter is an integer in [lo, hi]. */
static int NAME(fits)(const T *src, int64_t n, double slope, double inter, double lo,
                      double hi) {
  for (int64_t i = 0; i < n; i++) {
    double s = (double)src[i] * slope + inter;
    if (!(s >= lo && s <= hi) || s != floor(s)) return 0;
  }
  return 1;
}
#endif

static void NAME(scale_same)(const T *src, T *dst, int64_t n, double slope, double inter) {
  for (int64_t i = n - 1; i >= 0; i--) dst[i] = (T)((double)src[i] * slope + inter);
}

static void NAME(scale_float)(const T *src, float *dst, int64_t n, double slope,
                              double inter) {
  for (int64_t i = n - 1; i >= 0; i--) dst[i] = (float)((double)src[i] * slope + inter);
}

#undef T
#undef SCALE_FLOAT
