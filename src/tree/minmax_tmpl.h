/* min/max of every node, bottom-up, for one sample type (tree.c's tree_minmax), included by
 * tree.c once per type. Placeholders (#defined by the includer; #undef'd at the end): T, the sample
 * type; NAME(f), f suffixed with the type. leaf_done: the size-2 level is filled already (by
 * minmax_fast_T). */

static void NAME(minmax)(hoct_tree *t, const hoct_volume *vol, int leaf_done) {
  const T *d = (const T *)vol->data;
  int64_t nx = vol->dims[0], nxy = nx * vol->dims[1];
  int L = t->L;
  tree_level *lv = &t->lv[L - 1];
  T *mn = (T *)lv->min, *mx = (T *)lv->max;
  for (int64_t k = 0; k < lv->n[2] && !leaf_done; k++)
    for (int64_t j = 0; j < lv->n[1]; j++)
      for (int64_t i = 0; i < lv->n[0]; i++) {
        tree_box b;
        tree_node_box(t, L - 1, i, j, k, &b);
        const T *p0 = d + b.x0 + nx * b.y0 + nxy * b.z0;
        T lo = p0[0], hi = lo;
        if (b.x1 - b.x0 == 2 && b.y1 - b.y0 == 2 && b.z1 - b.z0 == 2) {
          for (int z = 0; z < 3; z++)
            for (int y = 0; y < 3; y++) {
              const T *r = p0 + nx * y + nxy * z;
              T a = r[0], bb = r[1], cc = r[2];
              T m0 = a < bb ? a : bb, m1 = a < bb ? bb : a;
              m0 = m0 < cc ? m0 : cc;
              m1 = m1 > cc ? m1 : cc;
              lo = lo < m0 ? lo : m0;
              hi = hi > m1 ? hi : m1;
            }
          int64_t idx = tree_node_index(lv, i, j, k);
          mn[idx] = lo;
          mx[idx] = hi;
          continue;
        }
        for (int64_t z = b.z0; z <= b.z1; z++)
          for (int64_t y = b.y0; y <= b.y1; y++)
            for (int64_t x = b.x0; x <= b.x1; x++) {
              T v = d[x + nx * y + nxy * z];
              if (v < lo) lo = v;
              if (v > hi) hi = v;
            }
        int64_t idx = tree_node_index(lv, i, j, k);
        mn[idx] = lo;
        mx[idx] = hi;
      }
  for (int l = L - 2; l >= 0; l--) {
    tree_level *p = &t->lv[l], *c = &t->lv[l + 1];
    const T *cmn = (const T *)c->min, *cmx = (const T *)c->max;
    T *pmn = (T *)p->min, *pmx = (T *)p->max;
    for (int64_t k = 0; k < p->n[2]; k++)
      for (int64_t j = 0; j < p->n[1]; j++)
        for (int64_t i = 0; i < p->n[0]; i++) {
          int first = 1;
          T lo = 0, hi = 0;
          for (int64_t ck = 2 * k; ck <= 2 * k + 1 && ck < c->n[2]; ck++)
            for (int64_t cj = 2 * j; cj <= 2 * j + 1 && cj < c->n[1]; cj++)
              for (int64_t ci = 2 * i; ci <= 2 * i + 1 && ci < c->n[0]; ci++) {
                int64_t ix = tree_node_index(c, ci, cj, ck);
                if (first || cmn[ix] < lo) lo = cmn[ix];
                if (first || cmx[ix] > hi) hi = cmx[ix];
                first = 0;
              }
          int64_t idx = tree_node_index(p, i, j, k);
          pmn[idx] = lo;
          pmx[idx] = hi;
        }
  }
}
#undef T
