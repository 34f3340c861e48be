/* parent err[q] = max over the children's err[q - 1] for one error type (tree.c), included by
 * tree.c once per type. Placeholders: T, the error type; NAME(f), f suffixed with the type. */

static void NAME(err_max)(tree_level *p, const tree_level *c, int q) {
  const T *ce = (const T *)c->err[q - 1];
  T *pe = (T *)p->err[q];
  const int64_t cn0 = c->n[0], cn01 = c->n[0] * c->n[1];
  int64_t idx = 0;
  for (int64_t k = 0; k < p->n[2]; k++) {
    const int64_t nk = 2 * k + 1 < c->n[2] ? 2 : 1;
    for (int64_t j = 0; j < p->n[1]; j++) {
      const int64_t nj = 2 * j + 1 < c->n[1] ? 2 : 1;
      const T *rowc = ce + 2 * j * cn0 + 2 * k * cn01;
      for (int64_t i = 0; i < p->n[0]; i++, idx++) {
        const int64_t ni = 2 * i + 1 < cn0 ? 2 : 1;
        T e = 0;
        for (int64_t dk = 0; dk < nk; dk++)
          for (int64_t dj = 0; dj < nj; dj++)
            for (int64_t di = 0; di < ni; di++) {
              T v = rowc[2 * i + di + dj * cn0 + dk * cn01];
              if (v > e) e = v;
            }
        pe[idx] = e;
      }
    }
  }
}
#undef T
