/* The renderer on a real scan (the shared tooth): the enamel surface inside the translucent
 * tooth, at full resolution and through 1 MiB and 256 KiB cuts. Asserts that the image
 * covers the tooth, that the surface shows, that coarser cuts stay close to the full
 * resolution one (PSNR) and lose more as the budget falls, and the same bytes on 1 and 3
 * threads. Skips when the scan is absent (fails under HOCT_REQUIRE_DATA=1). */
#include <math.h>
#include <string.h>
#include "testutil.h"

static hoct_image *render_cut(const hoct_tree *t, const hoct_hsurface *s, int64_t budget,
                              const hoct_scene *sc, int threads, int64_t *bytes) {
  hoct_error err = {0};
  hoct_cut_opts co;
  hoct_cut_opts_init(&co);
  co.brick = 32;
  co.budget = budget;
  if (!budget) co.u_context = 0;
  hoct_cut *cut = NULL;
  hoct_bricks *b = NULL;
  hoct_render_data *d = NULL;
  hoct_image *im = NULL;
  hoct_render_opts ro;
  hoct_render_opts_init(&ro);
  ro.threads = threads;
  REQUIRE_OK(hoct_cut_select(t, &co, &cut, &err), err);
  REQUIRE_OK(hoct_cut_build_bricks(t, cut, &b, &err), err);
  REQUIRE_OK(hoct_render_prepare(t, cut, b, s, &ro, &d, &err), err);
  REQUIRE_OK(hoct_render_cpu(d, sc, &ro, &im, NULL, &err), err);
  *bytes = cut->bytes;
  hoct_render_data_free(d);
  hoct_bricks_free(b);
  hoct_cut_free(cut);
  return im;
}

int main(void) {
  const char *path = hoct_test_data("tooth/tooth.nhdr");
  if (!path) {
    printf("tooth/tooth.nhdr absent: skipped\n");
    return hoct_test_failures ? 1 : 77;
  }
  hoct_error err = {0};
  hoct_volume *vol = NULL;
  hoct_tree *t = NULL;
  hoct_hsurface *s = NULL;
  REQUIRE_OK(hoct_volume_read(path, NULL, &vol, &err), err);
  REQUIRE_OK(hoct_tree_build(vol, NULL, &t, &err), err);
  hoct_volume_free(vol);
  REQUIRE_OK(hoct_hsurface_build(t, 1000, NULL, &s, &err), err);
  hoct_scene sc;
  hoct_scene_init(&sc);
  sc.width = sc.height = 64;
  sc.iso = 1000;
  sc.background[3] = 0;
  REQUIRE_OK(hoct_tf_preset("ct-skin", &sc.tf, &err), err);
  int64_t bytes[3];
  hoct_image *full = render_cut(t, s, 0, &sc, 3, &bytes[0]);
  hoct_image *mid = render_cut(t, s, 1 << 20, &sc, 1, &bytes[1]);
  hoct_image *low = render_cut(t, s, 256 << 10, &sc, 1, &bytes[2]);
  hoct_image *full1 = render_cut(t, s, 0, &sc, 1, &bytes[0]);
  CHECK(!memcmp(full->rgba, full1->rgba, sizeof(float) * 4 * 64 * 64));
  int covered = 0, surface = 0;
  for (int i = 0; i < 64 * 64; i++) {
    covered += full->rgba[4 * i + 3] > 0.05;
    /* the ivory enamel shows where the surface is the first thing hit */
    surface += isfinite(full->depth[i]) && full->rgba[4 * i + 2] > 0.5;
  }
  CHECKF(covered > 300, "the tooth covers %d pixels", covered);
  CHECKF(surface > 100, "the enamel shows on %d pixels", surface);
  double p1 = hoct_image_psnr(full, mid), p2 = hoct_image_psnr(full, low);
  printf("tooth: full %lld bytes; 1 MiB cut %lld bytes %.2f dB; 256 KiB cut %lld bytes %.2f dB\n",
         (long long)bytes[0], (long long)bytes[1], p1, (long long)bytes[2], p2);
  CHECKF(bytes[1] <= 1 << 20 && bytes[2] <= 256 << 10, "budgets not kept");
  CHECKF(p1 > 25, "1 MiB against full resolution: %.2f dB", p1);
  CHECKF(p2 > 18 && p2 <= p1, "256 KiB: %.2f dB (1 MiB %.2f)", p2, p1);
  hoct_image_free(full);
  hoct_image_free(full1);
  hoct_image_free(mid);
  hoct_image_free(low);
  hoct_hsurface_free(s);
  hoct_tree_free(t);
  return hoct_test_done("render_scan");
}
