/* bench_msurface: multiresolution surfaces, the paper's Fig. 5. For every shared scan at its
 * README isovalues, box foci (centred on the volume, the volume's proportions) sized so that
 * 35 % and 20 % of the full-resolution terminal surface nodes meet them; for each: polygons
 * (the terminal nodes' planes, the paper's count, then with the crack patches added) and the
 * mesh as written (after the global coplanar merge),
 * against full resolution, as ratios; the symmetric Hausdorff distance beside; the time.
 * No external peer does this; the paper's own figures (30 % and 53 % fewer polygons with 35 %
 * and 20 % of the nodes inside, CT skull) are printed beside as the reference.
 *
 * Usage: bench_msurface [--data DIR] [--u-surface E] [scan ...]   (Release build) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hoct.h"
#include "clock.h"
#include "hoct/cut.h"
#include "hoct/mesh.h"

static void die(const hoct_error *e) {
  fprintf(stderr, "bench_msurface: %s\n", e->msg);
  exit(1);
}

typedef struct job {
  const char *scan;
  double iso;
} job;
static const job jobs[] = {{"cthead", 600},  {"cthead", 1500}, {"tooth", 600},
                           {"tooth", 1000},  {"engine", 70},   {"engine", 190},
                           {"stent", 156},   {"stent", 656},   {NULL, 0}};

/* the centred box of relative size f (index units) */
static void box_of(const int64_t dims[3], double f, double b[6]) {
  for (int a = 0; a < 3; a++) {
    double c = 0.5 * (double)(dims[a] - 1), h = 0.5 * f * (double)(dims[a] - 1);
    b[a] = floor(c - h);
    b[a + 3] = ceil(c + h);
  }
}

/* share of the terminal surface nodes of s whose box meets b */
static double share(const hoct_hsurface *s, const double b[6]) {
  int64_t in = 0, all = 0;
  for (int l = 0; l <= hoct_hsurface_depth(s); l++)
    for (size_t i = 0; i < hoct_hsurface_count(s, l); i++) {
      int64_t c[3], lo[3], hi[3];
      hoct_surface_node n;
      hoct_hsurface_node(s, l, i, c, &n);
      hoct_hsurface_node_box(s, l, c, lo, hi);
      int meets = 1;
      for (int a = 0; a < 3; a++)
        if (0.5 * (double)hi[a] < b[a] || 0.5 * (double)lo[a] > b[a + 3]) meets = 0;
      in += meets;
      all++;
    }
  return all ? (double)in / (double)all : 0;
}

static hoct_xpolygon *polys_of(const hoct_hsurface *s, size_t *n) {
  hoct_error err;
  hoct_xpolygon *p;
  if (hoct_hsurface_polygons(s, NULL, &p, n, &err)) die(&err);
  return p;
}

static void mesh_counts(const hoct_xpolygon *p, size_t n, const hoct_volume *vol, size_t *polys,
                        size_t *tris) {
  hoct_error err;
  hoct_mesh_opts mo;
  hoct_mesh_opts_init(&mo);
  mo.vol = vol;
  hoct_mesh *m = NULL;
  if (hoct_mesh_build(p, n, NULL, 0, &mo, &m, &err)) die(&err);
  hoct_mesh_stats ms;
  if (hoct_mesh_check(m, &ms, &err)) die(&err);
  if (ms.boundary_off_box) {
    fprintf(stderr, "bench_msurface: the mesh is open (%zu edges)\n", ms.boundary_off_box);
    exit(1);
  }
  *polys = ms.polygons;
  *tris = ms.triangles;
  hoct_mesh_free(m);
}

int main(int argc, char **argv) {
  const char *data = getenv("HOCT_DATA_DIR");
  if (!data) data = "../shared/data";
  double us = 1;
  const char *only[8];
  int nonly = 0;
  for (int a = 1; a < argc; a++) {
    if (!strcmp(argv[a], "--data") && a + 1 < argc) data = argv[++a];
    else if (!strcmp(argv[a], "--u-surface") && a + 1 < argc) us = atof(argv[++a]);
    else if (nonly < 8) only[nonly++] = argv[a];
  }
  printf("bench_msurface: u = 0 trees, u_surface %g cells, default falloff (the box's largest "
         "side) and floor (1/64); planes = the terminal nodes' (the paper's count), polys = planes + "
         "crack patches; mesh = as written; fr = full resolution, mr = multiresolution; the paper "
         "(Fig. 5, CT skull): 30 %% fewer at 35 %% inside, 53 %% fewer at 20 %%\n", us);
  printf("%-7s %5s %6s | %8s %8s %6s %7s %8s %6s | %7s %7s %6s | %8s %8s %6s | %7s %7s %7s\n",
         "scan", "iso", "inside", "polys_fr", "planes", "fewer", "patches", "polys_mr", "fewer",
         "mesh_fr", "mesh_mr", "ratio", "tris_fr", "tris_mr", "ratio", "hd_vox", "max_err",
         "time_s");
  for (const job *j = jobs; j->scan; j++) {
    if (nonly) {
      int want = 0;
      for (int k = 0; k < nonly; k++) want |= !strcmp(only[k], j->scan);
      if (!want) continue;
    }
    char path[1024];
    snprintf(path, sizeof path, "%s/%s/%s.nhdr", data, j->scan, j->scan);
    hoct_error err;
    hoct_volume *v = NULL;
    if (hoct_volume_read(path, NULL, &v, &err)) {
      printf("%-7s skipped: %s\n", j->scan, err.msg);
      continue;
    }
    hoct_tree *t = NULL;
    hoct_build_opts bo;
    hoct_build_opts_init(&bo);
    if (hoct_tree_build(v, &bo, &t, &err)) die(&err);
    hoct_hsurface *full = NULL;
    if (hoct_hsurface_build(t, j->iso, NULL, &full, &err)) die(&err);
    hoct_surface_stats sf;
    hoct_hsurface_get_stats(full, &sf);
    size_t nf, mf_p, mf_t;
    hoct_xpolygon *pf = polys_of(full, &nf);
    mesh_counts(pf, nf, hoct_tree_volume(t), &mf_p, &mf_t);
    static const double targets[2] = {0.35, 0.20};
    for (int k = 0; k < 2; k++) {
      double lo = 0, hi = 1, b[6];
      for (int it = 0; it < 30; it++) { /* the share grows with the box */
        double mid = 0.5 * (lo + hi);
        box_of(v->dims, mid, b);
        if (share(full, b) < targets[k]) lo = mid;
        else hi = mid;
      }
      box_of(v->dims, hi, b);
      double in = share(full, b);
      hoct_msurface_opts o;
      hoct_msurface_opts_init(&o);
      o.focus.has_box = 1;
      memcpy(o.focus.box, b, sizeof b);
      o.u_surface = us;
      hoct_hsurface *m = NULL;
      double t0 = now();
      if (hoct_hsurface_build_focus(t, j->iso, &o, &m, NULL, &err)) die(&err);
      double secs = now() - t0;
      hoct_surface_stats sm;
      hoct_hsurface_get_stats(m, &sm);
      size_t nm, mm_p, mm_t;
      hoct_xpolygon *pm = polys_of(m, &nm);
      mesh_counts(pm, nm, hoct_tree_volume(t), &mm_p, &mm_t);
      double ab = 0, ba = 0;
      if (hoct_surface_hausdorff(pm, nm, pf, nf, 0.25, &ab, &ba, &err)) die(&err);
      int64_t polys_m = sm.polygons_after + sm.explicit_polygons;
      printf("%-7s %5g %5.1f%% | %8lld %8lld %5.1f%% %7lld %8lld %5.1f%% | %7zu %7zu %6.3f | "
             "%8zu %8zu %6.3f | %7.2f %7.2f %7.2f\n",
             j->scan, j->iso, 100 * in, (long long)sf.polygons_after, (long long)sm.polygons_after,
             100.0 * (1.0 - (double)sm.polygons_after / (double)sf.polygons_after),
             (long long)sm.explicit_polygons, (long long)polys_m,
             100.0 * (1.0 - (double)polys_m / (double)sf.polygons_after), mf_p, mm_p,
             (double)mm_p / (double)mf_p, mf_t, mm_t, (double)mm_t / (double)mf_t, fmax(ab, ba),
             sm.max_approx_error, secs);
      fflush(stdout);
      free(pm);
      hoct_hsurface_free(m);
    }
    free(pf);
    hoct_hsurface_free(full);
    hoct_tree_free(t);
    hoct_volume_free(v);
  }
  return 0;
}
