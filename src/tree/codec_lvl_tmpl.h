/* The top-down corner coder of one integer sample type, both directions in one body so that
 * the encoder and the decoder cannot drift apart (codec.c). Included by codec_tmpl.h once per
 * direction (and, encoding, per quantization mode). Placeholders: T, the sample type; DEC, 1
 * to decode; MODE, as in ienc_put (encoding only); LNAME, the function's name.
 *
 * Order: the root's 8 corners, then level by level every active non-terminal node in raster
 * order codes the points of its 3 x 3 x 3 child lattice that are not coded yet: first the 12
 * edge midpoints, then the 6 face centres, then the centre (each class in raster order).
 * Prediction: an edge midpoint is the linear interpolation of its two ends, or, where the
 * level's cubic flag is set and the points 3 half-steps out on both sides are coded, the
 * cubic (-a + 9 b + 9 c - d) / 16; a face centre averages the linear interpolations along
 * its two in-face axes between the (already coded) edge midpoints; the centre those along all
 * three axes between the face centres. Where the level's face flag is set, a face centre
 * takes off the curvature its 4 corners show: (e1 + e2 + e3 + e4) / 2 - (c1 + c2 + c3 + c4)
 * / 4, exact for quadratics along the axes. The context: the level class, the point class
 * and the local activity (the differences the prediction spans, in steps). */

static int64_t LNAME(hoct_tree *t, const T *orig, const iquant *quant, cx_run *run) {
  const iquant qz = *quant;
  T *dec = (T *)run->dec;
  uint8_t *w = t->written;
  const int64_t nx = t->geom.dims[0], ny = t->geom.dims[1], nz = t->geom.dims[2];
  const int64_t nxy = nx * ny;
  const int64_t dims[3] = {nx, ny, nz}, st[3] = {1, nx, nxy};
  const int sb = cx_bitlen((uint64_t)qz.step) - 1;
  int64_t count = 0;
#if DEC
  cx_dec d = run->d;
  cx_bitr br = run->br;
  const cx_tab *tb = run->tab;
  const uint8_t *lut = run->lut;
  int failed = 0;
  const int64_t qmax = ((int64_t)1 << 34) / qz.step + 1; /* |q| of any valid residual */
  (void)orig;
#else
  cx_bitw bw = run->bw;
  uint8_t *toks = run->toks, *ctxs = run->ctxs;
  uint64_t *hist = run->hist;
  (void)orig;
#endif

  /* code the point at index IX, predicted by PRED (int64), in context CTX */
#if DEC
#define LV_CODE(IX, PRED, CTX)                                                             \
  do {                                                                                     \
    int ctx_ = (CTX);                                                                      \
    if (!tb->used[ctx_]) failed = 1;                                                       \
    int tok_ = cx_get(&d, tb, lut, ctx_);                                                  \
    uint64_t z_ = (uint64_t)tok_;                                                          \
    if (tok_ >= 16) {                                                                      \
      int n_ = ((tok_ - 16) >> 1) + 4;                                                     \
      z_ = ((uint64_t)(2 | (tok_ & 1)) << (n_ - 1)) | cx_bitr_get(&br, n_ - 1);            \
      if (n_ > 41) failed = 1;                                                             \
    }                                                                                      \
    int64_t q_ = (int64_t)(z_ >> 1) ^ -(int64_t)(z_ & 1);                                  \
    if (q_ > qmax || q_ < -qmax) failed = 1;                                             \
    if (failed) q_ = 0;                                                                    \
    int64_t rec_ = (PRED) + q_ * qz.step;                                                  \
    rec_ = rec_ < qz.tmin ? qz.tmin : rec_ > qz.tmax ? qz.tmax : rec_;                     \
    dec[IX] = (T)rec_;                                                                     \
    w[IX] = 1;                                                                             \
    count++;                                                                               \
  } while (0)
#else
#define LV_CODE(IX, PRED, CTX)                                                             \
  do {                                                                                     \
    int ctx_ = (CTX);                                                                      \
    int64_t p_ = (PRED), o_ = (int64_t)orig[IX], q_ = o_ - p_, rec_ = o_;                  \
    if (MODE != 0) {                                                                       \
      int64_t a_ = (q_ < 0 ? -q_ : q_) + qz.h;                                             \
      int64_t r_ = q_;                                                                     \
      if (MODE == 1 || (qz.fast && a_ < ((int64_t)1 << 24)))                               \
        q_ = (int64_t)(((uint64_t)a_ * qz.mul) >> qz.ksh);                                 \
      else                                                                                 \
        q_ = a_ / qz.step;                                                                 \
      if (r_ < 0) q_ = -q_;                                                                \
      rec_ = p_ + q_ * qz.step;                                                            \
      rec_ = rec_ < qz.tmin ? qz.tmin : rec_ > qz.tmax ? qz.tmax : rec_;                   \
    }                                                                                      \
    dec[IX] = (T)rec_;                                                                     \
    w[IX] = 1;                                                                             \
    uint64_t z_ = ((uint64_t)q_ << 1) ^ (uint64_t)(q_ >> 63);                              \
    int nb_;                                                                               \
    uint64_t bits_;                                                                        \
    int tok_ = cx_token(z_, &nb_, &bits_);                                                 \
    if (nb_) cx_bitw_put(&bw, bits_, nb_);                                                 \
    toks[count] = (uint8_t)tok_;                                                           \
    ctxs[count] = (uint8_t)ctx_;                                                           \
    hist[ctx_ * CX_NSYM + tok_]++;                                                         \
    count++;                                                                               \
  } while (0)
#endif

  tree_box r;
  tree_node_box(t, 0, 0, 0, 0, &r);
  for (int q = 0; q < 8; q++) {
    int64_t ix = (q & 1 ? r.x1 : r.x0) + nx * (q & 2 ? r.y1 : r.y0) + nxy * (q & 4 ? r.z1 : r.z0);
    if (w[ix]) continue;
    LV_CODE(ix, 0, cx_ctx(2, 0, (uint64_t)1 << 20));
  }
  for (int l = 0; l < t->L; l++) {
    const tree_level *lv = &t->lv[l];
    const int64_t s = lv->size, half = s / 2;
    const int lc = s == 2 ? 0 : s == 4 ? 1 : 2;
#if DEC
    const int cubic = (int)((run->cubic >> l) & 1), facex = (int)((run->facex >> l) & 1);
#else
    const int pick = NAME(prefer)(t, orig, dec, l), cubic = pick & 1, facex = pick >> 1 & 1;
    if (cubic) run->cubic |= (uint64_t)1 << l;
    if (facex) run->facex |= (uint64_t)1 << l;
#endif
    int64_t idx = 0;
    for (int64_t k = 0; k < lv->n[2]; k++)
      for (int64_t j = 0; j < lv->n[1]; j++)
        for (int64_t i = 0; i < lv->n[0]; i++, idx++) {
          if (!tree_bit(lv->active, idx) || tree_bit(lv->terminal, idx)) continue;
          const int64_t lo[3] = {i * s, j * s, k * s};
          int64_t ext[3]; /* cells of the box per axis */
          int full = 1;
          for (int a = 0; a < 3; a++) {
            ext[a] = lo[a] + s < dims[a] - 1 ? s : dims[a] - 1 - lo[a];
            if (ext[a] != s) full = 0;
          }
          const int64_t base = lo[0] + nx * lo[1] + nxy * lo[2];
          for (int p = 0; p < 19; p++) {
            const signed char *pt = lv_pts[p];
            /* the lattice offsets along each axis: 0, half, ext (no midpoint where half >=
             * ext, a clipped node) */
            int64_t ix = base, nodd = 0, skip = 0;
            for (int a = 0; a < 3; a++) {
              if (pt[a] == 1) {
                if (half >= ext[a]) skip = 1;
                ix += half * st[a];
                nodd++;
              } else if (pt[a] == 2)
                ix += ext[a] * st[a];
            }
            if (skip || w[ix]) continue;
            int64_t sum = 0;
            uint64_t act = 0;
            if (full) {
              const int64_t hs[3] = {half, half * nx, half * nxy};
              for (int a = 0; a < 3; a++) {
                if (pt[a] != 1) continue;
                int64_t va = dec[ix - hs[a]], vb = dec[ix + hs[a]];
                sum += va + vb;
                act += (uint64_t)(va > vb ? va - vb : vb - va);
              }
              int64_t pred;
              if (nodd == 1) {
                pred = (sum + 1) >> 1;
                if (cubic) {
                  int a = pt[0] == 1 ? 0 : pt[1] == 1 ? 1 : 2;
                  int64_t m = lo[a] + half;
                  int64_t h3 = 3 * hs[a];
                  if (m - 3 * half >= 0 && m + 3 * half <= dims[a] - 1 && w[ix - h3] &&
                      w[ix + h3])
                    pred = (9 * sum - (int64_t)dec[ix - h3] - (int64_t)dec[ix + h3] + 8) >> 4;
                }
              } else if (nodd == 2) {
                pred = (sum + 2) >> 2;
                if (facex) { /* less the curvature the face's corners show */
                  const int a = pt[0] == 1 ? 0 : 1, b = pt[2] == 1 ? 2 : 1;
                  const int64_t ha = hs[a], hb = hs[b];
                  int64_t cs = (int64_t)dec[ix - ha - hb] + dec[ix - ha + hb] +
                               dec[ix + ha - hb] + dec[ix + ha + hb];
                  pred = (2 * sum - cs + 2) >> 2;
                }
              }
              else
                pred = fdiv64(sum + 3, 6);
              LV_CODE(ix, pred, cx_ctx(lc, (int)nodd - 1, act >> sb));
            } else {
              /* a clipped node: the interpolation with the box's own weights */
              util_i128 num = 0, den = 0;
              for (int a = 0; a < 3; a++) {
                if (pt[a] != 1) continue;
                int64_t va = dec[ix - half * st[a]], vb = dec[ix + (ext[a] - half) * st[a]];
                /* va at distance half, vb at distance ext - half */
                num += (util_i128)va * (ext[a] - half) + (util_i128)vb * half;
                den += ext[a];
                act += (uint64_t)(va > vb ? va - vb : vb - va);
              }
              /* den = sum of the axes' extents: the average of the axes' interpolations
               * weighted by extent (an integer rounding of it) */
              int64_t pred = (int64_t)fdiv128(2 * num + den, 2 * den);
              LV_CODE(ix, pred, cx_ctx(lc, (int)nodd - 1, act >> sb));
            }
          }
#if DEC
          if (failed || d.failed || br.failed) goto out;
#endif
        }
  }
#if DEC
out:
  run->d = d;
  run->br = br;
  if (failed) run->d.failed = 1;
#else
  run->bw = bw;
#endif
#undef LV_CODE
  return count;
}
#undef LNAME
#undef MODE
#undef DEC
