/* The size-2 level's min/max of one integer sample type, separably and in the compiler's
 * generic vectors (see tree.c), included by tree.c once per type. Placeholders: T, the sample
 * type; NAME(f), f suffixed with the type. Uses tree.c's MINMAX_CLONES, VMIN, VMAX, SMIN and
 * SMAX. */

/* lo/hi[x] = min/max over the arrays a[x], b[x] and (when c) c[x], x < n */
static inline __attribute__((always_inline)) void NAME(range3)(
    const T *a, const T *b, const T *c, int64_t n, T *lo, T *hi) {
  typedef T vt __attribute__((vector_size(16)));
  const int64_t L = 16 / sizeof(T);
  int64_t x = 0;
  for (; x + L <= n; x += L) {
    vt va, vb, vc, l, h;
    memcpy(&va, a + x, 16);
    memcpy(&vb, b + x, 16);
    l = VMIN(va, vb);
    h = VMAX(va, vb);
    if (c) {
      memcpy(&vc, c + x, 16);
      l = VMIN(l, vc);
      h = VMAX(h, vc);
    }
    memcpy(lo + x, &l, 16);
    memcpy(hi + x, &h, 16);
  }
  for (; x < n; x++) {
    T l = SMIN(a[x], b[x]), h = SMAX(a[x], b[x]);
    if (c) {
      l = SMIN(l, c[x]);
      h = SMAX(h, c[x]);
    }
    lo[x] = l;
    hi[x] = h;
  }
}

/* the same over lo/hi arrays already reduced: lo = min(lo_a, lo_b[, lo_c]) */
static inline __attribute__((always_inline)) void NAME(reduce3)(
    const T *la, const T *ha, const T *lb, const T *hb, const T *lc, const T *hc, int64_t n,
    T *lo, T *hi) {
  typedef T vt __attribute__((vector_size(16)));
  const int64_t L = 16 / sizeof(T);
  int64_t x = 0;
  for (; x + L <= n; x += L) {
    vt a, b, l, h;
    memcpy(&a, la + x, 16);
    memcpy(&b, lb + x, 16);
    l = VMIN(a, b);
    memcpy(&a, ha + x, 16);
    memcpy(&b, hb + x, 16);
    h = VMAX(a, b);
    if (lc) {
      memcpy(&a, lc + x, 16);
      memcpy(&b, hc + x, 16);
      l = VMIN(l, a);
      h = VMAX(h, b);
    }
    memcpy(lo + x, &l, 16);
    memcpy(hi + x, &h, 16);
  }
  for (; x < n; x++) {
    T l = SMIN(la[x], lb[x]), h = SMAX(ha[x], hb[x]);
    if (lc) {
      l = SMIN(l, lc[x]);
      h = SMAX(h, hc[x]);
    }
    lo[x] = l;
    hi[x] = h;
  }
}

MINMAX_CLONES static int NAME(minmax_fast)(hoct_tree *t, const hoct_volume *vol) {
  const T *d = (const T *)vol->data;
  const int64_t nx = vol->dims[0], ny = vol->dims[1], nz = vol->dims[2], nxy = nx * ny;
  tree_level *lv = &t->lv[t->L - 1];
  if (lv->size != 2) return 0;
  T *buf = util_malloc((size_t)(2 * nxy + 2 * nx) * sizeof(T));
  if (!buf) return 0;
  T *zlo = buf, *zhi = buf + nxy, *ylo = buf + 2 * nxy, *yhi = ylo + nx;
  T *mn = (T *)lv->min, *mx = (T *)lv->max;
  int64_t idx = 0;
  for (int64_t k = 0; k < lv->n[2]; k++) {
    int64_t z0 = 2 * k, z1 = z0 + 2 < nz - 1 ? z0 + 2 : nz - 1;
    NAME(range3)(d + nxy * z0, d + nxy * (z0 + 1), z1 > z0 + 1 ? d + nxy * z1 : NULL,
               nxy, zlo, zhi);
    for (int64_t j = 0; j < lv->n[1]; j++) {
      int64_t y0 = 2 * j, y1 = y0 + 2 < ny - 1 ? y0 + 2 : ny - 1;
      int three = y1 > y0 + 1;
      NAME(reduce3)(zlo + nx * y0, zhi + nx * y0, zlo + nx * (y0 + 1),
                  zhi + nx * (y0 + 1), three ? zlo + nx * y1 : NULL,
                  three ? zhi + nx * y1 : NULL, nx, ylo, yhi);
      for (int64_t i = 0; i < lv->n[0]; i++, idx++) {
        int64_t x0 = 2 * i;
        T l = SMIN(ylo[x0], ylo[x0 + 1]), h = SMAX(yhi[x0], yhi[x0 + 1]);
        if (x0 + 2 < nx) {
          l = SMIN(l, ylo[x0 + 2]);
          h = SMAX(h, yhi[x0 + 2]);
        }
        mn[idx] = l;
        mx[idx] = h;
      }
    }
  }
  free(buf);
  return 1;
}
#undef T
