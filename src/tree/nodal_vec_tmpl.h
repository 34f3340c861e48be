/* nodal.c's vector kernel (see nodal_tmpl.h): included by it once per lane count.
 * Placeholders: T (sample type), LANES (4 or 8), VNAME (the function's name). */

/* The rows of e0_rows64 in vector lanes, for full nodes with s a multiple of LANES (4 or 8):
 * lane i of vector v holds 2N + D at dx = v LANES + i; one row to the next adds a constant per
 * lane, so the row loop is loads, adds, a shift and the error, in the compiler's generic vectors
 * (SSE2 on baseline x86-64, NEON on arm64). The last sample of a row (dx = s) goes scalar.
 * Requires B = D (2 max|c| + 1) < 2^29: every lane value is some 2N + D (|.| <= B), every
 * increment the difference of two (<= 2B), and the one step past the last row stays within
 * 3B < 2^31. */
KERNEL int64_t VNAME(const T *d, int64_t nx, int64_t nxy, const tree_box *b,
                     const tree_corners_i *k) {
  typedef int32_t vi __attribute__((vector_size(4 * LANES)));
  typedef T vt __attribute__((vector_size(sizeof(T) * LANES)));
  const int sh = k->shift;
  const int64_t s = b->x1 - b->x0;
  const int nv = (int)(s / LANES);
  vi W[64 / LANES] = {{0}}, dW[64 / LANES] = {{0}}, emax = {0};
  int64_t e = 0;
  for (int64_t z = b->z0; z <= b->z1; z++) {
    rowgen g;
    rowgen_plane(&g, k, z - b->z0);
    const int64_t P = g.sx2 * g.f0 + g.D, S = 2 * (g.f1 - g.f0);
    const int64_t dP = g.sx2 * g.d0, dS = 2 * (g.d1 - g.d0);
    for (int v = 0; v < nv; v++) {
      int32_t w_[LANES], dw_[LANES]; /* whole-vector stores: element writes read the vector */
      for (int i = 0; i < LANES; i++) {
        int64_t dx = v * LANES + i;
        w_[i] = (int32_t)(P + S * dx);
        dw_[i] = (int32_t)(dP + dS * dx);
      }
      memcpy(&W[v], w_, sizeof w_);
      memcpy(&dW[v], dw_, sizeof dw_);
    }
    int64_t Wl = P + S * s, dWl = dP + dS * s;
    const T *row = d + b->x0 + nx * b->y0 + nxy * z;
    for (int64_t y = b->y0; y <= b->y1; y++, row += nx) {
      for (int v = 0; v < nv; v++) {
        vt x;
        memcpy(&x, row + v * LANES, sizeof x);
        vi df = __builtin_convertvector(x, vi) - (W[v] >> sh);
        vi m = df >> 31;
        df = (df ^ m) - m;
        vi gt = df > emax;
        emax = (emax & ~gt) | (df & gt);
        W[v] += dW[v];
      }
      int64_t dl = (int64_t)row[s] - (Wl >> sh);
      dl = dl < 0 ? -dl : dl;
      e = dl > e ? dl : e;
      Wl += dWl;
    }
  }
  for (int i = 0; i < LANES; i++) e = emax[i] > e ? emax[i] : e;
  return e;
}
#undef LANES
#undef VNAME
