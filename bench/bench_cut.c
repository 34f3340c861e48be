/* bench_cut: cut selection and brick building on every shared scan.
 *
 * For each scan in HOCT_DATA_DIR (default ../shared/data): build the tree (u = 0, and u = 8
 * with --u), then at budgets 32, 8, 4, 2 MiB with a focus box around the volume's centre
 * (a quarter of each side), brick capacity 64 and border 1: the selection time of the shipped
 * sweep (wall and CPU ms, best of 5) and of the exact bisection reference (best of 2),
 * texture bytes, the
 * achieved largest weighted error of both and their ratio, and brick building (best of 3)
 * in texels/s of wall time and of CPU time (the shared machines are busy). Also
 * the paper's rule without a budget. Targets: selection < 10 ms for a 256^3 volume, bricks
 * >= 1 G texels/s, sweep within 1.5x of the exact error.
 *
 *   bench_cut [--data DIR] [--u U] [--brick N] [scan ...]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "hoct.h"
#include "clock.h"
#include "hoct/cut.h"

static double time_select(const hoct_tree *t, const hoct_cut_opts *o, int reps, hoct_cut **keep,
                          double *best_cpu, hoct_error *err) {
  double best = INFINITY;
  *best_cpu = INFINITY;
  for (int r = 0; r < reps; r++) {
    hoct_cut *c;
    double t0 = now(), c0 = cpu_now();
    if (hoct_cut_select(t, o, &c, err)) return -1;
    double dt = now() - t0, dc = cpu_now() - c0;
    if (dt < best) best = dt;
    if (dc < *best_cpu) *best_cpu = dc;
    if (r == reps - 1) *keep = c;
    else hoct_cut_free(c);
  }
  return best;
}

int main(int argc, char **argv) {
  const char *data = getenv("HOCT_DATA_DIR");
  if (!data) data = "../shared/data";
  double u = 0;
  int brick = 64;
  const char *only[8];
  int nonly = 0;
  for (int a = 1; a < argc; a++) {
    if (!strcmp(argv[a], "--data") && a + 1 < argc) data = argv[++a];
    else if (!strcmp(argv[a], "--u") && a + 1 < argc) u = atof(argv[++a]);
    else if (!strcmp(argv[a], "--brick") && a + 1 < argc) brick = atoi(argv[++a]);
    else if (nonly < 8) only[nonly++] = argv[a];
  }
  static const char *const scans[] = {"cthead", "tooth", "engine", "stent", NULL};
  static const int budgets[] = {32, 8, 4, 2};
  printf("bench_cut: u = %g, brick capacity %d, border 1, focus = centre box of a quarter "
         "of each side, falloff = its largest side\n", u, brick);
  printf("%-8s %-16s %6s %9s %9s %9s %11s %11s %7s %9s %7s %9s %9s %9s\n", "scan", "dims",
         "budget", "sweep_ms", "sweep_cpu", "exact_ms", "sweep_err", "exact_err", "ratio", "bytes", "bricks",
         "Mtexels", "Gtx/s", "Gtx/cpu-s");
  for (int s = 0; scans[s]; s++) {
    if (nonly) {
      int ok = 0;
      for (int q = 0; q < nonly; q++) ok |= !strcmp(only[q], scans[s]);
      if (!ok) continue;
    }
    char path[1024];
    snprintf(path, sizeof path, "%s/%s/%s.nhdr", data, scans[s], scans[s]);
    hoct_error err = {0};
    hoct_volume *v;
    if (hoct_volume_read(path, NULL, &v, &err)) {
      printf("%-8s skipped: %s\n", scans[s], err.msg);
      continue;
    }
    hoct_tree *t;
    hoct_build_opts bo;
    hoct_build_opts_init(&bo);
    bo.u = u;
    if (hoct_tree_build(v, &bo, &t, &err)) {
      printf("%-8s build failed: %s\n", scans[s], err.msg);
      hoct_volume_free(v);
      continue;
    }
    double ti0 = now();
    hoct_tree_info in;
    hoct_tree_get_info(t, &in);
    double t_info = now() - ti0;
    char dims[64];
    snprintf(dims, sizeof dims, "%lldx%lldx%lld", (long long)v->dims[0], (long long)v->dims[1],
             (long long)v->dims[2]);
    hoct_cut_opts o;
    hoct_cut_opts_init(&o);
    o.info = &in; /* get_info walks every leaf cell: once per tree, timed above */
    o.brick = brick;
    o.focus.has_box = 1;
    for (int a = 0; a < 3; a++) {
      o.focus.box[a] = (double)v->dims[a] * 3 / 8;
      o.focus.box[a + 3] = (double)v->dims[a] * 5 / 8;
    }
    for (int bi = 0; bi < 5; bi++) {
      hoct_cut *g = NULL, *x = NULL;
      o.budget = bi < 4 ? (int64_t)budgets[bi] << 20 : 0;
      o.method = HOCT_CUT_SWEEP;
      double tgc = 0, txc = 0;
      double tg = time_select(t, &o, 5, &g, &tgc, &err);
      if (tg < 0) {
        printf("%-8s %-16s %4dMiB %s\n", scans[s], dims, bi < 4 ? budgets[bi] : 0, err.msg);
        continue;
      }
      double tx = 0;
      if (bi < 4) {
        o.method = HOCT_CUT_EXACT;
        tx = time_select(t, &o, 2, &x, &txc, &err);
      }
      double best_b = INFINITY, best_c = INFINITY;
      hoct_bricks *b = NULL;
      for (int r = 0; r < 3; r++) {
        double t0 = now(), c0 = cpu_now();
        if (hoct_cut_build_bricks(t, g, &b, &err)) break;
        double dt = now() - t0, dc = cpu_now() - c0;
        if (dt < best_b) best_b = dt;
        if (dc < best_c) best_c = dc;
        if (r < 2) hoct_bricks_free(b), b = NULL;
      }
      double ratio = x ? (x->max_weighted > 0 ? g->max_weighted / x->max_weighted
                                              : (g->max_weighted > 0 ? INFINITY : 1))
                       : NAN;
      char bl[16];
      if (bi < 4) snprintf(bl, sizeof bl, "%dMiB", budgets[bi]);
      else snprintf(bl, sizeof bl, "paper");
      printf("%-8s %-16s %6s %9.3f %9.3f %9.3f %11.4g %11.4g %7.3f %9lld %7lld %9.3f %9.3f %9.3f\n",
             scans[s], dims, bl, tg * 1e3, tgc * 1e3, tx * 1e3, g->max_weighted, x ? x->max_weighted : NAN,
             ratio, (long long)g->bytes, (long long)g->count, b ? (double)b->texels / 1e6 : 0.0,
             b ? (double)b->texels / best_b / 1e9 : 0.0, b ? (double)b->texels / best_c / 1e9 : 0.0);
      hoct_bricks_free(b);
      hoct_cut_free(g);
      hoct_cut_free(x);
    }
    printf("%-8s hoct_tree_get_info (once per tree, not in the times above): %.3f ms\n", scans[s],
           t_info * 1e3);
    hoct_tree_free(t);
    hoct_volume_free(v);
  }
  return 0;
}
