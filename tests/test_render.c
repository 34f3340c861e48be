/* The CPU renderer against analytic truth and against plain references written here:
 * Beer-Lambert through a constant cube (views along and between the axes), depth order of an
 * opaque polygon halfway through a brick (many views), no seams between bricks, a sphere's
 * surface inside a translucent volume against a ray caster, and the same bytes for every
 * thread count. Small volumes and images: a few seconds under the sanitizers. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"
#include "render/render_internal.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- helpers --------------------------------------------------------------------------- */

typedef struct world {
  hoct_tree *t;
  hoct_cut *cut;
  hoct_bricks *bricks;
  hoct_hsurface *s;
  hoct_render_data *d;
  hoct_xpolygon *polys; /* when asked for */
  size_t npolys;
} world;

/* Encodes vol losslessly, takes the full-resolution cut at brick capacity N (and min_cells),
 * its bricks, the surface at iso (NaN: none) and prepares them. */
static void world_make(const hoct_volume *vol, int N, int min_cells, double iso, int want_polys,
                       world *w) {
  hoct_error err = {0};
  memset(w, 0, sizeof *w);
  REQUIRE_OK(hoct_tree_build(vol, NULL, &w->t, &err), err);
  hoct_cut_opts co;
  hoct_cut_opts_init(&co);
  co.u_context = 0;
  co.brick = N;
  co.min_cells = min_cells;
  REQUIRE_OK(hoct_cut_select(w->t, &co, &w->cut, &err), err);
  REQUIRE_OK(hoct_cut_build_bricks(w->t, w->cut, &w->bricks, &err), err);
  if (!isnan(iso)) {
    REQUIRE_OK(hoct_hsurface_build(w->t, iso, NULL, &w->s, &err), err);
    if (want_polys) REQUIRE_OK(hoct_hsurface_polygons(w->s, NULL, &w->polys, &w->npolys, &err), err);
  }
  REQUIRE_OK(hoct_render_prepare(w->t, w->cut, w->bricks, w->s, NULL, &w->d, &err), err);
}

static void world_free(world *w) {
  hoct_render_data_free(w->d);
  hoct_hsurface_free(w->s);
  hoct_bricks_free(w->bricks);
  hoct_cut_free(w->cut);
  hoct_tree_free(w->t);
  free(w->polys);
}

static hoct_image *render(const world *w, const hoct_scene *sc, int threads) {
  hoct_error err = {0};
  hoct_render_opts o;
  hoct_render_opts_init(&o);
  o.threads = threads;
  hoct_image *im = NULL;
  REQUIRE_OK(hoct_render_cpu(w->d, sc, &o, &im, NULL, &err), err);
  return im;
}

/* The camera of hoct/render.h, written out again: eye, frame, pixel rays (world). */
typedef struct cam {
  double eye[3], fwd[3], right[3], up[3], tanh_, hw, hh;
  int W, H, ortho;
} cam;

static void norm(double v[3]) {
  double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  v[0] /= n, v[1] /= n, v[2] /= n;
}

static void cam_make(const hoct_scene *sc, const double lo[3], const double hi[3], cam *c) {
  double ctr[3], r2 = 0;
  for (int i = 0; i < 3; i++) ctr[i] = (lo[i] + hi[i]) / 2, r2 += (hi[i] - lo[i]) * (hi[i] - lo[i]) / 4;
  double R = sqrt(r2), D = sc->camera.distance * R, k = M_PI / 180;
  double az = sc->camera.azimuth * k, el = sc->camera.elevation * k;
  double dir[3] = {cos(el) * cos(az), cos(el) * sin(az), sin(el)};
  for (int i = 0; i < 3; i++) c->eye[i] = ctr[i] + D * dir[i], c->fwd[i] = -dir[i];
  double up[3] = {0, 0, 1};
  if (fabs(c->fwd[2]) > 0.9999) up[1] = 1, up[2] = 0;
  c->right[0] = c->fwd[1] * up[2] - c->fwd[2] * up[1];
  c->right[1] = c->fwd[2] * up[0] - c->fwd[0] * up[2];
  c->right[2] = c->fwd[0] * up[1] - c->fwd[1] * up[0];
  norm(c->right);
  c->up[0] = c->right[1] * c->fwd[2] - c->right[2] * c->fwd[1];
  c->up[1] = c->right[2] * c->fwd[0] - c->right[0] * c->fwd[2];
  c->up[2] = c->right[0] * c->fwd[1] - c->right[1] * c->fwd[0];
  c->tanh_ = tan(sc->camera.fov * k / 2) / sc->camera.zoom;
  c->W = sc->width, c->H = sc->height;
  c->hh = D * c->tanh_, c->hw = c->hh * c->W / c->H;
  c->ortho = sc->camera.projection == HOCT_ORTHOGRAPHIC;
}

static void cam_ray(const cam *c, int px, int py, double o[3], double d[3]) {
  double x = 2.0 * (px + 0.5) / c->W - 1, y = 1 - 2.0 * (py + 0.5) / c->H;
  for (int i = 0; i < 3; i++) {
    if (c->ortho) {
      o[i] = c->eye[i] + x * c->hw * c->right[i] + y * c->hh * c->up[i];
      d[i] = c->fwd[i];
    } else {
      o[i] = c->eye[i];
      d[i] = c->fwd[i] + x * c->tanh_ * c->W / c->H * c->right[i] + y * c->tanh_ * c->up[i];
    }
  }
  norm(d);
}

/* Ray and box: [t0, t1], 0 when missed. */
static int ray_box(const double o[3], const double d[3], const double lo[3], const double hi[3],
                   double *t0, double *t1) {
  double a = 0, b = INFINITY;
  for (int i = 0; i < 3; i++) {
    if (d[i] == 0) {
      if (o[i] < lo[i] || o[i] > hi[i]) return 0;
      continue;
    }
    double u = (lo[i] - o[i]) / d[i], v = (hi[i] - o[i]) / d[i];
    if (u > v) { double s = u; u = v; v = s; }
    if (u > a) a = u;
    if (v < b) b = v;
  }
  *t0 = a, *t1 = b;
  return a < b;
}

static hoct_volume *make_volume(int n, double (*f)(double, double, double)) {
  hoct_error err = {0};
  hoct_volume *v = NULL;
  int64_t dims[3] = {n, n, n};
  REQUIRE_OK(hoct_volume_create(dims, HOCT_FLOAT32, &v, &err), err);
  float *p = v->data;
  for (int k = 0; k < n; k++)
    for (int j = 0; j < n; j++)
      for (int i = 0; i < n; i++) *p++ = (float)f(i, j, k);
  return v;
}

static void tf_set(hoct_tf *tf, int n, const double (*pts)[5]) {
  memset(tf, 0, sizeof *tf);
  tf->count = n;
  tf->scale = HOCT_TF_DATA;
  tf->unit_distance = 1;
  for (int i = 0; i < n; i++) {
    tf->p[i].x = pts[i][0], tf->p[i].r = pts[i][1], tf->p[i].g = pts[i][2];
    tf->p[i].b = pts[i][3], tf->p[i].a = pts[i][4];
  }
}

static void flat_material(hoct_scene *sc, double r, double g, double b) {
  sc->material.color[0] = r, sc->material.color[1] = g, sc->material.color[2] = b;
  sc->material.opacity = 1;
  sc->material.ambient = 1, sc->material.diffuse = 0, sc->material.specular = 0;
}

/* ---- 1. Beer-Lambert --------------------------------------------------------------------- */

static double f_const(double x, double y, double z) { (void)x, (void)y, (void)z; return 1; }

/* geometry 0: index = world; 1: anisotropic spacing and an origin (the opacity is per world
 * unit, so the path length is measured in world units); 2: the same turned by 90 degrees
 * about z and mirrored in z by the direction matrix (the world box stays axis-aligned) */
static void beer_lambert(int geometry) {
  const int n = 17;
  hoct_volume *vol = make_volume(n, f_const);
  const double sp[3] = {1, 0.5, 2}, org[3] = {3, -2, 1};
  if (geometry)
    for (int a = 0; a < 3; a++) vol->spacing[a] = sp[a], vol->origin[a] = org[a];
  if (geometry == 2) {
    const double D[3][3] = {{0, -1, 0}, {1, 0, 0}, {0, 0, -1}};
    memcpy(vol->direction, D, sizeof D);
  }
  world w;
  world_make(vol, 64, 0, NAN, 0, &w);
  const double alpha0 = 0.04; /* per unit length */
  const double pts[2][5] = {{0, 1, 1, 1, alpha0}, {2, 1, 1, 1, alpha0}};
  /* views along the axes, between two, and between all three; both projections */
  const double views[][2] = {{0, 0}, {90, 0}, {180, 0}, {0, 90}, {0, -90}, {45, 0},
                             {135, 0}, {45, 35.264}, {-60, 25}, {200, -40}};
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (int c = 0; c < 8; c++) {
    double ix[3] = {(c & 1) ? n - 1 : 0, (c & 2) ? n - 1 : 0, (c & 4) ? n - 1 : 0}, wx[3];
    hoct_volume_world(vol, ix, wx);
    for (int a = 0; a < 3; a++) {
      if (wx[a] < lo[a]) lo[a] = wx[a];
      if (wx[a] > hi[a]) hi[a] = wx[a];
    }
  }
  for (int proj = 0; proj < 2; proj++)
    for (size_t vi = 0; vi < sizeof views / sizeof views[0]; vi++) {
      hoct_scene sc;
      hoct_scene_init(&sc);
      sc.mode = HOCT_RENDER_VOLUME;
      sc.width = sc.height = 48;
      sc.camera.azimuth = views[vi][0], sc.camera.elevation = views[vi][1];
      sc.camera.projection = proj ? HOCT_PERSPECTIVE : HOCT_ORTHOGRAPHIC;
      sc.background[3] = 0;
      tf_set(&sc.tf, 2, pts);
      hoct_image *im = render(&w, &sc, 2);
      cam c;
      cam_make(&sc, lo, hi, &c);
      double maxe = 0, sume = 0;
      int cnt = 0;
      int axis = fabs(fmod(views[vi][0], 90)) < 1e-9 || fabs(fabs(views[vi][1]) - 90) < 1e-9;
      for (int y = 0; y < sc.height; y++)
        for (int x = 0; x < sc.width; x++) {
          double o[3], d[3], t0, t1;
          cam_ray(&c, x, y, o, d);
          double a = im->rgba[4 * (y * sc.width + x) + 3];
          if (!ray_box(o, d, lo, hi, &t0, &t1)) {
            CHECKF(a < 0.02, "view %g,%g: alpha %g outside the cube", views[vi][0], views[vi][1], a);
            continue;
          }
          /* away from the silhouette: the ray's path is at least 1.5 voxels everywhere near */
          double o2[3], d2[3], s0, s1;
          int inner = 1;
          for (int dy = -1; dy <= 1 && inner; dy++)
            for (int dx = -1; dx <= 1 && inner; dx++) {
              if (x + dx < 0 || y + dy < 0 || x + dx >= sc.width || y + dy >= sc.height) { inner = 0; break; }
              cam_ray(&c, x + dx, y + dy, o2, d2);
              if (!ray_box(o2, d2, lo, hi, &s0, &s1) || s1 - s0 < 3) inner = 0;
            }
          if (!inner) continue;
          double want = 1 - pow(1 - alpha0, t1 - t0);
          double e = fabs(a - want);
          if (e > maxe) maxe = e;
          sume += e, cnt++;
        }
      /* along an axis the slices meet every ray at their full thickness: exact up to float
       * rounding; between axes a ray enters and leaves between two slices, which costs at
       * most one slice's opacity (alpha0 = 0.04) at each end */
      double bound = axis ? 2e-3 : 0.06, mean_bound = axis ? 1e-3 : 0.02;
      CHECKF(cnt > 100, "view %g,%g: only %d inner pixels", views[vi][0], views[vi][1], cnt);
      CHECKF(maxe <= bound && sume / cnt <= mean_bound,
             "geometry %d, %s view %g,%g: Beer-Lambert error max %.4f mean %.4f (bounds %.4f, "
             "%.4f)", geometry, proj ? "perspective" : "orthographic", views[vi][0], views[vi][1], maxe,
             sume / cnt, bound, mean_bound);
      if (getenv("HOCT_TEST_VERBOSE"))
        printf("beer-lambert geometry %d %s %g,%g: max %.5f mean %.5f over %d\n", geometry,
               proj ? "persp" : "ortho", views[vi][0], views[vi][1], maxe, sume / cnt, cnt);
      hoct_image_free(im);
    }
  world_free(&w);
  hoct_volume_free(vol);
}

static void test_beer_lambert(void) {
  beer_lambert(0);
  beer_lambert(1);
  beer_lambert(2);
}

/* ---- 2. depth order ------------------------------------------------------------------------ */

/* 0 for x <= 8, 1 for x >= 9: the surface at iso 0.5 is the plane x = 8.5, half way through
 * the one brick */
static double f_step(double x, double y, double z) { (void)y, (void)z; return x <= 8 ? 0 : 1; }

static void test_depth_order(void) {
  const int n = 17;
  hoct_volume *vol = make_volume(n, f_step);
  world w;
  world_make(vol, 32, 0, 0.5, 0, &w);
  CHECK(w.cut->count == 1);
  /* red in the low half, green in the high half, both translucent; an opaque blue plane.
   * The colour of the half behind the plane switches 0.1 beyond the plane (so that a sample
   * of that colour is behind it by 0.1 at least); the reference, the half in front alone,
   * is clear from the plane on. */
  const double red_front[4][5] = {{0, 1, 0, 0, 0.08}, {0.6, 1, 0, 0, 0.08}, {0.6001, 0, 1, 0, 0.08},
                                  {1, 0, 1, 0, 0.08}};
  const double red_alone[4][5] = {{0, 1, 0, 0, 0.08}, {0.4999, 1, 0, 0, 0.08}, {0.5001, 1, 0, 0, 0},
                                  {1, 1, 0, 0, 0}};
  const double green_front[4][5] = {{0, 1, 0, 0, 0.08}, {0.3999, 1, 0, 0, 0.08}, {0.4, 0, 1, 0, 0.08},
                                    {1, 0, 1, 0, 0.08}};
  const double green_alone[4][5] = {{0, 0, 1, 0, 0}, {0.4999, 0, 1, 0, 0}, {0.5001, 0, 1, 0, 0.08},
                                    {1, 0, 1, 0, 0.08}};
  const double D = 3.5 * sqrt(3 * 64.0); /* eye distance: 3.5 radii of the box [0, 16]^3 */
  int views = 0;
  for (int az = -170; az <= 180; az += 25)
    for (int el = -75; el <= 75; el += 30) {
      if (abs(az) == 90 || abs(az) == 270) continue; /* the plane edge-on */
      hoct_scene sc;
      hoct_scene_init(&sc);
      sc.width = sc.height = 40;
      sc.camera.azimuth = az, sc.camera.elevation = el;
      sc.background[3] = 0;
      flat_material(&sc, 0, 0, 1);
      /* the eye's side of the plane: in front is its half */
      double ex = 8 + D * cos(el * M_PI / 180) * cos(az * M_PI / 180);
      int front_low = ex < 8.5;
      tf_set(&sc.tf, 4, front_low ? red_front : green_front);
      hoct_image *hyb = render(&w, &sc, 1);
      sc.mode = HOCT_RENDER_SURFACE; /* which pixels the plane covers */
      hoct_image *cover = render(&w, &sc, 1);
      sc.mode = HOCT_RENDER_VOLUME;
      tf_set(&sc.tf, 4, front_low ? red_alone : green_alone);
      hoct_image *front = render(&w, &sc, 1);
      int covered = 0, behind_bad = 0, front_bad = 0;
      double front_sum = 0;
      for (int i = 0; i < sc.width * sc.height; i++) {
        if (!(cover->rgba[4 * i + 3] == 1)) continue;
        covered++;
        const float *h = hyb->rgba + 4 * i, *f = front->rgba + 4 * i;
        double behind = front_low ? h[1] : h[0], ahead = front_low ? h[0] : h[1];
        double fa = f[3], fc = (front_low ? f[0] : f[1]) * fa; /* premultiplied */
        if (behind > 1e-3) behind_bad++;
        /* opaque surface: what shows is the front half over the blue plane */
        if (fabs(ahead - fc) > 0.01 || fabs(h[2] - (1 - fa)) > 0.01) {
          front_bad++;
          if (getenv("HOCT_TEST_VERBOSE"))
            printf("depth %d,%d pixel %d,%d: ahead %.4f want %.4f, blue %.4f want %.4f\n", az, el,
                   i % sc.width, i / sc.width, ahead, fc, h[2], 1 - fa);
        }
        front_sum += ahead;
      }
      CHECKF(covered > 10, "view %d,%d: %d pixels on the plane", az, el, covered);
      CHECKF(behind_bad == 0, "view %d,%d: %d of %d pixels show the half behind the plane", az,
             el, behind_bad, covered);
      /* a pixel whose ray meets the plane right at a slice may take the piece of the slab
       * beside: the ordering error of one slab that the method allows (one sample) */
      CHECKF(front_bad <= 1 + covered / 100, "view %d,%d: %d of %d pixels are not the half in "
             "front over the plane", az, el, front_bad, covered);
      CHECKF(front_sum / (covered ? covered : 1) > 0.05, "view %d,%d: the half in front is hidden",
             az, el);
      views++;
      hoct_image_free(hyb);
      hoct_image_free(cover);
      hoct_image_free(front);
    }
  CHECK(views >= 50);
  world_free(&w);
  hoct_volume_free(vol);
}

/* ---- 3. no seams ----------------------------------------------------------------------------- */

static double f_smooth(double x, double y, double z) {
  double dx = x - 14, dy = y - 17, dz = z - 15;
  return exp(-(dx * dx + dy * dy + dz * dz) / 90.0) + 0.2 * sin(x * 0.3) * cos(y * 0.2);
}

static void test_seams(void) {
  const int n = 33;
  hoct_volume *vol = make_volume(n, f_smooth);
  world one, many;
  world_make(vol, 64, 0, NAN, 0, &one);
  world_make(vol, 8, 4, NAN, 0, &many);
  CHECK(one.cut->count == 1);
  CHECKF(many.cut->count >= 64, "%lld bricks", (long long)many.cut->count);
  const double pts[3][5] = {{-0.2, 0.2, 0.3, 0.9, 0.0}, {0.3, 0.9, 0.6, 0.2, 0.05},
                            {1.2, 1, 1, 1, 0.3}};
  const double views[][2] = {{30, 20}, {0, 0}, {45, 45}, {-110, -30}, {170, 60}};
  for (int proj = 0; proj < 2; proj++)
    for (size_t vi = 0; vi < sizeof views / sizeof views[0]; vi++) {
      hoct_scene sc;
      hoct_scene_init(&sc);
      sc.mode = HOCT_RENDER_VOLUME;
      sc.width = sc.height = 48;
      sc.camera.azimuth = views[vi][0], sc.camera.elevation = views[vi][1];
      sc.camera.projection = proj ? HOCT_PERSPECTIVE : HOCT_ORTHOGRAPHIC;
      tf_set(&sc.tf, 3, pts);
      hoct_image *a = render(&one, &sc, 2), *b = render(&many, &sc, 2);
      double maxd = 0, sum = 0;
      for (int i = 0; i < 4 * sc.width * sc.height; i++) {
        double d = fabs(a->rgba[i] - b->rgba[i]);
        if (d > maxd) maxd = d;
        sum += d;
      }
      double mean = sum / (4.0 * sc.width * sc.height);
      /* the same slices, and the ray lengths add up exactly across faces; what differs is
       * where a ray that leaves a brick through a side face samples (its exit point, in
       * one brick, against the slice plane in the other), and, in perspective, that
       * neighbouring bricks may pick different slicing axes */
      double bmax = 0.01, bmean = 5e-4;
      CHECKF(maxd <= bmax && mean <= bmean, "%s view %g,%g: %lld bricks against one: max %.5f "
             "mean %.6f (bounds %g, %g)", proj ? "perspective" : "orthographic", views[vi][0],
             views[vi][1], (long long)many.cut->count, maxd, mean, bmax, bmean);
      if (getenv("HOCT_TEST_VERBOSE"))
        printf("seams %s %g,%g: max %.6f mean %.7f\n", proj ? "persp" : "ortho", views[vi][0],
               views[vi][1], maxd, mean);
      hoct_image_free(a);
      hoct_image_free(b);
    }
  world_free(&one);
  world_free(&many);
  hoct_volume_free(vol);
}

/* ---- 4. a sphere inside a translucent volume, against a ray caster ----------------------- */

/* the polygon's first hit along the ray (world = index here), INFINITY when none */
static double hit_polygons(const hoct_xpolygon *p, size_t n, const double o[3], const double d[3]) {
  double best = INFINITY;
  for (size_t i = 0; i < n; i++) {
    double v[HOCT_XPOLYGON_MAX][3];
    for (int k = 0; k < p[i].n; k++)
      for (int a = 0; a < 3; a++) v[k][a] = (double)p[i].v[k].x[a] / (2.0 * p[i].v[k].w);
    double e1[3], e2[3], nrm[3];
    for (int a = 0; a < 3; a++) e1[a] = v[1][a] - v[0][a], e2[a] = v[2][a] - v[0][a];
    nrm[0] = e1[1] * e2[2] - e1[2] * e2[1];
    nrm[1] = e1[2] * e2[0] - e1[0] * e2[2];
    nrm[2] = e1[0] * e2[1] - e1[1] * e2[0];
    double nd = nrm[0] * d[0] + nrm[1] * d[1] + nrm[2] * d[2];
    if (fabs(nd) < 1e-15) continue;
    double t = (nrm[0] * (v[0][0] - o[0]) + nrm[1] * (v[0][1] - o[1]) + nrm[2] * (v[0][2] - o[2])) / nd;
    if (!(t > 0) || t >= best) continue;
    double q[3] = {o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]};
    int sgn = 0, in = 1;
    for (int k = 0; k < p[i].n && in; k++) {
      const double *a = v[k], *b = v[(k + 1) % p[i].n];
      double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, aq[3] = {q[0] - a[0], q[1] - a[1], q[2] - a[2]};
      double c[3] = {ab[1] * aq[2] - ab[2] * aq[1], ab[2] * aq[0] - ab[0] * aq[2], ab[0] * aq[1] - ab[1] * aq[0]};
      double s = c[0] * nrm[0] + c[1] * nrm[1] + c[2] * nrm[2];
      int sg = s > 0 ? 1 : s < 0 ? -1 : 0;
      if (sg && sgn && sg != sgn) in = 0;
      if (sg) sgn = sg;
    }
    if (in) best = t;
  }
  return best;
}

static double trilinear(const hoct_volume *v, const double p[3]) {
  int i[3];
  double f[3];
  for (int a = 0; a < 3; a++) {
    double x = p[a] < 0 ? 0 : p[a] > v->dims[a] - 1 ? (double)(v->dims[a] - 1) : p[a];
    i[a] = (int)x;
    if (i[a] > v->dims[a] - 2) i[a] = (int)v->dims[a] - 2;
    f[a] = x - i[a];
  }
  double r = 0;
  for (int c = 0; c < 8; c++) {
    double wgt = 1;
    for (int a = 0; a < 3; a++) wgt *= (c >> a & 1) ? f[a] : 1 - f[a];
    r += wgt * hoct_volume_get(v, i[0] + (c & 1), i[1] + (c >> 1 & 1), i[2] + (c >> 2 & 1));
  }
  return r;
}

static void test_sphere(void) {
  hoct_error err = {0};
  hoct_volume *vol = NULL;
  int64_t dims[3] = {25, 25, 25};
  REQUIRE_OK(hoct_phantom_sphere(dims, HOCT_FLOAT32, 6.3, &vol, &err), err);
  world w;
  world_make(vol, 16, 0, 1000, 1, &w); /* several bricks */
  CHECK(w.cut->count > 1);
  CHECK(w.npolys > 100);
  /* outside: faint red haze that thickens towards the sphere; inside: bright green that the
   * opaque blue sphere must hide completely */
  const double pts[6][5] = {{800, 1, 0, 0, 0.0}, {999, 1, 0, 0, 0.05}, {1000, 1, 0, 0, 0},
                            {1020, 0, 1, 0, 0}, {1021, 0, 1, 0, 0.9}, {1200, 0, 1, 0, 0.9}};
  double lo[3] = {0, 0, 0}, hi[3] = {24, 24, 24};
  const double views[][2] = {{30, 20}, {-100, 50}, {0, 0}, {200, -35}};
  for (size_t vi = 0; vi < sizeof views / sizeof views[0]; vi++) {
    hoct_scene sc;
    hoct_scene_init(&sc);
    sc.width = sc.height = 40;
    sc.camera.azimuth = views[vi][0], sc.camera.elevation = views[vi][1];
    sc.camera.distance = 2.2;
    sc.background[3] = 0;
    flat_material(&sc, 0, 0, 1);
    tf_set(&sc.tf, 6, pts);
    hoct_image *im = render(&w, &sc, 2);
    cam c;
    cam_make(&sc, lo, hi, &c);
    int bad = 0, total = 0, hits = 0, leaks = 0;
    double maxd = 0;
    for (int y = 0; y < sc.height; y++)
      for (int x = 0; x < sc.width; x++) {
        double o[3], d[3], t0, t1;
        cam_ray(&c, x, y, o, d);
        double C[3] = {0, 0, 0}, A = 0;
        if (ray_box(o, d, lo, hi, &t0, &t1)) {
          double th = hit_polygons(w.polys, w.npolys, o, d);
          double tend = th < t1 ? th : t1, step = 0.02;
          for (double t = t0 + step / 2; t < tend; t += step) {
            double p[3] = {o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]}, rgba[4];
            hoct_tf_eval(&sc.tf, 0, 1, trilinear(vol, p), rgba);
            double a = 1 - pow(1 - rgba[3], step);
            for (int k = 0; k < 3; k++) C[k] += (1 - A) * a * rgba[k];
            A += (1 - A) * a;
          }
          if (th < t1) {
            C[2] += 1 - A, A = 1;
            hits++;
          }
        }
        const float *px = im->rgba + 4 * (y * sc.width + x);
        double dmax = 0;
        for (int k = 0; k < 3; k++) {
          double dd = fabs(px[k] * px[3] - C[k]);
          if (dd > dmax) dmax = dd;
        }
        if (fabs(px[3] - A) > dmax) dmax = fabs(px[3] - A);
        if (dmax > 0.04) bad++;
        if (dmax > maxd) maxd = dmax;
        if (A == 1 && px[1] * px[3] > C[1] + 0.01) leaks++; /* green: inside, behind */
        total++;
      }
    /* the slices sample the haze at texel layers where the reference steps 0.02; pixels on
     * the sphere's outline may go either way (pixel centre on a polygon edge) */
    CHECKF(hits > 200, "view %g,%g: the ray caster hit the sphere on %d pixels", views[vi][0],
           views[vi][1], hits);
    CHECKF(leaks == 0, "view %g,%g: %d pixels show the inside through the surface",
           views[vi][0], views[vi][1], leaks);
    CHECKF(bad <= total / 100, "view %g,%g: %d of %d pixels differ from the ray caster by "
           "more than 0.04 (largest %.3f)", views[vi][0], views[vi][1], bad, total, maxd);
    if (getenv("HOCT_TEST_VERBOSE"))
      printf("sphere %g,%g: %d bad of %d, max %.4f, hits %d\n", views[vi][0], views[vi][1], bad,
             total, maxd, hits);
    hoct_image_free(im);
  }
  world_free(&w);
  hoct_volume_free(vol);
}

/* ---- 5. the same bytes for every thread count ---------------------------------------------- */

static void test_threads(void) {
  hoct_error err = {0};
  hoct_volume *vol = NULL;
  int64_t dims[3] = {29, 25, 21};
  REQUIRE_OK(hoct_phantom_shepp_logan(dims, HOCT_FLOAT32, &vol, &err), err);
  world w;
  world_make(vol, 8, 4, 1500, 0, &w);
  hoct_scene sc;
  hoct_scene_init(&sc);
  sc.width = 70, sc.height = 45; /* tiles that do not divide the image */
  hoct_tf_preset("ct-skin", &sc.tf, &err);
  sc.material.opacity = 0.6;
  sc.lights = 2;
  sc.light[1] = sc.light[0];
  sc.light[1].direction[0] = 1;
  hoct_image *ref = render(&w, &sc, 1);
  int nonzero = 0;
  for (int i = 0; i < sc.width * sc.height; i++) nonzero += ref->rgba[4 * i] > 0.01;
  CHECKF(nonzero > 100, "an almost empty image (%d pixels)", nonzero);
  for (int th = 2; th <= 7; th += 5) {
    hoct_image *im = render(&w, &sc, th);
    CHECKF(!memcmp(ref->rgba, im->rgba, sizeof(float) * 4 * (size_t)sc.width * sc.height) &&
           !memcmp(ref->depth, im->depth, sizeof(float) * (size_t)sc.width * sc.height),
           "%d threads give another image than one", th);
    hoct_image_free(im);
  }
  hoct_image_free(ref);
  world_free(&w);
  hoct_volume_free(vol);
}

/* ---- 6. scenes and transfer functions ------------------------------------------------------ */

static void expect_scene_error(const char *json, const char *want) {
  hoct_error err = {0};
  hoct_scene sc, before;
  hoct_scene_init(&sc);
  before = sc;
  hoct_status st = hoct_scene_parse(json, strlen(json), "s.json", NULL, &sc, &err);
  CHECKF(st != HOCT_OK, "accepted %s", json);
  CHECKF(strstr(err.msg, want) != NULL, "%s: message '%s' lacks '%s'", json, err.msg, want);
  CHECKF(!memcmp(&sc, &before, sizeof sc), "%s: the scene changed on failure", json);
}

static void test_scene(void) {
  hoct_error err = {0};
  hoct_scene sc;
  hoct_scene_init(&sc);
  REQUIRE_OK(hoct_scene_check(&sc, &err), err);
  const char *good = "{\"camera\": {\"azimuth\": 10, \"elevation\": -5, \"distance\": 2,"
                     " \"fov\": 40, \"projection\": \"orthographic\"},"
                     " \"image\": {\"width\": 64, \"height\": 32}, \"mode\": \"volume\","
                     " \"iso\": 12.5, \"transfer_function\": {\"points\": [[0, 0, 0, 0, 0],"
                     " [1, 1, 1, 1, 0.5]], \"unit_distance\": 2},"
                     " \"material\": {\"color\": [1, 0, 0], \"opacity\": 0.5},"
                     " \"lights\": [{\"direction\": [0, 1, 1]}, {\"direction\": [1, 0, 0],"
                     " \"intensity\": 0.5}], \"background\": [1, 1, 1, 0], \"normals\": \"flat\"}";
  REQUIRE_OK(hoct_scene_parse(good, strlen(good), "good.json", NULL, &sc, &err), err);
  CHECK(sc.width == 64 && sc.height == 32 && sc.mode == HOCT_RENDER_VOLUME);
  CHECK(sc.camera.projection == HOCT_ORTHOGRAPHIC && sc.camera.fov == 40);
  CHECK(sc.tf.count == 2 && sc.tf.unit_distance == 2 && sc.tf.scale == HOCT_TF_DATA);
  CHECK(sc.lights == 2 && sc.light[1].intensity == 0.5 && sc.normals == HOCT_NORMALS_FLAT);
  CHECK(sc.iso == 12.5 && sc.material.opacity == 0.5);
  expect_scene_error("{\"camera\": {\"fov\": 200}}", "camera.fov");
  expect_scene_error("{\"camera\": {\"azimut\": 20}}", "camera.azimut: unknown member");
  expect_scene_error("{\"camera\": {\"distance\": \"far\"}}", "camera.distance");
  expect_scene_error("{\"image\": {\"width\": 64}}", "image.height: missing");
  expect_scene_error("{\"image\": {\"width\": 0, \"height\": 10}}", "image.width");
  expect_scene_error("{\"image\": {\"width\": 100000, \"height\": 100000}}", "image.width");
  expect_scene_error("{\"mode\": \"xray\"}", "mode");
  expect_scene_error("{\"lights\": [{\"color\": [1, 1, 1]}]}", "lights[0].direction: missing");
  expect_scene_error("{\"lights\": []}", "lights");
  expect_scene_error("{\"material\": {\"opacity\": 2}}", "material.opacity");
  expect_scene_error("{\"background\": [0, 0, 0]}", "background");
  expect_scene_error("{\"frobnicate\": 1}", "frobnicate: unknown member");
  expect_scene_error("{\"transfer_function\": {\"points\": []}}", "no points");
  expect_scene_error("{\"transfer_function\": {}}", "transfer_function.points: missing");
  expect_scene_error("{\"transfer_function\": {\"points\": [[1, 0, 0, 0, 0], [0, 1, 1, 1, 1]]}}",
                     "out of order");
  expect_scene_error("{\"transfer_function\": {\"points\": [[0, 0, 0, 0]]}}",
                     "transfer_function.points[0]");
  expect_scene_error("{\"transfer_function\": \"ct-muscle\"}", "transfer_function");
  expect_scene_error("{\"camera\": ", "not valid JSON");
  /* presets and evaluation */
  const char *names[] = {"ct-skin", "ct-bone", "mri"};
  for (int i = 0; i < 3; i++) {
    hoct_tf tf;
    REQUIRE_OK(hoct_tf_preset(names[i], &tf, &err), err);
    REQUIRE_OK(hoct_tf_check(&tf, &err), err);
    double lo[4], hi[4];
    hoct_tf_eval(&tf, 0, 1000, 0, lo);
    hoct_tf_eval(&tf, 0, 1000, 1000, hi);
    CHECKF(lo[3] == 0 && hi[3] > 0, "%s: clear at the bottom, opaque at the top", names[i]);
  }
  hoct_tf tf;
  CHECK(hoct_tf_preset("nope", &tf, &err) == HOCT_ERR_ARG && strstr(err.msg, "ct-bone"));
  const double pts[3][5] = {{0, 0, 0, 0, 0}, {10, 1, 0.5, 0, 1}, {20, 0, 0, 1, 0.5}};
  tf_set(&tf, 3, pts);
  double c[4];
  hoct_tf_eval(&tf, 0, 1, 15, c);
  CHECK(fabs(c[0] - 0.5) < 1e-12 && fabs(c[1] - 0.25) < 1e-12 && fabs(c[2] - 0.5) < 1e-12 &&
        fabs(c[3] - 0.75) < 1e-12);
  hoct_tf_eval(&tf, 0, 1, -5, c);
  CHECK(c[3] == 0);
  hoct_tf_eval(&tf, 0, 1, 50, c);
  CHECK(c[3] == 0.5 && c[2] == 1);
  /* a ParaView colour map file */
  const char *path = hoct_test_path("pv.json");
  FILE *fp = fopen(path, "w");
  CHECK(fp != NULL);
  if (fp) {
    fputs("[{\"Name\": \"test\", \"ColorSpace\": \"RGB\", \"RGBPoints\": [-1, 0, 0, 1, 0, 1, 1, 1, "
          "1, 1, 0, 0], \"Points\": [-1, 0, 0.5, 0, 1, 1, 0.5, 0]}]", fp);
    fclose(fp);
    REQUIRE_OK(hoct_tf_read(path, &tf, &err), err);
    CHECK(tf.count == 3 && tf.scale == HOCT_TF_RANGE);
    hoct_tf_eval(&tf, 100, 300, 200, c); /* the middle of the data range: the middle point */
    CHECK(fabs(c[0] - 1) < 1e-12 && fabs(c[3] - 0.5) < 1e-12);
  }
  fp = fopen(path, "w");
  if (fp) {
    fputs("{\"RGBPoints\": [0, 0, 0, 1, 1, 1, 1, 1, 0.5, 1, 0, 0]}", fp);
    fclose(fp);
    CHECK(hoct_tf_read(path, &tf, &err) != HOCT_OK && strstr(err.msg, "out of order"));
  }
}

/* the table's range maxima (used to skip clear bricks and slices) against a plain scan */
static void test_tf_table(void) {
  hoct_error err = {0};
  hoct_tf tf;
  REQUIRE_OK(hoct_tf_preset("ct-skin", &tf, &err), err);
  render_tf_table *t = malloc(sizeof *t);
  CHECK(t != NULL);
  if (!t) return;
  render_tf_table_build(&tf, -100, 3000, t);
  uint64_t seed = 7;
  int bad = 0;
  for (int r = 0; r < 2000; r++) {
    double a = -300 + (double)(hoct_test_rand(&seed) % 3600), b = a + (double)(hoct_test_rand(&seed) % 900);
    float got = render_tf_table_max_alpha(t, a, b), want = 0;
    int i0 = (int)floor((a + 100) * t->scale), i1 = (int)ceil((b + 100) * t->scale);
    if (i0 < 0) i0 = 0;
    if (i1 > RENDER_TF_TABLE - 1) i1 = RENDER_TF_TABLE - 1;
    if (i0 > RENDER_TF_TABLE - 1) i0 = RENDER_TF_TABLE - 1;
    if (i1 < 0) i1 = 0;
    for (int i = i0; i <= i1; i++)
      if (t->rgba[i][3] > want) want = t->rgba[i][3];
    bad += got != want;
  }
  CHECKF(bad == 0, "%d of 2000 range maxima wrong", bad);
  free(t);
}

int main(void) {
  test_scene();
  test_tf_table();
  test_beer_lambert();
  test_depth_order();
  test_seams();
  test_sphere();
  test_threads();
  return hoct_test_done("render");
}
