/* Shared pieces of the cut stage: the selection context (tree geometry, resolved focus,
 * settings) and the per-node quantities Imp, E, brick size. The focus itself (resolution,
 * Imp) is the focus stage's (focus/focus_internal.h). */
#ifndef HOCT_CUT_INTERNAL_H
#define HOCT_CUT_INTERNAL_H

#include "hoct/cut.h"
#include "focus/focus_internal.h"

typedef struct cut_ctx {
  const hoct_tree *t;
  int L;
  int64_t dims[3];
  int64_t ln[64][3];      /* nodes per axis per level */
  size_t ts;              /* bytes per sample */
  double u, uf, uc;
  int N, b;
  int Lc;                 /* deepest level a cut node may have: depth - log2(min_cells) */
  focus_ctx foc;          /* the resolved focus */
} cut_ctx;

/* Fills ctx from the tree and opts (validated); cut receives the resolved settings. */
hoct_status cut_ctx_init(cut_ctx *c, const hoct_tree *t, const hoct_cut_opts *o,
                              hoct_cut *cut, hoct_error *err);
/* The same context rebuilt from a cut's resolved settings. */
void cut_ctx_from_cut(cut_ctx *c, const hoct_tree *t, const hoct_cut *cut);

/* Imp(n, f) of a node under the context's focus. */
static inline double cut_ctx_imp(const cut_ctx *c, int level, int64_t i, int64_t j,
                                 int64_t k) {
  return focus_imp(&c->foc, level, i, j, k);
}

static inline void cut_node_box(const cut_ctx *c, int level, int64_t i, int64_t j,
                                     int64_t k, int64_t box[6]) {
  int64_t s = (int64_t)1 << (c->L - level), q[3] = {i, j, k};
  for (int a = 0; a < 3; a++) {
    box[a] = q[a] * s;
    box[a + 3] = box[a] + s < c->dims[a] - 1 ? box[a] + s : c->dims[a] - 1;
  }
}

/* Lattice points along one axis of a node box side [x0, x1] at stride sp. */
static inline int64_t cut_lattice(int64_t x0, int64_t x1, int64_t sp) {
  return (x1 - x0 + sp - 1) / sp + 1;
}

/* Writes count files into the folder dir, atomically (hoct_folder_begin / commit): one(ctx,
 * tmp, q) writes file q into the temporary folder tmp, on up to 8 threads; then last(ctx,
 * tmp), when not NULL, writes what lists them. On failure, the first failing file's error. */
typedef hoct_status (*cut_write_one)(const void *ctx, const char *tmp, int64_t q,
                                     hoct_error *err);
typedef hoct_status (*cut_write_last)(const void *ctx, const char *tmp, hoct_error *err);
hoct_status cut_write_folder(const char *dir, int64_t count, cut_write_one one, const void *ctx,
                             cut_write_last last, hoct_error *err);

#endif
