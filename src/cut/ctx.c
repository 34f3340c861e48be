/* The cut's selection context: the tree's geometry, the validated settings and the resolved
 * focus (focus/), shared by the selection, the bricks and the multiresolution surface. */
#include <math.h>
#include <string.h>
#include "cut/cut_internal.h"

void hoct_cut_opts_init(hoct_cut_opts *o) {
  memset(o, 0, sizeof *o);
  o->u_focus = -1;
  o->u_context = -1;
  o->border = -1;
}

static void fill_ctx(cut_ctx *c, const hoct_tree *t, int depth, double u) {
  memset(c, 0, sizeof *c);
  const hoct_volume *v = hoct_tree_volume(t);
  c->t = t;
  c->L = depth;
  memcpy(c->dims, v->dims, sizeof c->dims);
  for (int l = 0; l <= c->L && l < 64; l++) hoct_tree_level_dims(t, l, c->ln[l]);
  c->ts = hoct_type_size(v->type);
  c->u = u;
}

hoct_status cut_ctx_init(cut_ctx *c, const hoct_tree *t, const hoct_cut_opts *o,
                              hoct_cut *cut, hoct_error *err) {
  hoct_tree_info own;
  const hoct_tree_info *ip = o->info;
  if (!ip) {
    hoct_tree_get_info(t, &own);
    ip = &own;
  }
  const hoct_tree_info in = *ip;
  fill_ctx(c, t, in.depth, in.u);
  double uf = o->u_focus < 0 ? in.u : o->u_focus;
  if (!isfinite(uf))
    return hoct_fail(err, HOCT_ERR_ARG, "u_focus %g: want a finite number", o->u_focus);
  if (uf < in.u)
    return hoct_fail(err, HOCT_ERR_ARG,
                     "u_focus %g is below the u the tree was built with (%g): the decoded "
                     "samples are only known within %g", uf, in.u, in.u);
  double uc = o->u_context < 0 ? uf + (in.value_max - in.value_min) / 16 : o->u_context;
  if (!isfinite(uc))
    return hoct_fail(err, HOCT_ERR_ARG, "u_context %g: want a finite number", o->u_context);
  if (uc < uf)
    return hoct_fail(err, HOCT_ERR_ARG, "u_context %g is below u_focus %g", uc, uf);
  int b = o->border < 0 ? 1 : o->border;
  if (b > 64) return hoct_fail(err, HOCT_ERR_ARG, "border %d: at most 64 texels", b);
  int N = o->brick == 0 ? 256 : o->brick;
  if (N < 2 + 2 * b)
    return hoct_fail(err, HOCT_ERR_ARG,
                     "brick capacity %d texels per side is too small: one cell (2 texels) "
                     "plus %d border texels per side needs %d", N, b, 2 + 2 * b);
  if (N > 65536) return hoct_fail(err, HOCT_ERR_ARG, "brick capacity %d: at most 65536", N);
  int mc = o->min_cells;
  if (mc < 0 || (mc & (mc - 1)))
    return hoct_fail(err, HOCT_ERR_ARG, "min_cells %d: want a power of two >= 1", mc);
  if (mc == 0) {
    mc = 8;
    while (mc > 1 && mc + 1 + 2 * b > N) mc /= 2;
  } else if (mc + 1 + 2 * b > N) {
    return hoct_fail(err, HOCT_ERR_ARG,
                     "min_cells %d needs a brick capacity of at least %d (%d + 1 texels plus "
                     "%d border texels per side); the capacity is %d", mc, mc + 1 + 2 * b, mc,
                     b, N);
  }
  int lm = 0;
  while ((1 << lm) < mc) lm++;
  c->Lc = in.depth - lm < 0 ? 0 : in.depth - lm;
  if (o->budget < 0)
    return hoct_fail(err, HOCT_ERR_ARG, "budget %lld bytes: must be >= 0", (long long)o->budget);
  if (o->method != HOCT_CUT_SWEEP && o->method != HOCT_CUT_EXACT)
    return hoct_fail(err, HOCT_ERR_ARG, "unknown cut method %d", (int)o->method);
  c->uf = uf;
  c->uc = uc;
  c->N = N;
  c->b = b;
  char note[256] = "";
  hoct_status st = focus_resolve(&c->foc, t, &in, &o->focus, note, err);
  if (st) return st;
  if (cut) {
    cut->u_build = in.u;
    cut->u_focus = uf;
    cut->u_context = uc;
    cut->brick = N;
    cut->border = b;
    cut->depth = c->L;
    cut->min_cells = mc;
    cut->budget = o->budget;
    cut->method = o->method;
    cut->have_focus = c->foc.have_focus;
    cut->focus = focus_to_index(&c->foc, &o->focus);
    memcpy(cut->note, note, sizeof note);
  }
  return HOCT_OK;
}

void cut_ctx_from_cut(cut_ctx *c, const hoct_tree *t, const hoct_cut *cut) {
  fill_ctx(c, t, cut->depth, cut->u_build);
  c->uf = cut->u_focus;
  c->uc = cut->u_context;
  c->N = cut->brick;
  c->b = cut->border;
  int lm = 0;
  while ((1 << lm) < cut->min_cells) lm++;
  c->Lc = c->L - lm < 0 ? 0 : c->L - lm;
  focus_from_index(&c->foc, t, cut->depth, &cut->focus, cut->have_focus);
}
