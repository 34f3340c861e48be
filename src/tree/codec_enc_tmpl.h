/* The top-down corner coder of one integer sample type in one quantization mode (codec.c,
 * enc_levels_T), included by codec_tmpl.h once per mode. Placeholders: T, the sample type;
 * ACC, which holds sums of 8 corners; MODE, as in ienc_put; ENAME, the function's name. */

/* code sample index IX with prediction PRED unless it is coded already (a statement over the
 * locals below, as it was in codec.c: 19 uses in the size-2 path) */
#define ENC_AT(IX, PRED)                                                                 \
  do {                                                                                   \
    int64_t ix_ = (IX);                                                                  \
    if (!w[ix_]) {                                                                       \
      w[ix_] = 1;                                                                        \
      dec[ix_] = (T)ienc_put(&qz, MODE, bytes, &nb, esc, (int64_t)orig[ix_], (PRED));    \
    }                                                                                    \
  } while (0)

static size_t ENAME(hoct_tree *t, const T *orig, const iquant *quant, uint8_t *bytes,
                    file_wbuf *esc) {
  const iquant qz = *quant;
  size_t nb = 0;
  T *dec = (T *)t->decoded->data;
  uint8_t *w = t->written;
  const int64_t nx = t->geom.dims[0], ny = t->geom.dims[1], nz = t->geom.dims[2];
  const int64_t nxy = nx * ny;
  const int cbits = tree_type_bits(t->geom.type);
  tree_box r;
  tree_node_box(t, 0, 0, 0, 0, &r);
  for (int q = 0; q < 8; q++)
    ENC_AT((q & 1 ? r.x1 : r.x0) + nx * (q & 2 ? r.y1 : r.y0) +
               nxy * (q & 4 ? r.z1 : r.z0), 0);
  for (int l = 0; l < t->L; l++) {
    const tree_level *lv = &t->lv[l];
    const int64_t s = lv->size, half = s / 2;
    int64_t idx = 0;
    for (int64_t k = 0; k < lv->n[2]; k++)
      for (int64_t j = 0; j < lv->n[1]; j++)
        for (int64_t i = 0; i < lv->n[0]; i++, idx++) {
          if (!tree_bit(lv->active, idx) || tree_bit(lv->terminal, idx)) continue;
          tree_box b;
          b.x0 = i * s; b.x1 = b.x0 + s < nx - 1 ? b.x0 + s : nx - 1;
          b.y0 = j * s; b.y1 = b.y0 + s < ny - 1 ? b.y0 + s : ny - 1;
          b.z0 = k * s; b.z1 = b.z0 + s < nz - 1 ? b.z0 + s : nz - 1;
          const int64_t base = b.x0 + nx * b.y0 + nxy * b.z0;
          if (s == 2 && b.x1 - b.x0 == 2 && b.y1 - b.y0 == 2 && b.z1 - b.z0 == 2) {
            /* the common case: the 19 new points of a full size-2 node */
            const int64_t o1 = nx, o2 = 2 * nx;
            const int64_t p0 = base, p1 = base + nxy, p2 = base + 2 * nxy;
            ACC cc[8] = {dec[p0], dec[p0 + 2], dec[p0 + o2], dec[p0 + o2 + 2],
                         dec[p2], dec[p2 + 2], dec[p2 + o2], dec[p2 + o2 + 2]};
            ACC v[27];
            TREE_INTERP_S2(ACC, cc, v);
            ENC_AT(p0 + 1, v[1]);
            ENC_AT(p0 + o1, v[3]);
            ENC_AT(p0 + o1 + 1, v[4]);
            ENC_AT(p0 + o1 + 2, v[5]);
            ENC_AT(p0 + o2 + 1, v[7]);
            ENC_AT(p1, v[9]);
            ENC_AT(p1 + 1, v[10]);
            ENC_AT(p1 + 2, v[11]);
            ENC_AT(p1 + o1, v[12]);
            ENC_AT(p1 + o1 + 1, v[13]);
            ENC_AT(p1 + o1 + 2, v[14]);
            ENC_AT(p1 + o2, v[15]);
            ENC_AT(p1 + o2 + 1, v[16]);
            ENC_AT(p1 + o2 + 2, v[17]);
            ENC_AT(p2 + 1, v[19]);
            ENC_AT(p2 + o1, v[21]);
            ENC_AT(p2 + o1 + 1, v[22]);
            ENC_AT(p2 + o1 + 2, v[23]);
            ENC_AT(p2 + o2 + 1, v[25]);
            continue;
          }
          int64_t c[8];
          for (int q = 0; q < 8; q++)
            c[q] = dec[(q & 1 ? b.x1 : b.x0) + nx * (q & 2 ? b.y1 : b.y0) +
                       nxy * (q & 4 ? b.z1 : b.z0)];
          tree_corners_i ki;
          tree_interp_setup_i(&ki, &b, c, cbits);
          int64_t xs[3] = {b.x0, b.x0 + half, b.x1}, ys[3] = {b.y0, b.y0 + half, b.y1},
                  zs[3] = {b.z0, b.z0 + half, b.z1};
          for (int cz = 0; cz < 3; cz++) {
            if (cz == 1 && zs[1] >= b.z1) continue;
            for (int cy = 0; cy < 3; cy++) {
              if (cy == 1 && ys[1] >= b.y1) continue;
              for (int cx = 0; cx < 3; cx++) {
                if (cx == 1 && xs[1] >= b.x1) continue;
                if (cx != 1 && cy != 1 && cz != 1) continue; /* the node's corners */
                int64_t ix = xs[cx] + nx * ys[cy] + nxy * zs[cz];
                if (w[ix]) continue;
                ENC_AT(ix, predict(&ki, &b, xs[cx], ys[cy], zs[cz]));
              }
            }
          }
        }
  }
  return nb;
}
#undef ENC_AT
#undef ENAME
#undef MODE
