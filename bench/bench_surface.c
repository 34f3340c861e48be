/* bench_surface: the surface stage on every shared scan at its isovalues, against VTK's
 * vtkFlyingEdges3D measured in the same run (../shared/bench/peers/vtk_iso.py).
 *
 * For each scan, isovalue and u: the tree is built and saved, then loaded (untimed: the
 * benchmark starts from a loaded .hoct without surface sections, as a user with a new
 * isovalue does), and timed: extraction (full resolution, min/max culling) with the leaf
 * level's lossless merge done on the way, the merge of the levels above, and the mesh (polygons rebuilt a window at a time, global coplanar merge,
 * triangulation: hoct_mesh_build_hsurface). Counts: facets as
 * extracted (DiscMC patches), terminal surface nodes before/after merging, mesh polygons and
 * triangles. VTK: flying edges (2 TBB threads, warm heap) time and triangle count. Printed
 * as Markdown plus one RESULT line per row. hoct runs on BENCH_THREADS (2) threads
 * (extraction, merge, polygons and mesh all threaded), and once on one thread for the
 * speed-up; the adaptive table times the same pipeline from a u = 16, q = 0 tree. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include "hoct.h"
#include "clock.h"

#define BENCH_THREADS 2

typedef struct { const char *scan; double iso; } job;
static const job jobs[] = {{"cthead", 600},  {"cthead", 1500}, {"tooth", 600},
                           {"tooth", 1000},  {"engine", 70},   {"engine", 190},
                           {"stent", 156},   {"stent", 656},   {NULL, 0}};

/* flying edges time (s) and triangles from the peer script; 0 when it could not run */
static int vtk_fe(const char *peers, const char *nhdr, double iso, double *sec, long *tris) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd,
           "/usr/bin/python3 %s/vtk_iso.py %s %g --runs 5 --threads 2 --heap warm "
           "--no-decimate --no-error 2>/dev/null", peers, nhdr, iso);
  FILE *p = popen(cmd, "r");
  if (!p) return 0;
  char line[4096];
  int ok = 0;
  while (fgets(line, sizeof line, p)) {
    if (strncmp(line, "RESULT", 6) || !strstr(line, "filter=flying_edges")) continue;
    const char *t = strstr(line, " tris="), *s = strstr(line, " sec=");
    if (t && s) {
      *tris = atol(t + 6);
      *sec = atof(s + 5);
      ok = 1;
    }
  }
  pclose(p);
  return ok;
}

/* vtkQuadricDecimation of the flying-edges mesh at several target reductions, with the peer's
 * sampled Hausdorff distance (voxels): the smallest triangle count whose distance is within
 * hd. Returns 0 when no reduction qualifies or the peer could not run. */
static int vtk_quadric_at(const char *peers, const char *nhdr, double iso, double hd,
                          long *tris, double *got_hd, double *reduction) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd,
           "/usr/bin/python3 %s/vtk_iso.py %s %g --runs 1 --threads 2 --heap warm "
           "--reductions 0.3,0.5,0.7,0.8,0.9,0.95,0.98 2>/dev/null", peers, nhdr, iso);
  FILE *p = popen(cmd, "r");
  if (!p) return 0;
  char line[4096];
  int ok = 0;
  *tris = 0;
  while (fgets(line, sizeof line, p)) {
    if (strncmp(line, "RESULT", 6) || !strstr(line, "op=decimate") ||
        !strstr(line, "filter=quadric"))
      continue;
    const char *t = strstr(line, " tris="), *h = strstr(line, " hausdorff_vox="),
               *r = strstr(line, " target_reduction=");
    if (!t || !h || !r) continue;
    long n = atol(t + 6);
    double d = atof(h + 15);
    if (d <= hd && (!ok || n < *tris)) {
      *tris = n;
      *got_hd = d;
      *reduction = atof(r + 18);
      ok = 1;
    }
  }
  pclose(p);
  return ok;
}

/* Lower bounds that hold for ANY exact mesh of this surface (every triangle on the surface,
 * closed where the surface is, no T-junction gaps), from the mesh itself:
 * - polygons: one at least per maximal edge-connected region of one oriented plane;
 * - triangles: a vertex where three or more regions meet (three oriented planes among its
 *   triangles) is a vertex of every conforming triangulation, and so is a point on the
 *   volume's border where the border passes from one plane to another. A triangle mesh
 *   whose boundary is closed loops has F = 2 V_interior + V_border - 2 chi triangles, chi
 *   being the surface's Euler characteristic, so F >= 2 V3 + B2 - 2 chi with V3, B2 the
 *   interior and border vertices so counted.
 * Returns 0 when the mesh has free triangles (no plane) or memory runs out. */
typedef struct { int64_t d; int dir, sign; } bplane;
static int bplane_eq(bplane a, bplane b) { return a.d == b.d && a.dir == b.dir && a.sign == b.sign; }
static size_t uf_find(size_t *uf, size_t x) {
  while (uf[x] != x) x = uf[x] = uf[uf[x]];
  return x;
}
static int exact_bounds(const hoct_mesh *m, size_t *min_polys, long *min_tris) {
  size_t nt = m->ntris, nv = m->nverts, cap = 1;
  for (size_t p = 0; p < m->npolys; p++)
    if (m->poly_free[p]) return 0;
  while (cap < 4 * nt) cap <<= 1;
  uint64_t *key = calloc(cap, sizeof *key);
  size_t *first = malloc(cap * sizeof *first), *uf = malloc((nt + 1) * sizeof *uf);
  uint8_t *uses = calloc(cap, 1), *np = calloc(nv + 1, 1), *border = calloc(nv + 1, 1);
  bplane(*vp)[2] = malloc((nv + 1) * sizeof *vp);
  int ok = key && first && uf && uses && np && border && vp;
  size_t edges = 0;
  for (size_t t = 0; ok && t < nt; t++) {
    uf[t] = t;
    const hoct_plane *pl = &m->poly_plane[m->tri_poly[t]];
    bplane b = {pl->d, pl->dir, pl->sign};
    for (int c = 0; c < 3; c++) {
      uint32_t v = m->tris[t][c], w = m->tris[t][(c + 1) % 3];
      if (np[v] < 3) { /* the distinct planes at v, up to three */
        int seen = 0;
        for (int i = 0; i < np[v]; i++) seen |= bplane_eq(vp[v][i], b);
        if (!seen && np[v] < 2) vp[v][np[v]] = b;
        if (!seen) np[v]++;
      }
      uint64_t k = v < w ? (uint64_t)v << 32 | w : (uint64_t)w << 32 | v;
      size_t h = (size_t)((k * 0x9E3779B97F4A7C15ull) >> 20) & (cap - 1);
      while (key[h] && key[h] != k + 1) h = (h + 1) & (cap - 1);
      if (!key[h]) key[h] = k + 1, first[h] = t, edges++;
      else { /* the second triangle of the edge: one region when on the same plane */
        const hoct_plane *q = &m->poly_plane[m->tri_poly[first[h]]];
        if (!hoct_plane_cmp(pl, q)) uf[uf_find(uf, t)] = uf_find(uf, first[h]);
      }
      if (uses[h] < 2) uses[h]++;
    }
  }
  for (size_t h = 0; ok && h < cap; h++)
    if (key[h] && uses[h] == 1) border[(key[h] - 1) >> 32] = border[(uint32_t)(key[h] - 1)] = 1;
  if (ok) {
    size_t regions = 0, v3 = 0, b2 = 0;
    for (size_t t = 0; t < nt; t++) regions += uf_find(uf, t) == t;
    for (size_t v = 0; v < nv; v++) {
      if (border[v]) b2 += np[v] >= 2;
      else v3 += np[v] >= 3;
    }
    long chi = (long)nv - (long)edges + (long)nt;
    *min_polys = regions;
    *min_tris = 2 * (long)v3 + (long)b2 - 2 * chi;
  }
  free(key), free(first), free(uf), free(uses), free(np), free(border), free(vp);
  return ok;
}

int main(int argc, char **argv) {
  const char *data = getenv("HOCT_DATA_DIR");
  if (argc > 1 && argv[1][0] == '-') {
    printf("usage: bench_surface [DATA_DIR]   (default $HOCT_DATA_DIR or ../shared/data)\n");
    return strcmp(argv[1], "--help") && strcmp(argv[1], "-h") ? 2 : 0;
  }
  if (argc > 1) data = argv[1];
  if (!data) data = "../shared/data";
  char peers[1024];
  snprintf(peers, sizeof peers, "%s/../bench/peers", data);
  static const double us[] = {0, 4, 16};
  const char *tmp = "/tmp/bench_surface.hoct";
  printf("# bench_surface: hoct surface stage (%d threads) vs VTK flying edges (2 threads)\n\n",
         BENCH_THREADS);
  printf("| scan | iso | u | extract + leaf merge ms | merge above ms | polygons + mesh ms | total ms | one thread "
         "ms | speed-up | FE ms | (extract + merge)/FE | total/FE | cells | of all cells | nodes "
         "after merge | node rate | polygon rate | mesh polygons | triangles | FE triangles | "
         "polygons/FE | triangles/FE | any exact mesh: polygons/FE >= | triangles/FE >= | extract + "
         "merge, warm ms | warm/FE |\n");
  printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
         "---|---|---|---|\n");
  const char *last = "";
  hoct_volume *vol = NULL;
  double fe_sec = 0, fe_of[sizeof jobs / sizeof jobs[0]] = {0};
  long fe_tris = 0;
  int rc = 0;
  for (int jb = 0; jobs[jb].scan; jb++) {
    char path[1200];
    snprintf(path, sizeof path, "%s/%s/%s.nhdr", data, jobs[jb].scan, jobs[jb].scan);
    hoct_error err;
    if (strcmp(last, jobs[jb].scan)) {
      hoct_volume_free(vol);
      vol = NULL;
      if (hoct_volume_read(path, NULL, &vol, &err)) {
        printf("| %s | skipped: %s |\n", jobs[jb].scan, err.msg);
        continue;
      }
      last = jobs[jb].scan;
    }
    if (!vtk_fe(peers, path, jobs[jb].iso, &fe_sec, &fe_tris)) fe_sec = 0, fe_tris = 0;
    fe_of[jb] = fe_sec;
    double ncells = (double)(vol->dims[0] - 1) * (double)(vol->dims[1] - 1) * (double)(vol->dims[2] - 1);
    for (int ui = 0; ui < 3; ui++) {
      hoct_build_opts bo;
      hoct_build_opts_init(&bo);
      bo.u = us[ui];
      hoct_tree *t = NULL, *lt = NULL;
      if (hoct_tree_build(vol, &bo, &t, &err) || hoct_tree_save(t, tmp, &err) ||
          hoct_tree_load(tmp, &lt, &err)) {
        printf("| %s | %g | %g | FAILED: %s |\n", jobs[jb].scan, jobs[jb].iso, us[ui], err.msg);
        hoct_tree_free(t);
        rc = 1;
        continue;
      }
      hoct_tree_free(t);
      hoct_hsurface *s = NULL;
      hoct_mesh *m = NULL;
      /* one thread first (the reference for the speed-up), then the timed 2-thread run */
      double one = 0;
      hoct_hsurface_forget_merges(); /* cold: no group decided before (a new isovalue) */
      {
        hoct_hsurface *s1 = NULL;
        hoct_mesh *m1 = NULL;
        double a = now();
        hoct_status st1 = hoct_hsurface_build(lt, jobs[jb].iso, NULL, &s1, &err);
        if (!st1) st1 = hoct_mesh_build_hsurface(s1, NULL, &m1, &err);
        one = st1 ? 0 : now() - a;
        hoct_mesh_free(m1);
        hoct_hsurface_free(s1);
      }
      hoct_mesh_opts mo;
      hoct_mesh_opts_init(&mo);
      mo.threads = BENCH_THREADS;
      hoct_surface_opts so;
      hoct_surface_opts_init(&so);
      so.threads = BENCH_THREADS;
      /* a build that merges, as the CLI does: the leaf level merges during extraction, the
       * levels above after it (the encoding's own clock splits the two) */
      hoct_hsurface_forget_merges();
      double t0 = now();
      hoct_status st = hoct_hsurface_build(lt, jobs[jb].iso, &so, &s, &err);
      double t2 = now(), t1 = t0;
      if (!st) {
        hoct_surface_stats ts;
        hoct_hsurface_get_stats(s, &ts);
        t1 = t0 + ts.seconds_extract;
      }
      if (!st) st = hoct_mesh_build_hsurface(s, &mo, &m, &err);
      double t3 = now();
      if (st) {
        printf("| %s | %g | %g | FAILED: %s |\n", jobs[jb].scan, jobs[jb].iso, us[ui], err.msg);
        rc = 1;
      } else {
        hoct_surface_stats ss;
        hoct_hsurface_get_stats(s, &ss);
        double tot = t3 - t0, em = t2 - t0;
        size_t lb_polys = 0;
        long lb_tris = 0;
        int lb = exact_bounds(m, &lb_polys, &lb_tris);
        /* warm: the merges the scan's other isovalue decided remembered (a user's second
         * isovalue), extraction and merge only */
        double warm = 0;
        {
          double other = jobs[jb ^ 1].iso;
          hoct_hsurface *w = NULL;
          hoct_hsurface_forget_merges();
          if (!hoct_hsurface_build(lt, other, &so, &w, &err)) {
            hoct_hsurface_free(w);
            w = NULL;
            double a = now();
            if (!hoct_hsurface_build(lt, jobs[jb].iso, &so, &w, &err))
              warm = now() - a;
          }
          hoct_hsurface_free(w);
        }
        printf("| %s | %g | %g | %.1f | %.1f | %.1f | %.1f | %.1f | %.1fx | %.2f | %.1f | %.1f | "
               "%lld | %.1f %% | %lld | %.1f %% | %.1f %% | %zu | %zu | %ld | %.3f | %.3f | %.3f | %.3f | "
               "%.1f | %.1f |\n",
               jobs[jb].scan, jobs[jb].iso, us[ui], 1e3 * (t1 - t0), 1e3 * (t2 - t1),
               1e3 * (t3 - t2), 1e3 * tot, 1e3 * one, tot > 0 ? one / tot : 0, 1e3 * fe_sec,
               fe_sec > 0 ? em / fe_sec : 0, fe_sec > 0 ? tot / fe_sec : 0,
               (long long)ss.total_before, 100.0 * (double)ss.total_before / (double)ncells,
               (long long)ss.total_after, 100 * ss.rate_nodes, 100 * ss.rate_polygons, m->npolys,
               m->ntris, fe_tris, fe_tris ? (double)m->npolys / (double)fe_tris : 0,
               fe_tris ? (double)m->ntris / (double)fe_tris : 0,
               lb && fe_tris ? (double)lb_polys / (double)fe_tris : 0,
               lb && fe_tris ? (double)lb_tris / (double)fe_tris : 0, 1e3 * warm,
               fe_sec > 0 ? warm / fe_sec : 0);
        printf("RESULT tool=hoct bench=surface scan=%s iso=%g u=%g threads=%d extract_sec=%.6f "
               "merge_sec=%.6f mesh_sec=%.6f total_sec=%.6f one_thread_sec=%.6f fe_sec=%.6f "
               "cells=%lld nodes_after=%lld rate_nodes=%.4f rate_polygons=%.4f "
               "mesh_polygons=%zu triangles=%zu fe_triangles=%ld min_polygons=%zu min_triangles=%ld "
               "warm_extract_merge_sec=%.6f\n",
               jobs[jb].scan, jobs[jb].iso, us[ui], BENCH_THREADS, t1 - t0, t2 - t1, t3 - t2,
               tot, one, fe_sec, (long long)ss.total_before, (long long)ss.total_after,
               ss.rate_nodes, ss.rate_polygons, m->npolys, m->ntris, fe_tris, lb_polys, lb_tris,
               warm);
      }
      fflush(stdout);
      hoct_mesh_free(m);
      hoct_hsurface_free(s);
      hoct_tree_free(lt);
    }
  }
  /* The adaptive extraction (trees built with all of u = 16 given to the octree, q = 0):
   * its mesh against the full-resolution one, and VTK's quadric decimation of flying edges
   * at the same Hausdorff distance. */
  printf("\n| scan | iso | adaptive extract + leaf merge ms | merge above ms | polygons + mesh ms | total ms | FE ms "
         "| (extract + merge)/FE | total/FE | adaptive triangles (u = 16, q = 0) | crack patches "
         "| Hausdorff to full resolution (vox) | quadric decimation triangles at <= that distance "
         "| its distance | adaptive / quadric |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  last = "";
  for (int jb = 0; jobs[jb].scan; jb++) {
    char path[1200];
    snprintf(path, sizeof path, "%s/%s/%s.nhdr", data, jobs[jb].scan, jobs[jb].scan);
    hoct_error err;
    if (strcmp(last, jobs[jb].scan)) {
      hoct_volume_free(vol);
      vol = NULL;
      if (hoct_volume_read(path, NULL, &vol, &err)) continue;
      last = jobs[jb].scan;
    }
    hoct_build_opts bo;
    hoct_build_opts_init(&bo);
    bo.u = 16;
    bo.q = 0;
    hoct_tree *t = NULL;
    hoct_hsurface *fs = NULL, *as = NULL;
    hoct_xpolygon *fp = NULL, *ap = NULL;
    size_t nf = 0, na = 0, ne = 0;
    hoct_mesh *m = NULL;
    double h1 = 0, h2 = 0;
    hoct_tree *lt = NULL;
    hoct_status st = hoct_tree_build(vol, &bo, &t, &err);
    if (!st) st = hoct_tree_save(t, tmp, &err);
    if (!st) st = hoct_tree_load(tmp, &lt, &err);
    if (!st) st = hoct_hsurface_build(t, jobs[jb].iso, NULL, &fs, &err);
    if (!st) st = hoct_hsurface_polygons(fs, NULL, &fp, &nf, &err);
    /* timed, from the loaded .hoct: adaptive extraction, merge, polygons and mesh */
    hoct_mesh_opts mo;
    hoct_mesh_opts_init(&mo);
    mo.threads = BENCH_THREADS;
    hoct_surface_opts ao;
    hoct_surface_opts_init(&ao);
    ao.mode = HOCT_SURFACE_ADAPTIVE;
    ao.threads = BENCH_THREADS;
    hoct_hsurface_forget_merges();
    double t0 = now(), t1 = t0, t2 = t0, t3 = t0;
    if (!st) st = hoct_hsurface_build(lt, jobs[jb].iso, &ao, &as, &err);
    t2 = now();
    if (!st) { /* the leaf level merged during extraction, the rest after (its own clock) */
      hoct_surface_stats ts;
      hoct_hsurface_get_stats(as, &ts);
      t1 = t0 + ts.seconds_extract;
    }
    if (!st) st = hoct_mesh_build_hsurface(as, &mo, &m, &err);
    t3 = now();
    /* the polygons again, untimed, for the Hausdorff distance */
    if (!st) st = hoct_hsurface_polygons(as, &ao, &ap, &na, &err);
    if (!st) hoct_hsurface_explicit(as, &ne);
    if (!st) st = hoct_surface_hausdorff(ap, na, fp, nf, 0.25, &h1, &h2, &err);
    if (st) {
      printf("| %s | %g | FAILED: %s |\n", jobs[jb].scan, jobs[jb].iso, err.msg);
      rc = 1;
    } else {
      double hd = h1 > h2 ? h1 : h2;
      long qt = 0;
      double qhd = 0, qr = 0;
      int ok = hd > 0 && vtk_quadric_at(peers, path, jobs[jb].iso, hd, &qt, &qhd, &qr);
      double fe = fe_of[jb];
      printf("| %s | %g | %.1f | %.1f | %.1f | %.1f | %.2f | %.1f | %.1f ", jobs[jb].scan,
             jobs[jb].iso, 1e3 * (t1 - t0), 1e3 * (t2 - t1), 1e3 * (t3 - t2), 1e3 * (t3 - t0),
             1e3 * fe, fe > 0 ? (t2 - t0) / fe : 0, fe > 0 ? (t3 - t0) / fe : 0);
      if (ok)
        printf("| %zu | %zu | %.2f | %ld (target reduction %g) | %.2f | %.3f |\n", m->ntris, ne,
               hd, qt, qr, qhd, (double)m->ntris / (double)qt);
      else
        printf("| %zu | %zu | %.2f | none within that distance | | |\n", m->ntris, ne, hd);
      printf("RESULT tool=hoct bench=surface_adaptive scan=%s iso=%g threads=%d extract_sec=%.6f "
             "merge_sec=%.6f mesh_sec=%.6f total_sec=%.6f fe_sec=%.6f triangles=%zu patches=%zu "
             "hausdorff_vox=%.4f quadric_triangles=%ld quadric_hausdorff_vox=%.4f\n",
             jobs[jb].scan, jobs[jb].iso, BENCH_THREADS, t1 - t0, t2 - t1, t3 - t2, t3 - t0, fe,
             m->ntris, ne, hd, ok ? qt : 0, ok ? qhd : 0);
    }
    fflush(stdout);
    hoct_mesh_free(m);
    free(fp);
    free(ap);
    hoct_hsurface_free(fs);
    hoct_hsurface_free(as);
    hoct_tree_free(t);
    hoct_tree_free(lt);
  }
  hoct_volume_free(vol);
  unlink(tmp);
  printf("\nTargets: extraction + merging no slower than flying edges ((extract + merge)/FE <= 1);"
         " a new isovalue (total) at least 5x faster than flying edges (total/FE <= 0.2) where the"
         " surface crosses under 10 %% of the cells;"
         " mesh polygons <= 0.20 and triangles <= 0.40 of flying edges' triangles, with zero "
         "geometric error (every facet on its DiscMC plane); the paper's simplification rates "
         "44, 15, 30 %% (polygon reading). Timed builds start cold (hoct_hsurface_forget_merges);"
         " 'warm' remembers the merges of the scan's other isovalue. The 'any exact mesh' columns"
         " are lower bounds for every zero-error closed mesh of this DiscMC surface (regions of one"
         " plane; vertices where 3 planes meet, F >= 2 V3 + B2 - 2 chi).\n");
  return rc;
}
