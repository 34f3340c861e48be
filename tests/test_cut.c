/* test_cut: focus operators, importance, cut selection (paper rule, budget: the sweep against
 * the exact reference and a naive programme), bricks (error against the original samples,
 * seams against the coarser neighbour's interpolation), export, bad inputs. */
#include <math.h>
#include <string.h>
#include <sys/stat.h>
#include "hoct/cut.h"
#include "testutil.h"
#include "tree/interp.h"

static hoct_tree *make_tree(hoct_volume *v, double u) {
  hoct_error err = {0};
  hoct_tree *t;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = u;
  REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
  return t;
}

static hoct_cut *select_ok(const hoct_tree *t, const hoct_cut_opts *o) {
  hoct_error err = {0};
  hoct_cut *c;
  REQUIRE_OK(hoct_cut_select(t, o, &c, &err), err);
  return c;
}

/* Every leaf cell has exactly one cut ancestor-or-self; nodes are inside the level grid. */
static void check_cover(const hoct_tree *t, const hoct_cut *c) {
  hoct_tree_info in;
  hoct_tree_get_info(t, &in);
  int64_t n[3] = {in.dims[0] - 1, in.dims[1] - 1, in.dims[2] - 1};
  int64_t cells = n[0] * n[1] * n[2];
  unsigned char *cnt = calloc((size_t)cells, 1);
  for (int64_t q = 0; q < c->count; q++) {
    const hoct_cut_node *e = &c->nodes[q];
    int64_t ld[3];
    hoct_tree_level_dims(t, e->level, ld);
    CHECK(e->i < ld[0] && e->j < ld[1] && e->k < ld[2]);
    int64_t s = (int64_t)1 << (in.depth - e->level);
    for (int64_t z = e->k * s; z < (e->k + 1) * s && z < n[2]; z++)
      for (int64_t y = e->j * s; y < (e->j + 1) * s && y < n[1]; y++)
        for (int64_t x = e->i * s; x < (e->i + 1) * s && x < n[0]; x++)
          cnt[x + n[0] * (y + n[1] * z)]++;
  }
  int64_t bad = 0;
  for (int64_t q = 0; q < cells; q++) bad += cnt[q] != 1;
  CHECKF(bad == 0, "%lld of %lld leaf cells not covered exactly once", (long long)bad,
         (long long)cells);
  free(cnt);
  int64_t bytes = 0;
  for (int64_t q = 0; q < c->count; q++) bytes += c->nodes[q].bytes;
  CHECK(bytes == c->bytes);
}

static double E_of(const hoct_tree *t, const hoct_cut_node *e, int p, double u) {
  double x = hoct_tree_node_error(t, e->level, e->i, e->j, e->k, p);
  return x > u ? x : u;
}

/* Paper rule: each node at its optimal p (smallest meeting e*), fitting, E <= e*; a node
 * whose optimal representation does not fit was descended (its parent did not fit). */
static void check_paper(const hoct_tree *t, const hoct_cut *c) {
  for (int64_t q = 0; q < c->count; q++) {
    const hoct_cut_node *e = &c->nodes[q];
    double imp = hoct_cut_importance(t, c, e->level, e->i, e->j, e->k);
    double tol = imp * c->u_focus + (1 - imp) * c->u_context;
    CHECK(fabs(tol - e->tolerated) <= 1e-9 * (1 + tol));
    CHECKF(e->error <= tol, "node %lld: error %g > tolerated %g", (long long)q, e->error, tol);
    CHECK(e->error == E_of(t, e, e->p, c->u_build));
    for (int p = 0; p < e->p; p++) CHECK(E_of(t, e, p, c->u_build) > tol);
    for (int a = 0; a < 3; a++) CHECK(e->texels[a] <= c->brick);
  }
  CHECK(c->over_tolerance == 0);
}

/* A naive minimum-bytes programme over the public queries, without any pruning. */
typedef struct naive {
  const hoct_tree *t;
  const hoct_cut *c;
  int L;
  int64_t dims[3];
  size_t ts;
} naive;

static int64_t naive_cost(const naive *z, int l, int64_t i, int64_t j, int64_t k, double tau) {
  int64_t s = (int64_t)1 << (z->L - l), box[6], q[3] = {i, j, k};
  for (int a = 0; a < 3; a++) {
    box[a] = q[a] * s;
    box[a + 3] = box[a] + s < z->dims[a] - 1 ? box[a] + s : z->dims[a] - 1;
  }
  double imp = hoct_cut_importance(z->t, z->c, l, i, j, k);
  int64_t own = INT64_MAX;
  for (int p = 0; p <= z->L - l && own == INT64_MAX; p++) {
    int64_t sp = (int64_t)1 << (z->L - l - p), by = (int64_t)z->ts, fits = 1;
    for (int a = 0; a < 3; a++) {
      int64_t tt = (box[a + 3] - box[a] + sp - 1) / sp + 1 + 2 * z->c->border;
      if (tt > z->c->brick) fits = 0;
      by *= tt;
    }
    double e = hoct_tree_node_error(z->t, l, i, j, k, p);
    if (e < z->c->u_build) e = z->c->u_build;
    if (fits && imp * e <= tau) own = by;
  }
  if (l == z->L) return own;
  int64_t sum = 0, ld[3];
  hoct_tree_level_dims(z->t, l + 1, ld);
  for (int qq = 0; qq < 8; qq++) {
    int64_t ci = 2 * i + (qq & 1), cj = 2 * j + (qq >> 1 & 1), ck = 2 * k + (qq >> 2);
    if (ci >= ld[0] || cj >= ld[1] || ck >= ld[2]) continue;
    int64_t r = naive_cost(z, l + 1, ci, cj, ck, tau);
    if (r == INT64_MAX) return own;
    sum += r;
  }
  return sum < own ? sum : own;
}

static void test_focus_parse(void) {
  hoct_error err = {0};
  hoct_focus f;
  memset(&f, 0, sizeof f);
  CHECK(hoct_focus_parse_box("1,2,3,4,5,6", &f, &err) == HOCT_OK && f.has_box && f.box[5] == 6);
  CHECK(hoct_focus_parse_box("1,2,3,4,5", &f, &err) == HOCT_ERR_ARG);
  CHECK(hoct_focus_parse_box("5,2,3,4,5,6", &f, &err) == HOCT_ERR_ARG);
  CHECK(strstr(err.msg, "inverted") != NULL);
  CHECK(hoct_focus_parse_box("1,2,3,4,5,nan", &f, &err) == HOCT_ERR_ARG);
  CHECK(hoct_focus_parse_box("1,2,3,4,5,6x", &f, &err) == HOCT_ERR_ARG);
  CHECK(hoct_focus_parse_range("10,20", &f, &err) == HOCT_OK && f.has_range && f.hi == 20);
  CHECK(hoct_focus_parse_range("20,10", &f, &err) == HOCT_ERR_ARG);
  CHECK(strstr(err.msg, "empty") != NULL);
  CHECK(hoct_focus_parse_range("20", &f, &err) == HOCT_ERR_ARG);

  const char *good = hoct_test_path("focus.json");
  FILE *fp = fopen(good, "w");
  fputs("{ \"box\": [1, 2, 3, 10, 11, 12.5], \"world\": true,\n \"range\": [100, 2e3],"
        " \"floor\": 0.125, \"falloff\": 4, \"u_focus\": 2, \"u_context\": 50 }\n", fp);
  fclose(fp);
  hoct_focus g;
  memset(&g, 0, sizeof g);
  hoct_focus_extra x = {-1, -1};
  REQUIRE_OK(hoct_focus_read_json(good, &g, &x, &err), err);
  CHECK(g.has_box && g.world && g.box[5] == 12.5 && g.has_range && g.lo == 100 && g.hi == 2000);
  CHECK(g.floor == 0.125 && g.falloff == 4 && x.u_focus == 2 && x.u_context == 50);
  static const char *const bad[] = {
      "", "[]", "{\"box\": [1,2,3]}", "{\"box\": [1,2,3,4,5,6,7]}", "{\"boxx\": [1]}",
      "{\"box\": [9,2,3,4,5,6]}", "{\"range\": [3, 1]}", "{\"world\": 1}",
      "{\"floor\": 1,}", "{\"floor\": 1} x", "{\"floor\": 1, \"floor\": 2}",
      "{\"range\": [1, \"2\"]}", "{\"floor\": 1e999}", "{\"floor\"", "{"};
  for (size_t q = 0; q < sizeof bad / sizeof *bad; q++) {
    const char *p = hoct_test_path("bad.json");
    fp = fopen(p, "w");
    fputs(bad[q], fp);
    fclose(fp);
    hoct_focus h = g;
    hoct_status st = hoct_focus_read_json(p, &h, NULL, &err);
    CHECKF(st != HOCT_OK, "bad focus file '%s' accepted", bad[q]);
    CHECK(h.box[0] == g.box[0]); /* unchanged on failure */
  }
  CHECK(hoct_focus_read_json(hoct_test_path("missing.json"), &g, NULL, &err) != HOCT_OK);
}

static void test_bad_settings(const hoct_tree *t, double u) {
  hoct_error err = {0};
  hoct_cut *c = NULL;
  hoct_cut_opts o;
  hoct_cut_opts_init(&o);
  if (u > 0) {
    o.u_focus = u / 2;
    CHECK(hoct_cut_select(t, &o, &c, &err) == HOCT_ERR_ARG && !c);
    char want[64];
    snprintf(want, sizeof want, "(%g)", u);
    CHECKF(strstr(err.msg, want) != NULL, "message lacks the build u: %s", err.msg);
  }
  hoct_cut_opts_init(&o);
  o.u_focus = u + 10;
  o.u_context = u + 5;
  CHECK(hoct_cut_select(t, &o, &c, &err) == HOCT_ERR_ARG);
  hoct_cut_opts_init(&o);
  o.brick = 3;
  CHECK(hoct_cut_select(t, &o, &c, &err) == HOCT_ERR_ARG && strstr(err.msg, "too small"));
  o.brick = 4;
  CHECK(hoct_cut_select(t, &o, &c, &err) == HOCT_OK);
  hoct_cut_free(c);
  c = NULL;
  hoct_cut_opts_init(&o);
  o.focus.has_box = 1;
  double out[6] = {1000, 0, 0, 1100, 5, 5};
  memcpy(o.focus.box, out, sizeof out);
  CHECK(hoct_cut_select(t, &o, &c, &err) == HOCT_ERR_ARG && strstr(err.msg, "outside"));
  double inv[6] = {5, 0, 0, 1, 5, 5};
  memcpy(o.focus.box, inv, sizeof inv);
  CHECK(hoct_cut_select(t, &o, &c, &err) == HOCT_ERR_ARG && strstr(err.msg, "inverted"));
  double part[6] = {-10, 2, 2, 5, 5, 5000};
  memcpy(o.focus.box, part, sizeof part);
  CHECK(hoct_cut_select(t, &o, &c, &err) == HOCT_OK && strstr(c->note, "clamped"));
  CHECK(c && c->focus.box[0] == 0);
  hoct_cut_free(c);
  c = NULL;
  hoct_cut_opts_init(&o);
  o.focus.has_range = 1;
  o.focus.lo = 5;
  o.focus.hi = 1;
  CHECK(hoct_cut_select(t, &o, &c, &err) == HOCT_ERR_ARG && strstr(err.msg, "empty"));
  hoct_cut_opts_init(&o);
  o.budget = 100;
  CHECK(hoct_cut_select(t, &o, &c, &err) == HOCT_ERR_ARG && strstr(err.msg, "at least"));
  o.budget = -1;
  CHECK(hoct_cut_select(t, &o, &c, &err) == HOCT_ERR_ARG);
}

/* Interpolation of brick q at original sample (x, y, z), with the shared routine. */
static double brick_value(const hoct_cut *c, const hoct_bricks *b, const int64_t dims[3],
                          int64_t q, const int64_t P[3]) {
  const hoct_cut_node *n = &c->nodes[q];
  const hoct_volume *v = b->brick[q];
  int64_t t0[3], lo[3], hi[3];
  for (int a = 0; a < 3; a++) {
    int64_t tin = (n->box[a + 3] - n->box[a] + n->stride - 1) / n->stride + 1;
    int64_t t = (P[a] - n->box[a]) / n->stride;
    if (t > tin - 2) t = tin - 2;
    t0[a] = t + c->border;
    lo[a] = hoct_cut_texel_position(n, c->border, dims, a, t0[a]);
    hi[a] = hoct_cut_texel_position(n, c->border, dims, a, t0[a] + 1);
  }
  tree_box box = {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]};
  int64_t nx = v->dims[0], nxy = nx * v->dims[1];
  if (v->type == HOCT_FLOAT32) {
    double cc[8];
    for (int k = 0; k < 8; k++)
      cc[k] = hoct_volume_get(v, t0[0] + (k & 1), t0[1] + (k >> 1 & 1), t0[2] + (k >> 2));
    tree_corners_f kk;
    tree_interp_setup_f(&kk, &box, cc);
    return tree_interp_point_f(&kk, &box, P[0], P[1], P[2]);
  }
  (void)nxy;
  int64_t cc[8];
  for (int k = 0; k < 8; k++)
    cc[k] = (int64_t)hoct_volume_get(v, t0[0] + (k & 1), t0[1] + (k >> 1 & 1), t0[2] + (k >> 2));
  int bits = hoct_type_size(v->type) == 1 ? 8 : hoct_type_size(v->type) == 2 ? 16 : 32;
  tree_corners_i kk;
  tree_interp_setup_i(&kk, &box, cc, bits);
  return tree_interp_point_i(&kk, &box, P[0], P[1], P[2]);
}

/* Bricks: error against the ORIGINAL within E + seam (within e* when no seam and the cut
 * has no budget); face texels equal the coarsest containing neighbour's interpolation. */
static void check_bricks(const hoct_tree *t, const hoct_volume *orig, const hoct_cut *c,
                         int paper, int64_t *seams_checked) {
  hoct_error err = {0};
  hoct_bricks *b;
  REQUIRE_OK(hoct_cut_build_bricks(t, c, &b, &err), err);
  CHECK(b->count == c->count);
  const int64_t *dims = orig->dims;
  int64_t worst = -1;
  double worst_excess = 0;
  for (int64_t q = 0; q < c->count; q++) {
    const hoct_cut_node *n = &c->nodes[q];
    const hoct_volume *v = b->brick[q];
    for (int a = 0; a < 3; a++) CHECK(v->dims[a] == n->texels[a]);
    double bound = n->error + b->seam[q];
    double emax = 0;
    int64_t P[3];
    for (P[2] = n->box[2]; P[2] <= n->box[5]; P[2]++)
      for (P[1] = n->box[1]; P[1] <= n->box[4]; P[1]++)
        for (P[0] = n->box[0]; P[0] <= n->box[3]; P[0]++) {
          double d = fabs(brick_value(c, b, dims, q, P) - hoct_volume_get(orig, P[0], P[1], P[2]));
          if (d > emax) emax = d;
        }
    if (emax > bound && emax - bound > worst_excess) {
      worst_excess = emax - bound;
      worst = q;
    }
    if (paper && b->seam[q] == 0) CHECK(emax <= n->tolerated);
    /* seams: each face texel against a brute-force search for the coarsest container */
    int bd = c->border;
    for (int64_t z = bd; z < n->texels[2] - bd; z++)
      for (int64_t y = bd; y < n->texels[1] - bd; y++)
        for (int64_t x = bd; x < n->texels[0] - bd; x++) {
          if (x != bd && x != n->texels[0] - 1 - bd && y != bd && y != n->texels[1] - 1 - bd &&
              z != bd && z != n->texels[2] - 1 - bd)
            continue;
          int64_t Q[3] = {hoct_cut_texel_position(n, bd, dims, 0, x),
                          hoct_cut_texel_position(n, bd, dims, 1, y),
                          hoct_cut_texel_position(n, bd, dims, 2, z)};
          int64_t best = -1, bs = n->stride;
          for (int64_t r = 0; r < c->count; r++) {
            const hoct_cut_node *m = &c->nodes[r];
            if (m->stride <= bs) continue;
            int in = 1;
            for (int a = 0; a < 3; a++) in &= Q[a] >= m->box[a] && Q[a] <= m->box[a + 3];
            if (in) { best = r; bs = m->stride; }
          }
          double tex = hoct_volume_get(v, x, y, z);
          if (best < 0) {
            CHECK(tex == hoct_volume_get(hoct_tree_volume(t), Q[0], Q[1], Q[2]));
          } else {
            double want = brick_value(c, b, dims, best, Q);
            CHECKF(tex == want, "brick %lld face texel (%lld,%lld,%lld): %g, coarser "
                   "neighbour %lld gives %g", (long long)q, (long long)Q[0], (long long)Q[1],
                   (long long)Q[2], tex, (long long)best, want);
            (*seams_checked)++;
          }
        }
  }
  CHECKF(worst < 0, "brick %lld exceeds E + seam by %g", (long long)worst, worst_excess);
  /* export: NRRD files with the brick's geometry, atomically into a folder */
  const char *dir = hoct_test_path("bricks");
  REQUIRE_OK(hoct_bricks_write(b, dir, &err), err);
  REQUIRE_OK(hoct_bricks_write(b, dir, &err), err); /* replaces */
  char p[1024];
  snprintf(p, sizeof p, "%s/brick_%06lld.nrrd", dir, (long long)(c->count - 1));
  hoct_volume *back;
  REQUIRE_OK(hoct_volume_read(p, NULL, &back, &err), err);
  const hoct_volume *last = b->brick[c->count - 1];
  CHECK(hoct_test_same_bits(back, last));
  for (int a = 0; a < 3; a++) {
    CHECK(fabs(back->origin[a] - last->origin[a]) < 1e-9);
    CHECK(fabs(back->spacing[a] - last->spacing[a]) < 1e-9);
  }
  hoct_volume_free(back);
  REQUIRE_OK(hoct_cut_write_json(c, b, hoct_test_path("cut.json"), &err), err);
  hoct_bricks_free(b);
}

/* Greedy against the exact reference over a sweep of budgets; monotone in the budget. */
static void check_budgets(const hoct_tree *t, hoct_cut_opts o, const char *what) {
  hoct_error err = {0};
  o.budget = INT64_MAX / 4;
  hoct_cut *full = select_ok(t, &o);
  /* the smallest budget: the coarsest cut */
  o.budget = 1;
  hoct_cut *dummy = NULL;
  CHECK(hoct_cut_select(t, &o, &dummy, &err) == HOCT_ERR_ARG);
  const char *s = strstr(err.msg, "at least ");
  int64_t least = s ? atoll(s + 9) : 0;
  CHECK(least > 0);
  o.budget = least;
  hoct_cut *coarse = select_ok(t, &o);
  CHECK(coarse->bytes <= least);
  o.budget = least - 1;
  CHECK(hoct_cut_select(t, &o, &dummy, &err) == HOCT_ERR_ARG);
  double prev_g = INFINITY, prev_x = INFINITY, worst_ratio = 1;
  int equal = 0, runs = 0;
  int64_t hi = full->bytes * 2;
  for (int step = 0; step <= 24; step++) {
    int64_t B = least + (int64_t)((double)(hi - least) * pow((double)step / 24, 2.5));
    o.budget = B;
    o.method = HOCT_CUT_SWEEP;
    hoct_cut *g = select_ok(t, &o);
    o.method = HOCT_CUT_EXACT;
    hoct_cut *x = select_ok(t, &o);
    check_cover(t, g);
    check_cover(t, x);
    CHECK(g->bytes <= B && x->bytes <= B);
    CHECKF(x->max_weighted <= g->max_weighted, "%s B=%lld exact %g > sweep %g", what,
           (long long)B, x->max_weighted, g->max_weighted);
    /* the exact answer is optimal: nothing below it fits */
    CHECK(hoct_cut_min_bytes(t, x, x->max_weighted) <= B);
    if (x->max_weighted > 0)
      CHECK(hoct_cut_min_bytes(t, x, nextafter(x->max_weighted, -1)) > B);
    double ratio = x->max_weighted > 0 ? g->max_weighted / x->max_weighted
                                       : (g->max_weighted > 0 ? INFINITY : 1);
    if (ratio > worst_ratio) worst_ratio = ratio;
    CHECKF(ratio <= 1.5, "%s B=%lld: sweep %g vs exact %g", what, (long long)B,
           g->max_weighted, x->max_weighted);
    equal += g->max_weighted == x->max_weighted;
    runs++;
    CHECK(g->max_weighted <= prev_g && x->max_weighted <= prev_x);
    prev_g = g->max_weighted;
    prev_x = x->max_weighted;
    for (int64_t q = 0; q < g->count; q++)
      for (int a = 0; a < 3; a++) CHECK(g->nodes[q].texels[a] <= g->brick);
    hoct_cut_free(g);
    hoct_cut_free(x);
  }
  printf("%s: budgets %lld .. %lld bytes: sweep equal to exact in %d of %d, worst ratio %.3f\n",
         what, (long long)least, (long long)hi, equal, runs, worst_ratio);
  hoct_cut_free(full);
  hoct_cut_free(coarse);
}

static void test_naive(void) {
  hoct_error err = {0};
  hoct_volume *v;
  int64_t d[3] = {9, 8, 7};
  REQUIRE_OK(hoct_phantom_random(d, HOCT_UINT8, 7, 0, 255, 1, &v, &err), err);
  hoct_tree *t = make_tree(v, 2);
  hoct_cut_opts o;
  hoct_cut_opts_init(&o);
  o.brick = 6;
  o.min_cells = 1;
  o.focus.has_box = 1;
  double fb[6] = {0, 0, 0, 2, 3, 2};
  memcpy(o.focus.box, fb, sizeof fb);
  o.focus.falloff = 1;
  hoct_cut *c = select_ok(t, &o);
  hoct_tree_info in;
  hoct_tree_get_info(t, &in);
  naive z = {t, c, in.depth, {d[0], d[1], d[2]}, 1};
  int mism = 0;
  for (double tau = 0; tau < 300; tau = tau * 1.3 + 0.25) {
    int64_t a = hoct_cut_min_bytes(t, c, tau), b = naive_cost(&z, 0, 0, 0, 0, tau);
    mism += a != b;
  }
  CHECKF(mism == 0, "%d thresholds where the programme differs from the naive one", mism);
  hoct_cut_free(c);
  hoct_tree_free(t);
  hoct_volume_free(v);
}

/* World boxes: through origin, spacing and a direction matrix (here a swap of x and y). */
static void test_world(void) {
  hoct_error err = {0};
  hoct_volume *v;
  int64_t d[3] = {20, 18, 16};
  REQUIRE_OK(hoct_phantom_sphere(d, HOCT_UINT8, 5, &v, &err), err);
  v->spacing[0] = 2;
  v->spacing[1] = 0.5;
  v->spacing[2] = 1;
  v->origin[0] = 10;
  v->origin[1] = -4;
  v->origin[2] = 3;
  /* world = origin + D (index o spacing), with D swapping: world x from index y, y from x */
  memset(v->direction, 0, sizeof v->direction);
  v->direction[0][1] = 1;
  v->direction[1][0] = 1;
  v->direction[2][2] = 1;
  hoct_tree *t = make_tree(v, 0);
  hoct_cut_opts o;
  hoct_cut_opts_init(&o);
  o.focus.has_box = 1;
  o.focus.world = 1;
  /* index box (2..6, 4..8, 1..5) is world x = 10 + 0.5 * (4..8), y = -4 + 2 * (2..6),
   * z = 3 + (1..5) */
  double wb[6] = {12, 0, 4, 14, 8, 8};
  memcpy(o.focus.box, wb, sizeof wb);
  hoct_cut *c = select_ok(t, &o);
  double want[6] = {2, 4, 1, 6, 8, 5};
  for (int a = 0; a < 6; a++)
    CHECKF(fabs(c->focus.box[a] - want[a]) < 1e-9, "world box axis %d: %g, want %g", a,
           c->focus.box[a], want[a]);
  CHECK(c->note[0] == 0);
  hoct_cut_free(c);
  double huge[6] = {-1e308, -1e308, -1e308, 1e308, 1e308, 1e308};
  memcpy(o.focus.box, huge, sizeof huge);
  c = NULL;
  hoct_status st = hoct_cut_select(t, &o, &c, &err);
  CHECK(st == HOCT_ERR_ARG || (st == HOCT_OK && c && c->note[0])); /* refused or clamped */
  hoct_cut_free(c);
  hoct_tree_free(t);
  hoct_volume_free(v);
}

static void run_volume(hoct_volume *v, double u, const char *what, int heavy) {
  hoct_tree *t = make_tree(v, u);
  hoct_tree_info in;
  hoct_tree_get_info(t, &in);
  int64_t seams = 0;
  test_bad_settings(t, u);
  /* paper rule, no focus, then a box focus, a range focus, both */
  for (int f = 0; f < 4; f++) {
    hoct_cut_opts o;
    hoct_cut_opts_init(&o);
    o.brick = 12;
    o.u_context = u + (in.value_max - in.value_min) / 8;
    if (f & 1) {
      o.focus.has_box = 1;
      double b[6] = {(double)in.dims[0] / 4, (double)in.dims[1] / 4, (double)in.dims[2] / 3,
                     (double)in.dims[0] / 2, (double)in.dims[1] / 2, (double)in.dims[2] / 2};
      memcpy(o.focus.box, b, sizeof b);
    }
    if (f & 2) {
      o.focus.has_range = 1;
      o.focus.lo = in.value_min + (in.value_max - in.value_min) * 0.6;
      o.focus.hi = in.value_max;
    }
    hoct_cut *c = select_ok(t, &o);
    check_cover(t, c);
    check_paper(t, c);
    if (f == 1) {
      /* inside the focus box: Imp 1; Imp never grows down the tree */
      CHECK(hoct_cut_importance(t, c, in.depth, (int64_t)(in.dims[0] / 3),
                                (int64_t)(in.dims[1] / 3), (int64_t)(in.dims[2] / 2.5)) == 1);
      for (int64_t q = 0; q < c->count; q++) {
        const hoct_cut_node *e = &c->nodes[q];
        CHECK(e->imp >= c->focus.floor && e->imp <= 1);
        if (e->level > 0)
          CHECK(hoct_cut_importance(t, c, e->level - 1, e->i / 2, e->j / 2, e->k / 2) >= e->imp);
      }
    }
    if (heavy || f == 3) check_bricks(t, v, c, 1, &seams);
    hoct_cut_free(c);
  }
  /* budgets */
  hoct_cut_opts o;
  hoct_cut_opts_init(&o);
  o.brick = 10;
  o.focus.has_box = 1;
  double b[6] = {1, 1, 1, (double)in.dims[0] / 3, (double)in.dims[1] / 3, (double)in.dims[2] / 3};
  memcpy(o.focus.box, b, sizeof b);
  check_budgets(t, o, what);
  o.min_cells = 1;
  char w2[128];
  snprintf(w2, sizeof w2, "%s, min_cells 1", what);
  check_budgets(t, o, w2);
  o.min_cells = 0;
  o.budget = 0;
  hoct_cut *full = select_ok(t, &o);
  o.budget = full->bytes / 3;
  hoct_error err = {0};
  hoct_cut *c = NULL;
  if (hoct_cut_select(t, &o, &c, &err) == HOCT_OK) {
    check_bricks(t, v, c, 0, &seams);
    hoct_cut_free(c);
  }
  hoct_cut_free(full);
  printf("%s: %lld face texels checked against a coarser neighbour\n", what, (long long)seams);
  CHECK(seams > 0);
  hoct_tree_free(t);
}

int main(void) {
  hoct_error err = {0};
  test_focus_parse();
  test_naive();
  test_world();
  hoct_volume *v;
  int64_t d1[3] = {33, 30, 27};
  REQUIRE_OK(hoct_phantom_shepp_logan(d1, HOCT_UINT16, &v, &err), err);
  run_volume(v, 0, "shepp-logan uint16 u=0", 1);
  run_volume(v, 8, "shepp-logan uint16 u=8", 0);
  hoct_volume_free(v);
  int64_t d2[3] = {24, 26, 25};
  REQUIRE_OK(hoct_phantom_marschner_lobb(d2, HOCT_FLOAT32, &v, &err), err);
  run_volume(v, 0.01, "marschner-lobb float32 u=0.01", 1);
  hoct_volume_free(v);
  int64_t d3[3] = {20, 21, 19};
  REQUIRE_OK(hoct_phantom_random(d3, HOCT_INT16, 3, -500, 500, 2, &v, &err), err);
  run_volume(v, 3, "random int16 u=3", 1);
  hoct_volume_free(v);
  const char *tooth = hoct_test_data("tooth/tooth.nhdr");
  if (tooth) {
    REQUIRE_OK(hoct_volume_read(tooth, NULL, &v, &err), err);
    hoct_tree *t = make_tree(v, 0);
    hoct_tree_info in;
    hoct_tree_get_info(t, &in);
    hoct_cut_opts o;
    hoct_cut_opts_init(&o);
    o.brick = 34;
    o.u_context = 400;
    o.focus.has_box = 1;
    double b[6] = {30, 30, 60, 70, 60, 110};
    memcpy(o.focus.box, b, sizeof b);
    hoct_cut *c = select_ok(t, &o);
    check_cover(t, c);
    check_paper(t, c);
    int64_t seams = 0;
    check_bricks(t, v, c, 1, &seams);
    printf("tooth: %lld nodes, %lld bytes, %lld seam texels checked\n", (long long)c->count,
           (long long)c->bytes, (long long)seams);
    hoct_cut_free(c);
    check_budgets(t, o, "tooth u=0");
    hoct_tree_free(t);
    hoct_volume_free(v);
  }
  return hoct_test_done("test_cut");
}
