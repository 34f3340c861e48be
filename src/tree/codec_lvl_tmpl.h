/* One level of the top-down corner coder of one sample type, both directions in one body so
 * that the encoder and the decoder cannot drift apart (codec.c). Included by codec_tmpl.h once
 * per direction (and, encoding integers, per quantization mode). Placeholders: T, the sample
 * type; FLT, 1 for float32; DEC, 1 to decode; MODE, as in ienc_put (encoding integers only);
 * LNAME, the function's name.
 *
 * A call codes level l (l < 0: the root's 8 corners) over the node ranges of a region, each
 * in raster order: every active non-terminal node codes the points of its 3 x 3 x 3 child
 * lattice that the region owns and that are not coded yet: first the 12 edge midpoints, then
 * the 6 face centres, then the centre (each class in raster order). A region is the whole
 * volume (the levels above the chunks) or one class of the points of one chunk (codec.c,
 * chunk_region); every sample a prediction reads lies in the region's closed box, so that a
 * chunk decodes from its own stream and those of its faces and edges alone.
 *
 * Integer prediction: an edge midpoint is the linear interpolation of its two ends, or, where
 * the level's cubic flag is set and the points 3 half-steps out on both sides are coded and
 * inside the box, the cubic (-a + 9 b + 9 c - d) / 16; a face centre averages the linear
 * interpolations along its two in-face axes between the (already coded) edge midpoints; the
 * centre those along all three axes between the face centres. Where the level's face flag is
 * set, a face centre takes off the curvature its 4 corners show: (e1 + e2 + e3 + e4) / 2 -
 * (c1 + c2 + c3 + c4) / 4, exact for quadratics along the axes. The context: the level class,
 * the point class and the local activity (the differences the prediction spans, in steps).
 * float32: the multilinear interpolation of the node's corners on the point's edge, face or
 * box, coded as the difference of order-preserving bit patterns (exact), in a context of the
 * last two residuals' sizes. */

static int64_t LNAME(hoct_tree *t, const T *orig, const iquant *quant, cx_run *run, int l,
                     const cx_region *rg) {
  T *dec = (T *)run->dec;
  uint8_t *w = t->written;
  const int64_t nx = t->geom.dims[0], ny = t->geom.dims[1];
  const int64_t nxy = nx * ny;
  const int64_t dims[3] = {nx, ny, t->geom.dims[2]}, st[3] = {1, nx, nxy};
  int64_t count = 0;
  uint32_t pm[3][3] = {{0}}; /* pm[a][v]: the points of lv_pts at lattice offset v along a */
  for (int p = 0; p < 19; p++)
    for (int a = 0; a < 3; a++) pm[a][lv_pts[p][a]] |= 1u << p;
#if !FLT
  const iquant qz = *quant;
  const int sb = cx_bitlen((uint64_t)qz.step) - 1;
#else
  (void)quant;
  uint64_t q1 = 0, q2 = 0; /* the last two residual magnitudes, from the start of the call */
#endif
#if DEC
  cx_dec d = run->d;
  cx_bitr br = run->br;
  const cx_tab *tb = run->tab;
  const uint8_t *lut = run->lut;
  int failed = 0;
#if !FLT
  const int64_t qmax = ((int64_t)1 << 34) / qz.step + 1; /* |q| of any valid residual */
#endif
  (void)orig;
#else
  cx_bitw bw = run->bw;
  uint8_t *toks = run->toks + run->n, *ctxs = run->ctxs + run->n;
#endif

  /* the token of a point in context CTX: decoded into Z_, or coded from Z_ */
#if DEC
#define LV_TOKEN(CTX, MAXN)                                                                \
  int ctx_ = (CTX);                                                                        \
  if (!tb->used[ctx_]) failed = 1;                                                         \
  int tok_ = cx_get(&d, tb, lut, ctx_);                                                    \
  uint64_t z_ = (uint64_t)tok_;                                                            \
  if (tok_ >= 16) {                                                                        \
    int n_ = ((tok_ - 16) >> 1) + 4;                                                       \
    if (n_ > (MAXN)) failed = 1;                                                           \
    else z_ = ((uint64_t)(2 | (tok_ & 1)) << (n_ - 1)) | cx_bitr_get(&br, n_ - 1);         \
  }                                                                                        \
  int64_t q_ = (int64_t)(z_ >> 1) ^ -(int64_t)(z_ & 1)
#else
#define LV_TOKEN(CTX, MAXN)                                                                \
  int ctx_ = (CTX);                                                                        \
  uint64_t z_ = ((uint64_t)q_ << 1) ^ (uint64_t)(q_ >> 63);                                \
  int nb_;                                                                                 \
  uint64_t bits_;                                                                          \
  int tok_ = cx_token(z_, &nb_, &bits_);                                                   \
  if (nb_) cx_bitw_put(&bw, bits_, nb_);                                                   \
  toks[count] = (uint8_t)tok_;                                                             \
  ctxs[count] = (uint8_t)ctx_
#endif

#if FLT
  /* the point at index IX, predicted by the float PRED, point class PC */
#if DEC
#define LV_CODE(IX, PRED, PC)                                                              \
  do {                                                                                     \
    int64_t po_ = (int64_t)f_ord((float)(PRED));                                           \
    LV_TOKEN(cx_ctx(lc, (PC), (uint64_t)cx_bitlen(q1 + q2) / 3), 33);                      \
    if (po_ + q_ < 0 || po_ + q_ > 0xffffffffLL) failed = 1;                               \
    float v_ = failed ? 0.0f : f_unord((uint32_t)(po_ + q_));                              \
    /* a build never stores NaN or Inf: a file that decodes to one is damaged */           \
    if (!isfinite(v_)) failed = 1, v_ = 0.0f;                                              \
    dec[IX] = v_;                                                                          \
    w[IX] = 1;                                                                             \
    q2 = q1;                                                                               \
    q1 = z_ >> 1;                                                                          \
    count++;                                                                               \
  } while (0)
#else
#define LV_CODE(IX, PRED, PC)                                                              \
  do {                                                                                     \
    int64_t q_ = (int64_t)f_ord(orig[IX]) - (int64_t)f_ord((float)(PRED));                 \
    LV_TOKEN(cx_ctx(lc, (PC), (uint64_t)cx_bitlen(q1 + q2) / 3), 33);                      \
    dec[IX] = orig[IX];                                                                    \
    w[IX] = 1;                                                                             \
    q2 = q1;                                                                               \
    q1 = z_ >> 1;                                                                          \
    count++;                                                                               \
  } while (0)
#endif
#else
  /* the point at index IX, predicted by PRED (int64), in context CTX */
#if DEC
#define LV_CODE(IX, PRED, CTX)                                                             \
  do {                                                                                     \
    LV_TOKEN(CTX, 41);                                                                     \
    if (q_ > qmax || q_ < -qmax) failed = 1;                                               \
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
    int64_t p_ = (PRED), o_ = (int64_t)orig[IX], q_ = o_ - p_, rec_ = o_;                  \
    if (MODE != 0) {                                                                       \
      int64_t a_ = (q_ < 0 ? -q_ : q_) + qz.h;                                             \
      int64_t r_ = q_;                                                                     \
      if (MODE == 1 || (qz.fast && a_ < ((int64_t)1 << 24)))                               \
        q_ = (int64_t)(((uint64_t)a_ * qz.mul) >> qz.ksh);                                 \
      else                                                                                 \
        q_ = a_ / qz.step;                                                                 \
      if (r_ < 0) q_ = -q_;                                                                \
      rec_ = p_ + q_ * qz.step;                                                             \
      rec_ = rec_ < qz.tmin ? qz.tmin : rec_ > qz.tmax ? qz.tmax : rec_;                   \
    }                                                                                      \
    dec[IX] = (T)rec_;                                                                     \
    w[IX] = 1;                                                                             \
    LV_TOKEN(CTX, 41);                                                                     \
    count++;                                                                               \
  } while (0)
#endif
#endif

  if (l < 0) {
    tree_box r;
    tree_node_box(t, 0, 0, 0, 0, &r);
#if FLT
    const int lc = 2;
#endif
    for (int q = 0; q < 8; q++) {
      int64_t ix = (q & 1 ? r.x1 : r.x0) + nx * (q & 2 ? r.y1 : r.y0) + nxy * (q & 4 ? r.z1 : r.z0);
      if (w[ix]) continue;
#if FLT
      LV_CODE(ix, 0.0, 0);
#else
      LV_CODE(ix, 0, cx_ctx(2, 0, (uint64_t)1 << 20));
#endif
    }
    goto out;
  }
  {
    const tree_level *lv = &t->lv[l];
    const int64_t s = lv->size, half = s / 2;
    const int lc = s == 2 ? 0 : s == 4 ? 1 : 2;
#if !FLT
    const int cubic = (int)((run->cubic >> l) & 1), facex = (int)((run->facex >> l) & 1);
#endif
    for (int r = 0; r < rg->nr; r++)
      for (int64_t k = rg->r0[r][2]; k < rg->r1[r][2]; k++)
        for (int64_t j = rg->r0[r][1]; j < rg->r1[r][1]; j++)
          for (int64_t i = rg->r0[r][0]; i < rg->r1[r][0]; i++) {
            const int64_t idx = tree_node_index(lv, i, j, k);
            if (!tree_bit(lv->active, idx) || tree_bit(lv->terminal, idx)) continue;
            const int64_t lo[3] = {i * s, j * s, k * s};
            int64_t ext[3]; /* cells of the box per axis */
            int full = 1;
            for (int a = 0; a < 3; a++) {
              ext[a] = lo[a] + s < dims[a] - 1 ? s : dims[a] - 1 - lo[a];
              if (ext[a] != s) full = 0;
            }
            const int64_t base = lo[0] + nx * lo[1] + nxy * lo[2];
#if FLT
            (void)full;
#endif
            /* the points to code, as a mask over lv_pts: none past a clipped side; in a chunk,
             * only those of the region's class that it owns (a node strictly inside the
             * chunk's box has only inside points) */
            uint32_t mask = (1u << 19) - 1;
            int64_t off[3][3];
            for (int a = 0; a < 3; a++) {
              off[a][0] = 0;
              off[a][1] = half * st[a];
              off[a][2] = ext[a] * st[a];
              if (half >= ext[a]) mask &= ~pm[a][1];
            }
            if (rg->own && !(rg->phase == 3 && lo[0] > rg->lo[0] && lo[1] > rg->lo[1] &&
                             lo[2] > rg->lo[2] && lo[0] + ext[0] < rg->hi[0] &&
                             lo[1] + ext[1] < rg->hi[1] && lo[2] + ext[2] < rg->hi[2])) {
              uint32_t bd[3] = {0, 0, 0}, in[3] = {0, 0, 0}, notown = 0;
              for (int a = 0; a < 3; a++)
                for (int v = 0; v < 3; v++) {
                  int64_t c = lo[a] + (v == 1 ? half : v == 2 ? ext[a] : 0);
                  if (c < rg->lo[a] || c > rg->hi[a]) continue;
                  if (c == rg->lo[a]) bd[a] |= pm[a][v];
                  else if (c == rg->hi[a]) {
                    bd[a] |= pm[a][v];
                    if (!rg->last[a]) notown |= pm[a][v];
                  } else
                    in[a] |= pm[a][v];
                }
              uint32_t cls = rg->phase == 3 ? in[0] & in[1] & in[2]
                             : rg->phase == 2 ? (bd[0] & in[1] & in[2]) | (in[0] & bd[1] & in[2]) |
                                                    (in[0] & in[1] & bd[2])
                                              : (bd[0] & bd[1] & in[2]) | (bd[0] & in[1] & bd[2]) |
                                                    (in[0] & bd[1] & bd[2]);
              mask &= cls & ~notown;
              if (rg->zlow) {
                uint32_t zm = 0;
                for (int v = 0; v < 3; v++)
                  if (lo[2] + (v == 1 ? half : v == 2 ? ext[2] : 0) == rg->lo[2]) zm |= pm[2][v];
                mask &= zm;
              }
            }
            for (uint32_t mk = mask; mk; mk &= mk - 1) {
              const int p = __builtin_ctz(mk);
              const signed char *pt = lv_pts[p];
              const int64_t ix = base + off[0][pt[0]] + off[1][pt[1]] + off[2][pt[2]];
              const int64_t nodd = (pt[0] == 1) + (pt[1] == 1) + (pt[2] == 1);
              if (w[ix]) continue;
#if FLT
              {
                /* the corners of the point's edge, face or box, by the weights along its
                 * odd axes */
                int odd[3], no = 0;
                for (int a = 0; a < 3; a++)
                  if (pt[a] == 1) odd[no++] = a;
                double pred = 0;
                for (int q = 0; q < (1 << no); q++) {
                  double wt = 1;
                  int64_t cx = ix;
                  for (int e = 0; e < no; e++) {
                    int a = odd[e];
                    if (q >> e & 1) {
                      wt *= (double)half / (double)ext[a];
                      cx += (ext[a] - half) * st[a];
                    } else {
                      wt *= (double)(ext[a] - half) / (double)ext[a];
                      cx -= half * st[a];
                    }
                  }
                  pred += wt * (double)dec[cx];
                }
                LV_CODE(ix, pred, (int)nodd - 1);
              }
#else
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
                    if (m - 3 * half >= rg->lo[a] && m + 3 * half <= rg->hi[a] && w[ix - h3] == 1 &&
                        w[ix + h3] == 1)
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
                } else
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
#endif
            }
#if DEC
            if (failed || d.failed || br.failed) goto out;
#endif
          }
  }
out:
#if DEC
  run->d = d;
  run->br = br;
  if (failed) run->d.failed = 1;
#else
  run->bw = bw;
  run->n += count;
#endif
#undef LV_CODE
#undef LV_TOKEN
  return count;
}
#undef LNAME
#undef MODE
#undef DEC
