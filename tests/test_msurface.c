/* test_msurface.c: multiresolution surfaces (paper Fig. 5). On phantoms and a shared scan:
 * closed (merged and not); inside the focus box exactly the full-resolution surface; every
 * coarse cell's recorded error within u_surface / Imp and confirmed by an independent sampled
 * distance; fewer polygons than full resolution; a focus that covers everything gives the
 * full-resolution surface; bad foci refused with a message. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hoct/cut.h"
#include "test_surface_util.h"

/* the polygons of a set inside the box [lo, hi] (doubled), without those lying in its faces */
static hoct_xpolygon *clip_inside(const hoct_xpolygon *p, size_t n, const int64_t lo[3],
                                  const int64_t hi[3], size_t *out) {
  hoct_xpolygon *q = malloc((n ? n : 1) * sizeof *q);
  if (!q) exit(1);
  size_t k = 0;
  for (size_t i = 0; i < n; i++) {
    hoct_xpolygon c;
    int r = hoct_xpolygon_clip_aabb(&p[i], lo, hi, &c);
    CHECK(r >= 0);
    if (r <= 0) continue;
    if (c.plane.dir < 3) {
      int64_t X = c.plane.d; /* axis plane: X_dir = d */
      if (X == lo[c.plane.dir] || X == hi[c.plane.dir]) continue;
    }
    q[k++] = c;
  }
  *out = k;
  return q;
}

/* every check for one tree, iso and focus box (index units, integers) */
static void check_focus(const char *name, const hoct_tree *t, double iso, const double box[6],
                        double u_surface, int sampled_errors) {
  hoct_error err;
  hoct_tree_info ti;
  hoct_tree_get_info(t, &ti);
  hoct_msurface_opts o;
  hoct_msurface_opts_init(&o);
  o.focus.has_box = 1;
  memcpy(o.focus.box, box, sizeof o.focus.box);
  o.u_surface = u_surface;
  hoct_hsurface *raw = NULL, *mer = NULL, *full = NULL;
  o.merge = 0;
  REQUIRE_OK(hoct_hsurface_build_focus(t, iso, &o, &raw, NULL, &err), err);
  o.merge = 1;
  REQUIRE_OK(hoct_hsurface_build_focus(t, iso, &o, &mer, NULL, &err), err);
  REQUIRE_OK(hoct_hsurface_build(t, iso, NULL, &full, &err), err);
  CHECK(hoct_hsurface_mode(mer) == HOCT_SURFACE_MULTIRES);

  /* closed */
  size_t o_raw = tsu_open_edges(raw, ti.dims), o_mer = tsu_open_edges(mer, ti.dims);
  CHECKF(o_raw == 0 && o_mer == 0, "%s: %zu / %zu open edges", name, o_raw, o_mer);

  /* inside the focus: the full-resolution surface, exactly */
  size_t na, nb, nf, ca, cb;
  hoct_xpolygon *a = tsu_all_polys(mer, &na), *b = tsu_all_polys(full, &nb);
  const int64_t lo[3] = {2 * (int64_t)box[0], 2 * (int64_t)box[1], 2 * (int64_t)box[2]};
  const int64_t hi[3] = {2 * (int64_t)box[3], 2 * (int64_t)box[4], 2 * (int64_t)box[5]};
  hoct_xpolygon *ia = clip_inside(a, na, lo, hi, &ca), *ib = clip_inside(b, nb, lo, hi, &cb);
  int same = 0;
  REQUIRE_OK(hoct_xpolygons_same(ia, ca, ib, cb, &same, &err), err);
  CHECKF(same && cb > 0, "%s: inside the focus the surface differs from full resolution "
         "(%zu / %zu pieces)", name, ca, cb);

  /* recorded errors within the tolerance, and an independent sampled distance agrees */
  hoct_cut_opts co;
  hoct_cut_opts_init(&co);
  co.focus = o.focus;
  hoct_cut *cut = NULL;
  REQUIRE_OK(hoct_cut_select(t, &co, &cut, &err), err);
  hoct_surface_stats st;
  hoct_hsurface_get_stats(raw, &st);
  CHECKF(st.approx_cells > 0 && st.focus_cells > 0, "%s: %lld coarse cells, %lld in focus",
         name, (long long)st.approx_cells, (long long)st.focus_cells);
  hoct_xpolygon *fp = tsu_all_polys(full, &nf);
  long bad = 0, checked = 0;
  double worst = 0;
  for (int l = 0; l < ti.depth; l++)
    for (size_t i = 0; i < hoct_hsurface_count(raw, l); i++) {
      int64_t c[3];
      hoct_surface_node node;
      hoct_hsurface_node(raw, l, i, c, &node);
      double e = hoct_hsurface_node_error(raw, l, i);
      double imp = hoct_cut_importance(t, cut, l, c[0], c[1], c[2]);
      if (!(imp < 1 && e <= u_surface / imp + 1e-9)) bad++;
      if (e > worst) worst = e;
      if (!sampled_errors || checked >= 200) continue;
      /* the node's approximation against the full-resolution surface in its box */
      hoct_xpolygon p[4];
      int np;
      REQUIRE_OK(hoct_hsurface_node_polygons(raw, l, i, p, &np, &err), err);
      int64_t blo[3], bhi[3];
      hoct_hsurface_node_box(raw, l, c, blo, bhi);
      size_t nin = 0;
      hoct_xpolygon *in = malloc(nf * sizeof *in);
      for (size_t q = 0; q < nf; q++)
        if (hoct_xpolygon_clip_aabb(&fp[q], blo, bhi, &in[nin]) > 0) nin++;
      double ab = 0, ba = 0;
      REQUIRE_OK(hoct_surface_hausdorff(p, (size_t)np, in, nin, 1.0, &ab, &ba, &err), err);
      /* the sampled distance from the full-resolution pieces to the approximation is what
       * the recorded error bounds at facet vertices; allow the half-cell a facet spans */
      CHECKF(ba <= e + 0.5, "%s: level %d node: recorded error %g, sampled %g", name, l, e, ba);
      free(in);
      checked++;
    }
  CHECKF(bad == 0, "%s: %ld coarse cells above u_surface / Imp or in the focus", name, bad);
  CHECK(fabs(worst - st.max_approx_error) < 1e-6);
  hoct_surface_stats sm, sf;
  hoct_hsurface_get_stats(mer, &sm);
  hoct_hsurface_get_stats(full, &sf);
  int64_t pm = sm.polygons_after + sm.explicit_polygons;
  CHECKF(pm < sf.polygons_after, "%s: %lld polygons against %lld at full resolution", name,
         (long long)pm, (long long)sf.polygons_after);
  /* merged nodes carry the largest error of their cells */
  double wm = 0;
  for (int l = 0; l <= ti.depth; l++)
    for (size_t i = 0; i < hoct_hsurface_count(mer, l); i++)
      wm = fmax(wm, hoct_hsurface_node_error(mer, l, i));
  CHECK(fabs(wm - st.max_approx_error) < 1e-6);
  double hab = 0, hba = 0;
  REQUIRE_OK(hoct_surface_hausdorff(a, na, b, nb, 1.0, &hab, &hba, &err), err);
  printf("%-10s iso %6g: %lld polygons (full %lld), %lld coarse cells, %lld focus cells, "
         "%lld crack patches, max error %.2f, Hausdorff %.2f / %.2f\n",
         name, iso, (long long)pm, (long long)sf.polygons_after, (long long)st.approx_cells,
         (long long)st.focus_cells, (long long)sm.explicit_polygons, st.max_approx_error, hab, hba);
  /* the surface outside stays near the full-resolution one: the cells within their recorded
   * error, the crack patches between a coarse and a fine contour on a shared face (observed:
   * within the largest recorded error; one cell of slack) */
  CHECKF(fmax(hab, hba) <= st.max_approx_error + 1, "%s: Hausdorff %g / %g, recorded %g", name,
         hab, hba, st.max_approx_error);
  free(a), free(b), free(ia), free(ib), free(fp);
  hoct_cut_free(cut);
  hoct_hsurface_free(raw);
  hoct_hsurface_free(mer);
  hoct_hsurface_free(full);
}

/* a focus that meets every node gives the full-resolution surface */
static void check_everything(const hoct_tree *t, double iso) {
  hoct_error err;
  hoct_tree_info ti;
  hoct_tree_get_info(t, &ti);
  hoct_msurface_opts o;
  hoct_msurface_opts_init(&o);
  o.focus.has_range = 1;
  o.focus.lo = ti.value_min;
  o.focus.hi = ti.value_max;
  hoct_hsurface *m = NULL, *f = NULL;
  REQUIRE_OK(hoct_hsurface_build_focus(t, iso, &o, &m, NULL, &err), err);
  REQUIRE_OK(hoct_hsurface_build(t, iso, NULL, &f, &err), err);
  size_t na, nb;
  hoct_xpolygon *a = tsu_all_polys(m, &na), *b = tsu_all_polys(f, &nb);
  int same = 0;
  REQUIRE_OK(hoct_xpolygons_same(a, na, b, nb, &same, &err), err);
  CHECK(same);
  hoct_surface_stats st;
  hoct_hsurface_get_stats(m, &st);
  CHECK(st.approx_cells == 0 && st.explicit_polygons == 0);
  free(a), free(b);
  hoct_hsurface_free(m);
  hoct_hsurface_free(f);
}

static void check_bad(const hoct_tree *t) {
  hoct_error err;
  hoct_hsurface *s = NULL;
  hoct_msurface_opts o;
  hoct_msurface_opts_init(&o);
  CHECK(hoct_hsurface_build_focus(t, 1000, &o, &s, NULL, &err) == HOCT_ERR_ARG && !s);
  CHECK(strstr(err.msg, "focus") != NULL);
  o.focus.has_box = 1;
  const double inv[6] = {10, 0, 0, 5, 10, 10}, out[6] = {500, 0, 0, 600, 10, 10};
  memcpy(o.focus.box, inv, sizeof inv);
  CHECK(hoct_hsurface_build_focus(t, 1000, &o, &s, NULL, &err) == HOCT_ERR_ARG && !s);
  CHECK(strstr(err.msg, "inverted") != NULL);
  memcpy(o.focus.box, out, sizeof out);
  CHECK(hoct_hsurface_build_focus(t, 1000, &o, &s, NULL, &err) == HOCT_ERR_ARG && !s);
  CHECK(strstr(err.msg, "outside") != NULL);
  const double part[6] = {-5, 0, 0, 10, 10, 10};
  memcpy(o.focus.box, part, sizeof part);
  char note[256];
  REQUIRE_OK(hoct_hsurface_build_focus(t, 1000, &o, &s, note, &err), err);
  CHECK(strstr(note, "clamped") != NULL);
  /* not stored: it depends on its focus */
  CHECK(hoct_hsurface_save(s, hoct_test_path("x.hoct"), &err) == HOCT_ERR_ARG);
  hoct_hsurface_free(s);
  s = NULL;
  CHECK(hoct_hsurface_build_focus(t, NAN, &o, &s, NULL, &err) == HOCT_ERR_ARG && !s);
  o.u_surface = NAN;
  CHECK(hoct_hsurface_build_focus(t, 1000, &o, &s, NULL, &err) == HOCT_ERR_ARG && !s);
  /* an empty surface is not an error */
  o.u_surface = 1;
  REQUIRE_OK(hoct_hsurface_build_focus(t, 1e9, &o, &s, NULL, &err), err);
  CHECK(tsu_open_edges(s, (int64_t[3]){65, 65, 65}) == 0);
  hoct_hsurface_free(s);
}

int main(void) {
  hoct_error err;
  {
    hoct_volume *v = NULL;
    const int64_t d[3] = {65, 65, 65};
    REQUIRE_OK(hoct_phantom_sphere(d, HOCT_INT16, 28.3, &v, &err), err);
    for (int u = 0; u <= 4; u += 4) {
      hoct_tree *t = NULL;
      hoct_build_opts bo;
      hoct_build_opts_init(&bo);
      bo.u = u;
      REQUIRE_OK(hoct_tree_build(v, &bo, &t, &err), err);
      const double box[6] = {36, 30, 30, 60, 40, 44};
      check_focus(u ? "sphere u4" : "sphere", t, 1000, box, 0.5, 1);
      if (!u) {
        check_everything(t, 1000);
        check_bad(t);
      }
      hoct_tree_free(t);
    }
    hoct_volume_free(v);
    const int64_t d2[3] = {72, 70, 40};
    REQUIRE_OK(hoct_phantom_torus(d2, HOCT_UINT16, 22, 8.2, &v, &err), err);
    hoct_tree *t = NULL;
    hoct_build_opts bo;
    hoct_build_opts_init(&bo);
    REQUIRE_OK(hoct_tree_build(v, &bo, &t, &err), err);
    const double box[6] = {0, 0, 0, 30, 35, 39};
    check_focus("torus", t, 1000, box, 1, 1);
    hoct_tree_free(t);
    hoct_volume_free(v);
  }
  const char *path = hoct_test_data("tooth/tooth.nhdr");
  if (!path) {
    printf("test_msurface: the shared tooth scan is absent: its part skipped\n");
  } else {
    hoct_volume *v = NULL;
    REQUIRE_OK(hoct_volume_read(path, NULL, &v, &err), err);
    hoct_tree *t = NULL;
    hoct_build_opts bo;
    hoct_build_opts_init(&bo);
    REQUIRE_OK(hoct_tree_build(v, &bo, &t, &err), err);
    const double box[6] = {40, 60, 60, 100, 130, 130};
    check_focus("tooth", t, 600, box, 1, !TSU_SANITIZED);
    hoct_tree_free(t);
    hoct_volume_free(v);
  }
  return hoct_test_done("test_msurface");
}
