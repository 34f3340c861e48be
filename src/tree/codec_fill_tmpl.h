/* Filling the samples of one terminal node of one sample type, within a clip box, with its
 * interpolation (codec.c's fill_box), included by codec.c once per type. Placeholders: T, the sample type;
 * ROWT, the type of an interpolated row (int32_t, or float); CTYPE, the corners' (int64_t,
 * or double); FILL_FLOAT, 1 for float32 (the float interpolation), else 0; NAME(f), f
 * suffixed with the type. */

static void NAME(fill)(hoct_tree *t, hoct_volume *d, int l, int64_t i, int64_t j, int64_t k,
                          const tree_box *clip) {
  T *p = (T *)d->data;
  int64_t nx = d->dims[0], nxy = nx * d->dims[1];
  tree_box b;
  tree_node_box(t, l, i, j, k, &b);
  CTYPE c[8];
  for (int q = 0; q < 8; q++)
    c[q] = (CTYPE)p[((q & 1) ? b.x1 : b.x0) + nx * ((q & 2) ? b.y1 : b.y0) +
                    nxy * ((q & 4) ? b.z1 : b.z0)];
#if FILL_FLOAT
  tree_corners_f kk;
  tree_interp_setup_f(&kk, &b, c);
#else
  tree_corners_i kk;
  tree_interp_setup_i(&kk, &b, c, tree_type_bits(d->type));
#endif
  ROWT buf[512];
  const int64_t z0 = b.z0 > clip->z0 ? b.z0 : clip->z0, z1 = b.z1 < clip->z1 ? b.z1 : clip->z1;
  const int64_t y0 = b.y0 > clip->y0 ? b.y0 : clip->y0, y1 = b.y1 < clip->y1 ? b.y1 : clip->y1;
  const int64_t x0 = b.x0 > clip->x0 ? b.x0 : clip->x0, x1 = b.x1 < clip->x1 ? b.x1 : clip->x1;
  for (int64_t z = z0; z <= z1; z++)
    for (int64_t y = y0; y <= y1; y++) {
      int face = z == b.z0 || z == b.z1 || y == b.y0 || y == b.y1;
      for (int64_t xa = x0; xa <= x1; xa += 512) {
        int64_t xb = xa + 511 < x1 ? xa + 511 : x1;
#if FILL_FLOAT
        tree_interp_row_f(&kk, &b, y, z, xa, xb, buf);
#else
        tree_interp_row_i(&kk, &b, y, z, xa, xb, buf);
#endif
        for (int64_t x = xa; x <= xb; x++) {
          int64_t idx = x + nx * y + nxy * z;
          if (face || x == b.x0 || x == b.x1) {
            if (t->written[idx]) continue;
            t->written[idx] = 2; /* filled: 1 is coded */
          }
          p[idx] = (T)buf[x - xa];
        }
      }
    }
}
#undef CTYPE
#undef FILL_FLOAT
#undef ROWT
#undef T
