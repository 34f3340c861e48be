/* The focus stage's door for the stages after it (surface, cut): a focus resolved against a
 * tree and the importance Imp(n, f) of its nodes (see include/hoct/focus.h). */
#ifndef HOCT_FOCUS_INTERNAL_H
#define HOCT_FOCUS_INTERNAL_H

#include "hoct/focus.h"
#include "hoct/tree.h"

/* A focus in the tree's index space: the box converted from world coordinates and clamped to
 * the volume, the falloff and floor defaults filled in. */
typedef struct focus_ctx {
  const hoct_tree *t;
  int L;                  /* the tree's depth */
  int64_t dims[3];        /* the volume's samples per axis */
  int have_focus, has_box, has_range;
  double fb[6];           /* focus box, index units, clamped */
  double lo, hi, falloff, floor;
} focus_ctx;

/* Resolves f for tree t (in: its hoct_tree_get_info). Fails (HOCT_ERR_ARG) on a floor outside
 * (0, 1], a box that is not finite, inverted or wholly outside the volume, a singular
 * direction matrix (world box), a non-finite falloff and an empty range. A box partly outside
 * is clamped and note (256 bytes) says so; else note gets "". */
hoct_status focus_resolve(focus_ctx *r, const hoct_tree *t, const hoct_tree_info *in,
                          const hoct_focus *f, char note[256], hoct_error *err);

/* The same context rebuilt from a focus that focus_resolve produced (focus_to_index), at the
 * given depth; have_focus as it was resolved. */
void focus_from_index(focus_ctx *r, const hoct_tree *t, int depth, const hoct_focus *f,
                      int have_focus);

/* The resolved focus as a hoct_focus in index units: f with world = 0, the clamped box (when
 * there is one), the falloff and the floor that r uses. */
hoct_focus focus_to_index(const focus_ctx *r, const hoct_focus *f);

/* Imp(n, f) of node (i, j, k) at level; 1 without a focus. */
double focus_imp(const focus_ctx *r, int level, int64_t i, int64_t j, int64_t k);

#endif
