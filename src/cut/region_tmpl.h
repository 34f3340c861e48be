/* The region evaluation of one integer sample type (see bricks.c's region), included by
 * bricks.c once per type. Placeholders (#defined by the includer; #undef'd at the end): T, the
 * sample type; NAME(f), f suffixed with the type. Uses bricks.c's region, crun and
 * wide_point. */

/* Per cell: the corners once, then per texel layer along z the four z-blends and per row
 * the two x-faces of tree_interp_face (the same products, so the same exact integers as
 * tree_interp_at), then one multiply-add and a shift per texel. */
static void NAME(region)(const region *g, const T *src, T *dst) {
  const int64_t *px = g->pos[0], *py = g->pos[1], *pz = g->pos[2], *dx = g->dx;
  const int64_t snx = g->snx, snxy = g->snxy, dnx = g->dnx, dnxy = g->dnxy;
  const crun *rze = g->r[2] + g->nr[2], *rye = g->r[1] + g->nr[1], *rxe = g->r[0] + g->nr[0];
  for (const crun *rz = g->r[2]; rz < rze; rz++)
    for (const crun *ry = g->r[1]; ry < rye; ry++)
      for (const crun *rx = g->r[0]; rx < rxe; rx++) {
        const T *s = src + rx->cell + snx * ry->cell + snxy * rz->cell;
        const int64_t c[8] = {s[0],    s[1],        s[snx],        s[snx + 1],
                              s[snxy], s[snxy + 1], s[snxy + snx], s[snxy + snx + 1]};
        const int64_t sx = rx->ext, sy = ry->ext, sz = rz->ext;
        if (g->wide &&
            (double)sx * (double)sy * (double)sz >= (double)((int64_t)1 << (60 - g->cbits))) {
          for (int64_t z = rz->t0; z <= rz->t1; z++)
            for (int64_t y = ry->t0; y <= ry->t1; y++)
              for (int64_t xx = rx->t0; xx <= rx->t1; xx++)
                dst[xx + dnx * y + dnxy * z] =
                    (T)wide_point(c, rx, ry, rz, px[xx], py[y], pz[z], g->cbits);
          continue;
        }
        const int64_t M = 2 * sx * sy * sz;
        const int shift = (M & (M - 1)) ? -1 : __builtin_ctzll((unsigned long long)M);
        /* locals: stores through T (a char type for 8-bit data) may alias the run fields */
        const int64_t x0 = rx->t0, x1 = rx->t1, y0 = ry->t0, y1 = ry->t1;
        const int64_t ylo = ry->lo, zlo = rz->lo, z1 = rz->t1;
        /* the same sums, linear in dz and then dy: e_i = sz c_i + dz (c_{i+4} - c_i),
         * f0 = sy e0 + dy (e2 - e0), f1 - f0 likewise, P = 2 sx f0 + M / 2 */
        const int64_t g0 = c[4] - c[0], g1 = c[5] - c[1], g2 = c[6] - c[2], g3 = c[7] - c[3];
        for (int64_t z = rz->t0; z <= z1; z++) {
          const int64_t dz = pz[z] - zlo;
          const int64_t e0 = sz * c[0] + dz * g0, e1 = sz * c[1] + dz * g1;
          const int64_t e2 = sz * c[2] + dz * g2, e3 = sz * c[3] + dz * g3;
          const int64_t P0 = 2 * sx * sy * e0 + M / 2, Pd = 2 * sx * (e2 - e0);
          const int64_t S0 = 2 * sy * (e1 - e0), Sd = 2 * (e3 - e2 - e1 + e0);
          T *oz = dst + dnxy * z;
          for (int64_t y = y0; y <= y1; y++) {
            T *o = oz + dnx * y;
            const int64_t dy = py[y] - ylo;
            const int64_t P = P0 + dy * Pd, S = S0 + dy * Sd;
            if (shift >= 0) {
              for (int64_t xx = x0; xx <= x1; xx++)
                o[xx] = (T)(int32_t)((P + S * dx[xx]) >> shift);
            } else {
              for (int64_t xx = x0; xx <= x1; xx++) {
                int64_t n = P + S * dx[xx], q = n / M;
                o[xx] = (T)(int32_t)(n % M < 0 ? q - 1 : q);
              }
            }
          }
        }
      }
}
#undef NAME
#undef T
