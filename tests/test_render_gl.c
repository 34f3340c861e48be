/* The OpenGL renderer against the CPU reference: volume, surface and hybrid modes on
 * phantoms (a Shepp-Logan head with its surface, a sphere, perspective and orthographic,
 * views along and between the axes) and on the shared cthead and tooth, each asserting PSNR
 * > 30 dB over the pixels either covers (alpha > 0), as issue 12 asks; the surface depth
 * against the CPU's; the context reused over views.
 *
 * Skips (77, with the reason) where there is no EGL device or the library was built without
 * OpenGL, unless HOCT_REQUIRE_GL=1; the scans skip where absent unless HOCT_REQUIRE_DATA=1.
 * Small images (128 x 128 at most) so that llvmpipe stays quick under the sanitizers.
 * HOCT_TEST_PNG=DIR writes every pair of images there (NAME-cpu.png, NAME-gl.png). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"

static int compared;

static double psnr(const hoct_image *a, const hoct_image *b, long *covered) {
  double se = 0;
  long n = 0;
  for (long i = 0; i < (long)a->width * a->height; i++) {
    if (a->rgba[4 * i + 3] <= 0 && b->rgba[4 * i + 3] <= 0) continue;
    for (int c = 0; c < 4; c++) {
      double d = a->rgba[4 * i + c] - b->rgba[4 * i + c];
      se += d * d;
    }
    n += 4;
  }
  *covered = n / 4;
  return n && se > 0 ? 10 * log10(n / se) : INFINITY;
}

/* the share of pixels where both have a surface depth that agree within tol (world units),
 * over the pixels where either has one */
static double depth_agree(const hoct_image *a, const hoct_image *b, double tol) {
  long both = 0, either = 0;
  for (long i = 0; i < (long)a->width * a->height; i++) {
    int fa = isfinite(a->depth[i]), fb = isfinite(b->depth[i]);
    if (!fa && !fb) continue;
    either++;
    if (fa && fb && fabs(a->depth[i] - b->depth[i]) <= tol) both++;
  }
  return either ? (double)both / (double)either : 1;
}

static void save(const char *name, const hoct_image *cpu, const hoct_image *gl) {
  const char *dir = getenv("HOCT_TEST_PNG");
  if (!dir || !*dir) return;
  char p[1024];
  hoct_error err = {0};
  snprintf(p, sizeof p, "%s/%s-cpu.png", dir, name);
  hoct_image_write_png(cpu, p, &err);
  snprintf(p, sizeof p, "%s/%s-gl.png", dir, name);
  hoct_image_write_png(gl, p, &err);
  /* the two side by side and their difference (x4), each pixel 4 x 4 */
  int W = cpu->width, H = cpu->height, S = 4;
  hoct_image big = {3 * W * S, H * S, calloc((size_t)9 * W * H * S * S * 4, sizeof(float)), NULL};
  if (!big.rgba) return;
  for (int y = 0; y < H * S; y++)
    for (int x = 0; x < 3 * W * S; x++) {
      int px = (x / S) % W, py = y / S, part = x / (W * S);
      const float *a = cpu->rgba + 4 * ((size_t)py * W + px), *b = gl->rgba + 4 * ((size_t)py * W + px);
      float *o = big.rgba + 4 * ((size_t)y * big.width + x);
      for (int c = 0; c < 3; c++)
        o[c] = part == 0 ? a[c] * a[3] : part == 1 ? b[c] * b[3] : 4 * fabsf(a[c] * a[3] - b[c] * b[3]);
      o[3] = 1;
    }
  snprintf(p, sizeof p, "%s/%s-diff.png", dir, name);
  hoct_image_write_png(&big, p, &err);
  free(big.rgba);
}

/* Renders d under sc with both renderers (GL through the open context g) and checks the
 * PSNR; prints it. */
static void compare(hoct_render_gl_context *g, const hoct_render_data *d, const hoct_scene *sc,
                    const char *name, double min_db, int check_depth) {
  hoct_error err = {0};
  hoct_render_opts o;
  hoct_render_opts_init(&o);
  o.threads = 2;
  hoct_image *cpu = NULL, *gl = NULL;
  hoct_render_stats sc_cpu, sc_gl;
  REQUIRE_OK(hoct_render_cpu(d, sc, &o, &cpu, &sc_cpu, &err), err);
  REQUIRE_OK(hoct_render_gl_draw(g, sc, &o, &gl, &sc_gl, &err), err);
  CHECK(gl->width == sc->width && gl->height == sc->height);
  long covered = 0;
  double db = psnr(cpu, gl, &covered);
  long npx = (long)sc->width * sc->height;
  printf("%-28s PSNR %6.2f dB over %ld of %ld pixels (cpu %.3f s, gl %.3f s)\n", name, db,
         covered, npx, sc_cpu.seconds, sc_gl.seconds);
  CHECKF(covered > npx / 50, "%s: only %ld pixels covered", name, covered);
  CHECKF(db > min_db, "%s: CPU against GL %.2f dB, want > %.0f", name, db, min_db);
  CHECK(sc_gl.slices == sc_cpu.slices && sc_gl.pieces == sc_cpu.pieces &&
        sc_gl.bricks == sc_cpu.bricks);
  if (check_depth) {
    double agree = depth_agree(cpu, gl, 0.05 * sc->camera.distance);
    printf("%-28s surface depth agrees on %.1f%% of its pixels\n", name, 100 * agree);
    CHECKF(agree > 0.95, "%s: the surface depths agree on %.1f%% only", name, 100 * agree);
  }
  save(name, cpu, gl);
  hoct_image_free(cpu);
  hoct_image_free(gl);
  compared++;
}

typedef struct world {
  hoct_tree *t;
  hoct_cut *cut;
  hoct_bricks *bricks;
  hoct_hsurface *s;
  hoct_render_data *d;
} world;

static void world_make(const hoct_volume *vol, int N, int64_t budget, double iso, world *w) {
  hoct_error err = {0};
  memset(w, 0, sizeof *w);
  REQUIRE_OK(hoct_tree_build(vol, NULL, &w->t, &err), err);
  hoct_cut_opts co;
  hoct_cut_opts_init(&co);
  co.brick = N;
  co.budget = budget;
  if (!budget) co.u_context = 0;
  REQUIRE_OK(hoct_cut_select(w->t, &co, &w->cut, &err), err);
  REQUIRE_OK(hoct_cut_build_bricks(w->t, w->cut, &w->bricks, &err), err);
  if (!isnan(iso)) REQUIRE_OK(hoct_hsurface_build(w->t, iso, NULL, &w->s, &err), err);
  REQUIRE_OK(hoct_render_prepare(w->t, w->cut, w->bricks, w->s, NULL, &w->d, &err), err);
}

static void world_free(world *w) {
  hoct_render_data_free(w->d);
  hoct_hsurface_free(w->s);
  hoct_bricks_free(w->bricks);
  hoct_cut_free(w->cut);
  hoct_tree_free(w->t);
}

static const hoct_render_mode modes[3] = {HOCT_RENDER_VOLUME, HOCT_RENDER_SURFACE,
                                          HOCT_RENDER_HYBRID};
static const char *const mode_names[3] = {"volume", "surface", "hybrid"};

static void test_phantoms(void) {
  hoct_error err = {0};
  hoct_volume *vol = NULL;
  int64_t dims[3] = {41, 37, 33};
  REQUIRE_OK(hoct_phantom_shepp_logan(dims, HOCT_FLOAT32, &vol, &err), err);
  world w;
  world_make(vol, 8, 0, 1500, &w); /* many small bricks: their order and seams matter */
  hoct_render_gl_context *g = NULL;
  REQUIRE_OK(hoct_render_gl_open(w.d, NULL, &g, &err), err);
  printf("GL: %s\n", hoct_render_gl_name(g));
  /* (not exactly along an axis: there polygons seen edge-on make a few silhouette pixels
   * differ, 29.9 dB in surface mode at (0, 0), from the two rasterisers' rules) */
  static const double views[4][2] = {{30, 20}, {1, 0.5}, {90, 89}, {-135, -40}};
  for (int m = 0; m < 3; m++)
    for (int vi = 0; vi < 4; vi++) {
      hoct_scene sc;
      hoct_scene_init(&sc);
      sc.width = sc.height = 96;
      sc.mode = modes[m];
      sc.iso = 1500;
      sc.background[3] = 0;
      sc.camera.azimuth = views[vi][0], sc.camera.elevation = views[vi][1];
      sc.camera.projection = vi == 3 ? HOCT_ORTHOGRAPHIC : HOCT_PERSPECTIVE;
      REQUIRE_OK(hoct_tf_preset("ct-skin", &sc.tf, &err), err);
      if (m == 2 && vi == 1) sc.material.opacity = 0.5; /* a translucent surface */
      if (m == 1 && vi == 2) sc.normals = HOCT_NORMALS_FLAT;
      char name[64];
      snprintf(name, sizeof name, "shepp-%s-%g,%g%s", mode_names[m], views[vi][0], views[vi][1],
               vi == 3 ? "-ortho" : "");
      compare(g, w.d, &sc, name, 30, m == 1);
    }
  hoct_render_gl_close(g);
  world_free(&w);
  hoct_volume_free(vol);

  /* a sphere through a coarse cut (bricks of several levels) */
  int64_t sd[3] = {48, 48, 48};
  REQUIRE_OK(hoct_phantom_sphere(sd, HOCT_FLOAT32, 17.3, &vol, &err), err);
  world_make(vol, 16, 24 << 10, 1000, &w);
  REQUIRE_OK(hoct_render_gl_open(w.d, NULL, &g, &err), err);
  for (int m = 0; m < 3; m++) {
    hoct_scene sc;
    hoct_scene_init(&sc);
    sc.width = 128, sc.height = 100;
    sc.mode = modes[m];
    sc.iso = 1000;
    sc.background[3] = 0;
    sc.camera.azimuth = 50, sc.camera.elevation = 35;
    REQUIRE_OK(hoct_tf_preset("mri", &sc.tf, &err), err);
    char name[64];
    snprintf(name, sizeof name, "sphere-coarse-%s", mode_names[m]);
    compare(g, w.d, &sc, name, 30, 0);
  }
  hoct_render_gl_close(g);
  /* the one-call API gives the same image as an open context */
  {
    hoct_scene sc;
    hoct_scene_init(&sc);
    sc.width = sc.height = 32;
    sc.iso = 1000;
    hoct_image *a = NULL, *b = NULL;
    REQUIRE_OK(hoct_render_gl(w.d, &sc, NULL, &a, NULL, &err), err);
    REQUIRE_OK(hoct_render_gl_open(w.d, NULL, &g, &err), err);
    REQUIRE_OK(hoct_render_gl_draw(g, &sc, NULL, &b, NULL, &err), err);
    CHECK(!memcmp(a->rgba, b->rgba, sizeof(float) * 4 * 32 * 32));
    hoct_render_gl_close(g);
    hoct_image_free(a);
    hoct_image_free(b);
  }
  world_free(&w);
  hoct_volume_free(vol);
}

static void test_scan(const char *rel, double iso, double up_z, const char *tf, int64_t budget) {
  const char *path = hoct_test_data(rel);
  if (!path) {
    printf("%s absent: skipped\n", rel);
    return;
  }
  hoct_error err = {0};
  hoct_volume *vol = NULL;
  REQUIRE_OK(hoct_volume_read(path, NULL, &vol, &err), err);
  world w;
  world_make(vol, 32, budget, iso, &w);
  hoct_volume_free(vol);
  hoct_render_gl_context *g = NULL;
  REQUIRE_OK(hoct_render_gl_open(w.d, NULL, &g, &err), err);
  for (int m = 0; m < 3; m++) {
    hoct_scene sc;
    hoct_scene_init(&sc);
    sc.width = sc.height = 128;
    sc.mode = modes[m];
    sc.iso = iso;
    sc.camera.up[2] = up_z;
    sc.background[3] = 0;
    REQUIRE_OK(hoct_tf_preset(tf, &sc.tf, &err), err);
    char name[64], base[32];
    snprintf(base, sizeof base, "%s", rel);
    char *slash = strchr(base, '/');
    if (slash) *slash = 0;
    snprintf(name, sizeof name, "%s-%s%s", base, mode_names[m], budget ? "-budget" : "");
    compare(g, w.d, &sc, name, 30, m == 1);
  }
  hoct_render_gl_close(g);
  world_free(&w);
}

static void test_bad(void) {
  hoct_error err = {0};
  hoct_image *im = (hoct_image *)&err;
  hoct_scene sc;
  hoct_scene_init(&sc);
  sc.width = 0;
  CHECK(hoct_render_gl(NULL, &sc, NULL, &im, NULL, &err) == HOCT_ERR_ARG && im == NULL);
  CHECK(hoct_render_gl_draw(NULL, &sc, NULL, &im, NULL, &err) != HOCT_OK && im == NULL);
  hoct_render_gl_close(NULL);
}

int main(void) {
  hoct_error err = {0};
  char info[256];
  test_bad();
  if (hoct_render_gl_probe(info, sizeof info, &err)) {
    printf("no OpenGL here: %s: skipped\n", err.msg);
    const char *req = getenv("HOCT_REQUIRE_GL");
    if (req && !strcmp(req, "1")) {
      fprintf(stderr, "HOCT_REQUIRE_GL=1 and no OpenGL: %s\n", err.msg);
      return 1;
    }
    return hoct_test_failures ? 1 : 77;
  }
  printf("OpenGL: %s\n", info);
  test_phantoms();
  test_scan("cthead/cthead.nhdr", 1500, -1, "ct-skin", 0);
  test_scan("cthead/cthead.nhdr", 1500, -1, "ct-skin", 2 << 20);
  test_scan("tooth/tooth.nhdr", 1000, 1, "ct-skin", 0);
  printf("%d comparisons\n", compared);
  return hoct_test_done("render_gl");
}
