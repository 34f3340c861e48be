/* The size-2 rows of one 8- or 16-bit sample type (see nodal.c, "a row of full size-2 nodes
 * at once"), included by nodal.c once per type. Placeholders: T, the sample type; NAME(f), f
 * suffixed with the type. Uses nodal.c's TREE_CLONES and S2_CHUNK. */

/* E over the 9 rows at x (scalar; for the ends of a row) */
static inline int32_t NAME(s2_err_at)(const T *const r[3][3], int64_t x) {
  int32_t c[2][2], s[2][2], e = 0, m;
  int odd = (int)(x & 1);
  for (int z = 0; z < 2; z++)
    for (int y = 0; y < 2; y++) {
      const T *row = r[2 * z][2 * y];
      c[z][y] = row[x];
      s[z][y] = odd ? (int32_t)row[x - 1] + row[x + 1] : 0;
      if (odd) {
        m = c[z][y] - ((s[z][y] + 1) >> 1);
        m = m < 0 ? -m : m;
        e = m > e ? m : e;
      }
    }
  /* rows (y, z) = (1, 0), (1, 2), (0, 1), (2, 1), (1, 1) */
  int32_t p[5];
  if (!odd) {
    p[0] = (c[0][0] + c[0][1] + 1) >> 1;
    p[1] = (c[1][0] + c[1][1] + 1) >> 1;
    p[2] = (c[0][0] + c[1][0] + 1) >> 1;
    p[3] = (c[0][1] + c[1][1] + 1) >> 1;
    p[4] = (c[0][0] + c[0][1] + c[1][0] + c[1][1] + 2) >> 2;
  } else {
    p[0] = (s[0][0] + s[0][1] + 2) >> 2;
    p[1] = (s[1][0] + s[1][1] + 2) >> 2;
    p[2] = (s[0][0] + s[1][0] + 2) >> 2;
    p[3] = (s[0][1] + s[1][1] + 2) >> 2;
    p[4] = (s[0][0] + s[0][1] + s[1][0] + s[1][1] + 4) >> 3;
  }
  const T *mid[5] = {r[0][1], r[2][1], r[1][0], r[1][2], r[1][1]};
  for (int q = 0; q < 5; q++) {
    m = (int32_t)mid[q][x] - p[q];
    m = m < 0 ? -m : m;
    e = m > e ? m : e;
  }
  return e;
}

/* e0 of the count full size-2 nodes (i0 .. i0 + count - 1, j, k) into out */
TREE_CLONES static void NAME(e0_s2row)(const hoct_volume *vol, int64_t i0, int64_t count,
                                       int64_t j, int64_t k, uint32_t *out) {
  typedef int32_t vi __attribute__((vector_size(32)));
  typedef T vt __attribute__((vector_size(sizeof(T) * 8)));
  const T *d = (const T *)vol->data;
  const int64_t nx = vol->dims[0], nxy = nx * vol->dims[1];
  const T *r[3][3]; /* r[z][y] */
  for (int z = 0; z < 3; z++)
    for (int y = 0; y < 3; y++) r[z][y] = d + nx * (2 * j + y) + nxy * (2 * k + z);
  const vi odd = {0, -1, 0, -1, 0, -1, 0, -1};
  int32_t E[S2_CHUNK + 9]; /* + lanes past xe that the last vector computes */
  for (int64_t n0 = 0; n0 < count; n0 += S2_CHUNK / 2) {
    const int64_t nn = count - n0 < S2_CHUNK / 2 ? count - n0 : S2_CHUNK / 2;
    const int64_t xa = 2 * (i0 + n0), xe = xa + 2 * nn; /* E at xa .. xe */
    int64_t x = xa;
    if (x == 0) {
      E[0] = NAME(s2_err_at)(r, 0);
      x = 1;
    }
    if (x & 1) {
      E[x - xa] = NAME(s2_err_at)(r, x);
      x++;
    }
    /* lanes x .. x + 7 read x - 1 .. x + 8, inside the row; lanes past xe are
     * computed and not used */
    for (; x <= xe && x + 8 <= nx - 1; x += 8) {
      vi cc[2][2], ss[2][2], e = {0}, m, mk;
      for (int z = 0; z < 2; z++)
        for (int y = 0; y < 2; y++) {
          const T *row = r[2 * z][2 * y] + x;
          vt a, b, c;
          memcpy(&a, row - 1, sizeof a);
          memcpy(&c, row, sizeof c);
          memcpy(&b, row + 1, sizeof b);
          cc[z][y] = __builtin_convertvector(c, vi);
          ss[z][y] = __builtin_convertvector(a, vi) + __builtin_convertvector(b, vi);
          m = cc[z][y] - ((ss[z][y] + 1) >> 1);
          mk = m >> 31;
          m = ((m ^ mk) - mk) & odd;
          mk = m > e;
          e = (e & ~mk) | (m & mk);
        }
      vi pe[5], po[5];
      pe[0] = (cc[0][0] + cc[0][1] + 1) >> 1;
      pe[1] = (cc[1][0] + cc[1][1] + 1) >> 1;
      pe[2] = (cc[0][0] + cc[1][0] + 1) >> 1;
      pe[3] = (cc[0][1] + cc[1][1] + 1) >> 1;
      pe[4] = (cc[0][0] + cc[0][1] + cc[1][0] + cc[1][1] + 2) >> 2;
      po[0] = (ss[0][0] + ss[0][1] + 2) >> 2;
      po[1] = (ss[1][0] + ss[1][1] + 2) >> 2;
      po[2] = (ss[0][0] + ss[1][0] + 2) >> 2;
      po[3] = (ss[0][1] + ss[1][1] + 2) >> 2;
      po[4] = (ss[0][0] + ss[0][1] + ss[1][0] + ss[1][1] + 4) >> 3;
      const T *mid[5] = {r[0][1], r[2][1], r[1][0], r[1][2], r[1][1]};
      for (int q = 0; q < 5; q++) {
        vt a;
        memcpy(&a, mid[q] + x, sizeof a);
        m = __builtin_convertvector(a, vi) - ((po[q] & odd) | (pe[q] & ~odd));
        mk = m >> 31;
        m = (m ^ mk) - mk;
        mk = m > e;
        e = (e & ~mk) | (m & mk);
      }
      memcpy(E + (x - xa), &e, sizeof e);
    }
    for (; x <= xe; x++) E[x - xa] = NAME(s2_err_at)(r, x);
    for (int64_t i = 0; i < nn; i++) {
      int32_t a = E[2 * i], b = E[2 * i + 1], c = E[2 * i + 2];
      a = a > b ? a : b;
      out[n0 + i] = (uint32_t)(a > c ? a : c);
    }
  }
}
