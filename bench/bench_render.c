/* bench_render: the CPU and OpenGL renderers' frame times on the shared scans (volume, surface, hybrid;
 * full resolution and 8/4/2 MiB cuts; 512 and 1024 pixels), each budgeted hybrid image's PSNR
 * and SSIM against the full-resolution one (paper Fig. 6), and VTK's CPU ray caster beside it
 * (run in the same session when xvfb-run and python3-vtk9 are there, else its recorded figure).
 *
 *   bench_render [--scans cthead,tooth] [--sizes 512,1024] [--budgets full,8,4,2] [--runs 3]
 *                [--threads N] [--modes volume,surface,hybrid] [--fig6 DIR] [--no-gl]
 *                [--vtk-png DIR] [DATA_DIR]
 *
 * GL ms: the OpenGL renderer's frame (hoct_render_gl_draw, textures uploaded once per cut;
 * llvmpipe without a GPU), GL CPU ms the process's CPU time in it (llvmpipe's threads
 * included), with VTK's GPU mapper beside it; --no-gl leaves both out. CPU ms likewise for
 * the CPU renderer.
 *
 * Like for like with VTK: besides each scan's own scene, every cut and size also renders
 * vtk_vr.py's transfer function from ResetCamera's view (vtk_tf, vtk_scene), volume only, and
 * prints it against VTK's CPU and GPU mappers run by the same process, as ratios of wall and of
 * CPU time; the scan's own scene's ratios follow, marked not like for like. --vtk-png DIR:
 * hoct's 512 (first size) full-resolution image at VTK's first frame's view and its mirror
 * (hoct_SCAN_SIZE_az+10.png, az-10.png) and VTK's (vtk_cpu_SCAN_SIZE.png, vtk_gpu_...).
 *
 * --fig6 DIR: cthead only, hybrid, skull surface (iso 1500) with the teeth as the focus, 512 x
 * 512 from the front: DIR/fig6_full.png, fig6_8MiB.png, ... and DIR/fig6.md (the table).
 * Each frame: median of --runs frames, the camera turned 10 degrees between them, after one
 * untimed frame. Other work on the machine slows every timing: compare within one run. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include "hoct.h"
#include "clock.h"

static const struct {
  const char *name;
  double iso;
  const char *tf;
  double up_z; /* -1: z runs from the top of the head down */
  double az, el;
} scans[] = {
    {"cthead", 1500, "ct-skin", -1, 90, 10},
    {"tooth", 1000, "ct-bone", 1, 30, 20},
    {"engine", 70, "ct-bone", 1, 30, 20},
    {"stent", 656, "ct-skin", 1, 30, 20},
};

/* SSIM of the luminance (premultiplied, over black), 8 x 8 windows every 4 pixels */
static double ssim(const hoct_image *a, const hoct_image *b) {
  int W = a->width, H = a->height;
  double *ya = malloc(sizeof(double) * (size_t)W * H), *yb = malloc(sizeof(double) * (size_t)W * H);
  if (!ya || !yb) {
    free(ya), free(yb);
    return NAN;
  }
  for (long i = 0; i < (long)W * H; i++) {
    const float *p = a->rgba + 4 * i, *q = b->rgba + 4 * i;
    ya[i] = (0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]) * p[3];
    yb[i] = (0.299 * q[0] + 0.587 * q[1] + 0.114 * q[2]) * q[3];
  }
  const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  double sum = 0;
  long nw = 0;
  for (int y = 0; y + 8 <= H; y += 4)
    for (int x = 0; x + 8 <= W; x += 4) {
      double ma = 0, mb = 0, va = 0, vb = 0, cov = 0;
      for (int j = 0; j < 8; j++)
        for (int i = 0; i < 8; i++) ma += ya[(y + j) * W + x + i], mb += yb[(y + j) * W + x + i];
      ma /= 64, mb /= 64;
      for (int j = 0; j < 8; j++)
        for (int i = 0; i < 8; i++) {
          double da = ya[(y + j) * W + x + i] - ma, db = yb[(y + j) * W + x + i] - mb;
          va += da * da, vb += db * db, cov += da * db;
        }
      va /= 63, vb /= 63, cov /= 63;
      sum += ((2 * ma * mb + c1) * (2 * cov + c2)) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
      nw++;
    }
  free(ya), free(yb);
  return nw ? sum / nw : NAN;
}

typedef struct prep {
  hoct_cut *cut;
  hoct_render_data *d;
  double seconds;
} prep;

static int prepare(const hoct_tree *t, const hoct_hsurface *s, int64_t budget, const hoct_focus *f,
                   int threads, prep *p) {
  hoct_error err = {0};
  memset(p, 0, sizeof *p);
  double t0 = now();
  hoct_cut_opts co;
  hoct_cut_opts_init(&co);
  co.brick = 64;
  co.budget = budget;
  if (f) co.focus = *f;
  if (!budget) co.u_context = 0; /* full resolution */
  hoct_bricks *b = NULL;
  hoct_render_opts ro;
  hoct_render_opts_init(&ro);
  ro.threads = threads;
  if (hoct_cut_select(t, &co, &p->cut, &err) || hoct_cut_build_bricks(t, p->cut, &b, &err) ||
      hoct_render_prepare(t, p->cut, b, s, &ro, &p->d, &err)) {
    fprintf(stderr, "bench_render: %s\n", err.msg);
    hoct_bricks_free(b);
    return 0;
  }
  hoct_bricks_free(b);
  p->seconds = now() - t0;
  return 1;
}

static int cmp_d(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

/* median frame of runs (after one untimed), the first image kept in *keep when asked */
static double frame(const hoct_render_data *d, hoct_render_gl_context *gl, hoct_scene sc,
                    int runs, int threads, hoct_image **keep, hoct_render_stats *st, double *cpu) {
  hoct_error err = {0};
  hoct_render_opts ro;
  hoct_render_opts_init(&ro);
  ro.threads = threads;
  double ts[64], cs[64];
  if (runs > 64) runs = 64;
  double az = sc.camera.azimuth;
  for (int r = -1; r < runs; r++) {
    hoct_image *im = NULL;
    sc.camera.azimuth = r < 0 ? az : az + 10 * r;
    double t0 = now(), c0 = cpu_now();
    if (gl ? hoct_render_gl_draw(gl, &sc, &ro, &im, st, &err)
           : hoct_render_cpu(d, &sc, &ro, &im, st, &err)) {
      fprintf(stderr, "bench_render: %s\n", err.msg);
      return NAN;
    }
    if (r >= 0) ts[r] = now() - t0, cs[r] = cpu_now() - c0;
    if (r == 0 && keep) *keep = im;
    else hoct_image_free(im);
  }
  qsort(ts, (size_t)runs, sizeof ts[0], cmp_d);
  qsort(cs, (size_t)runs, sizeof cs[0], cmp_d);
  *cpu = cs[runs / 2];
  return ts[runs / 2];
}

/* The transfer function of ../shared/bench/peers/vtk_vr.py, as hoct reads it: the same colour
 * and opacity points over the scan's [min, max] (HOCT_TF_RANGE), the colour at 0.15 (where VTK
 * has an opacity point but no colour point) interpolated as VTK does, and beyond 0.5 VTK's last
 * colour held. VTK's scalar opacity is per ScalarOpacityUnitDistance (default 1 world unit),
 * corrected for the sample distance as 1 - (1 - a)^(d / unit): hoct's with unit_distance 1
 * (world units) is the same absorption per world unit. */
static void vtk_tf(hoct_tf *tf) {
  static const hoct_tf_point p[5] = {{0.00, 0.0, 0.0, 0.0, 0.0},
                                     {0.15, 0.6, 0.375, 0.3, 0.0},
                                     {0.20, 0.8, 0.5, 0.4, 0.05},
                                     {0.50, 1.0, 1.0, 0.9, 0.6},
                                     {1.00, 1.0, 1.0, 0.9, 0.8}};
  memset(tf, 0, sizeof *tf);
  tf->count = 5;
  memcpy(tf->p, p, sizeof p);
  tf->scale = HOCT_TF_RANGE;
  tf->unit_distance = 1.0;
}

/* VTK's ResetCamera on vtk_vr.py's default camera: the eye on +z of the centre looking down -z,
 * +y up, view angle 30 degrees, at distance r / sin(15 deg) for the bounds' sphere of radius r
 * (the whole volume in view); the volume only, black background, no shading. */
static void vtk_scene(hoct_scene *sc, int size) {
  hoct_scene_init(sc);
  sc->width = sc->height = size;
  sc->mode = HOCT_RENDER_VOLUME;
  sc->camera.up[0] = 0, sc->camera.up[1] = 1, sc->camera.up[2] = 0;
  sc->camera.azimuth = -90, sc->camera.elevation = 0; /* +x' = x, +y' = up x x' = -z */
  sc->camera.fov = 30;
  sc->camera.distance = 1 / sin(15 * 3.14159265358979323846 / 180);
  sc->camera.projection = HOCT_PERSPECTIVE;
  vtk_tf(&sc->tf);
}

/* One vtk_vr.py run of `runs` frames under /usr/bin/time: its median frame (wall, seconds) and
 * the process's CPU seconds (user + system, its threads included; Xvfb's not). 0: it did not run. */
static int vtk_run(const char *vol, int size, const char *mapper, int runs, const char *png,
                   double *frame_s, double *cpu_s) {
  const char *py = getenv("HOCT_PYTHON"); /* Debian's python3 has python3-vtk9 and numpy */
  if (!py) py = access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
  char tmp[] = "/tmp/bench_render_vtk_XXXXXX";
  int fd = mkstemp(tmp);
  if (fd < 0) return 0;
  close(fd);
  char pngarg[4200] = "";
  if (png) snprintf(pngarg, sizeof pngarg, " --png '%s'", png);
  char cmd[12288];
  snprintf(cmd, sizeof cmd,
           "xvfb-run -a -s '-screen 0 1280x1100x24' /usr/bin/time -f 'TIME %%U %%S' -o '%s' %s "
           "../shared/bench/peers/vtk_vr.py '%s' --size %d --mapper %s --runs %d%s 2>/dev/null "
           "| grep '^RESULT'", tmp, py, vol, size, mapper, runs, pngarg);
  FILE *p = popen(cmd, "r");
  char line[1024] = "";
  if (p) {
    if (!fgets(line, sizeof line, p)) line[0] = 0;
    pclose(p);
  }
  double u = NAN, sy = NAN;
  FILE *f = fopen(tmp, "r");
  char tl[256];
  while (f && fgets(tl, sizeof tl, f))
    if (!strncmp(tl, "TIME ", 5) && sscanf(tl + 5, "%lf %lf", &u, &sy) == 2) break;
  if (f) fclose(f);
  remove(tmp);
  const char *fs = strstr(line, "frame_s=");
  *frame_s = fs ? atof(fs + 8) : NAN;
  *cpu_s = u + sy;
  return fs != NULL;
}

/* VTK's frame, wall (median of 11) and CPU per frame ((CPU of 11 frames - CPU of 1) / 10: the
 * start-up, reading and first frame cancel) */
static int vtk_peer(const char *vol, int size, const char *mapper, double *wall, double *cpu) {
  double w1, c1, w11, c11;
  *wall = *cpu = NAN;
  if (!vtk_run(vol, size, mapper, 11, NULL, &w11, &c11) || !vtk_run(vol, size, mapper, 1, NULL, &w1, &c1))
    return 0;
  *wall = w11;
  *cpu = (c11 - c1) / 10;
  return 1;
}

static void ratio_line(int size, const char *what, double ours, double ours_cpu, double theirs,
                       double theirs_cpu) {
  printf("| %d | %s | %.1f | %.1f | %.1f | %.1f | %.2f | %.2f |\n", size, what, ours * 1e3, ours_cpu * 1e3,
         theirs * 1e3, theirs_cpu * 1e3, ours / theirs, ours_cpu / theirs_cpu);
}

int main(int argc, char **argv) {
  const char *data = getenv("HOCT_DATA_DIR");
  if (!data) data = "../shared/data";
  const char *only = NULL, *fig6 = NULL, *vtk_png = NULL;
  int sizes[4] = {512, 1024}, nsizes = 2, runs = 3;
  long threads = sysconf(_SC_NPROCESSORS_ONLN);
  int64_t budgets[8] = {0, 8 << 20, 4 << 20, 2 << 20};
  int nbud = 4, use_gl = 1;
  int modes[3] = {HOCT_RENDER_VOLUME, HOCT_RENDER_SURFACE, HOCT_RENDER_HYBRID}, nmodes = 3;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--scans") && i + 1 < argc) only = argv[++i];
    else if (!strcmp(argv[i], "--runs") && i + 1 < argc) runs = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--threads") && i + 1 < argc) threads = atol(argv[++i]);
    else if (!strcmp(argv[i], "--fig6") && i + 1 < argc) fig6 = argv[++i];
    else if (!strcmp(argv[i], "--no-gl")) use_gl = 0;
    else if (!strcmp(argv[i], "--vtk-png") && i + 1 < argc) vtk_png = argv[++i];
    else if (!strcmp(argv[i], "--sizes") && i + 1 < argc) {
      nsizes = 0;
      for (char *s = strtok(argv[++i], ","); s && nsizes < 4; s = strtok(NULL, ",")) sizes[nsizes++] = atoi(s);
    } else if (!strcmp(argv[i], "--budgets") && i + 1 < argc) {
      nbud = 0;
      for (char *s = strtok(argv[++i], ","); s && nbud < 8; s = strtok(NULL, ","))
        budgets[nbud++] = !strcmp(s, "full") ? 0 : (int64_t)(atof(s) * 1048576);
    } else if (!strcmp(argv[i], "--modes") && i + 1 < argc) {
      nmodes = 0;
      for (char *s = strtok(argv[++i], ","); s && nmodes < 3; s = strtok(NULL, ","))
        modes[nmodes++] = !strcmp(s, "volume") ? HOCT_RENDER_VOLUME
                          : !strcmp(s, "surface") ? HOCT_RENDER_SURFACE : HOCT_RENDER_HYBRID;
    } else if (argv[i][0] != '-') data = argv[i];
    else {
      fprintf(stderr, "usage: bench_render [--scans a,b] [--sizes 512,1024] [--budgets full,8,4,2] "
                      "[--runs N] [--threads N] [--modes volume,surface,hybrid] [--fig6 DIR] [--no-gl] "
                      "[--vtk-png DIR] [DATA_DIR]\n");
      return 2;
    }
  }
  if (runs < 1) runs = 1;
  if (threads < 1) threads = 1;
  if (fig6) {
    only = "cthead";
    nsizes = 1, sizes[0] = 512;
    nmodes = 1, modes[0] = HOCT_RENDER_HYBRID;
  }
  printf("# bench_render: %ld threads, median of %d frames; data %s\n", threads, runs, data);
  int rc = 0;
  for (size_t si = 0; si < sizeof scans / sizeof scans[0]; si++) {
    if (only && !strstr(only, scans[si].name)) continue;
    char path[4096];
    snprintf(path, sizeof path, "%s/%s/%s.nhdr", data, scans[si].name, scans[si].name);
    hoct_error err = {0};
    hoct_volume *vol = NULL;
    hoct_tree *t = NULL;
    hoct_hsurface *s = NULL;
    if (access(path, R_OK)) {
      printf("%s: missing (%s), skipped\n", scans[si].name, path);
      continue;
    }
    if (hoct_volume_read(path, NULL, &vol, &err) || hoct_tree_build(vol, NULL, &t, &err)) {
      fprintf(stderr, "bench_render: %s\n", err.msg);
      rc = 1;
      hoct_volume_free(vol);
      continue;
    }
    hoct_volume_free(vol);
    hoct_surface_opts so;
    hoct_surface_opts_init(&so);
    so.threads = (int)threads;
    if (hoct_hsurface_build(t, scans[si].iso, &so, &s, &err)) {
      fprintf(stderr, "bench_render: %s\n", err.msg);
      rc = 1;
      hoct_tree_free(t);
      continue;
    }
    hoct_focus teeth, *focus = NULL;
    if (fig6) { /* the teeth of the CT head (index box) */
      memset(&teeth, 0, sizeof teeth);
      double box[6] = {80, 0, 66, 176, 70, 90};
      memcpy(teeth.box, box, sizeof box);
      teeth.has_box = 1;
      focus = &teeth;
    }
    printf("\n## %s (iso %g, %s)\n\n", scans[si].name, scans[si].iso, scans[si].tf);
    printf("| cut | texture | bricks | polygons | prepare s | size | mode | frame ms | CPU ms | GL ms | GL CPU ms | PSNR dB | SSIM |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    FILE *md = NULL;
    if (fig6) {
      char p[4200];
      snprintf(p, sizeof p, "%s/fig6.md", fig6);
      md = fopen(p, "w");
      if (md)
        fprintf(md, "| texture memory | texture bytes | bricks | polygons | pieces | frame ms | CPU ms | PSNR dB | SSIM |\n"
                    "|---|---|---|---|---|---|---|---|---|\n");
    }
    hoct_image *ref[4] = {NULL, NULL, NULL, NULL}; /* full-resolution hybrid per size */
    double full_ms[4] = {0};
    double vol_cpu[4][2], vol_gl[4][2]; /* ct-skin, full, volume: wall and CPU per size */
    double lk[8][4][4];                 /* like VTK: [budget][size]: CPU wall, CPU, GL wall, GL CPU */
    for (int a = 0; a < 4; a++) vol_cpu[a][0] = vol_cpu[a][1] = vol_gl[a][0] = vol_gl[a][1] = NAN;
    for (int a = 0; a < 8; a++)
      for (int b = 0; b < 4; b++)
        for (int c = 0; c < 4; c++) lk[a][b][c] = NAN;
    for (int bi = 0; bi < nbud; bi++) {
      prep p;
      if (!prepare(t, s, budgets[bi], focus, (int)threads, &p)) {
        rc = 1;
        continue;
      }
      hoct_render_gl_context *gl = NULL; /* the OpenGL renderer beside, textures uploaded once */
      if (use_gl && hoct_render_gl_open(p.d, NULL, &gl, &err)) {
        printf("  OpenGL renderer: %s\n", err.msg);
        gl = NULL;
      }
      char cutname[32];
      if (budgets[bi]) snprintf(cutname, sizeof cutname, "%g MiB", budgets[bi] / 1048576.0);
      else snprintf(cutname, sizeof cutname, "full");
      for (int zi = 0; zi < nsizes; zi++)
        for (int mi = 0; mi < nmodes; mi++) {
          hoct_scene sc;
          hoct_scene_init(&sc);
          sc.width = sc.height = sizes[zi];
          sc.mode = (hoct_render_mode)modes[mi];
          sc.iso = scans[si].iso;
          sc.camera.azimuth = scans[si].az, sc.camera.elevation = scans[si].el;
          sc.camera.up[2] = scans[si].up_z;
          hoct_tf_preset(scans[si].tf, &sc.tf, NULL);
          hoct_image *im = NULL;
          hoct_render_stats st;
          int keep = sc.mode == HOCT_RENDER_HYBRID;
          double cpu = 0;
          double f = frame(p.d, NULL, sc, runs, (int)threads, keep ? &im : NULL, &st, &cpu);
          double fgl = NAN, cgl = 0;
          if (gl) fgl = frame(p.d, gl, sc, runs, (int)threads, NULL, &st, &cgl);
          if (!budgets[bi] && sc.mode == HOCT_RENDER_VOLUME && zi < 4)
            vol_cpu[zi][0] = f, vol_cpu[zi][1] = cpu, vol_gl[zi][0] = fgl, vol_gl[zi][1] = cgl;
          if (isnan(f)) {
            rc = 1;
            continue;
          }
          double q = NAN, ss = NAN;
          if (keep && !budgets[bi] && zi < 4 && !ref[zi]) {
            ref[zi] = im, im = NULL, full_ms[zi] = f;
            q = INFINITY, ss = 1;
          } else if (keep && zi < 4 && ref[zi]) {
            q = hoct_image_psnr(ref[zi], im), ss = ssim(ref[zi], im);
          }
          char b[32];
          snprintf(b, sizeof b, "%.2f MiB", p.cut->bytes / 1048576.0);
          printf("| %s | %s | %lld | %lld | %.2f | %d | %s | %.1f | %.1f | %.1f | %.1f | %.2f | %.4f |\n", cutname, b,
                 (long long)p.cut->count, (long long)st.polygons, p.seconds, sizes[zi],
                 sc.mode == HOCT_RENDER_VOLUME ? "volume" : sc.mode == HOCT_RENDER_SURFACE ? "surface" : "hybrid",
                 f * 1e3, cpu * 1e3, fgl * 1e3, gl ? cgl * 1e3 : NAN, q, ss);
          printf("RESULT tool=hoct bench=render scan=%s cut=%s texture_bytes=%lld bricks=%lld "
                 "polygons=%lld pieces=%lld size=%d mode=%d frame_s=%.5f cpu_s=%.5f psnr=%.3f ssim=%.5f "
                 "speedup_vs_full=%.3f gl_frame_s=%.5f\n", scans[si].name, budgets[bi] ? cutname : "full",
                 (long long)p.cut->bytes, (long long)p.cut->count, (long long)st.polygons,
                 (long long)st.pieces, sizes[zi], (int)sc.mode, f, cpu, q, ss,
                 keep && full_ms[zi] > 0 ? full_ms[zi] / f : NAN, fgl);
          if (fig6 && keep) {
            char png[4200];
            snprintf(png, sizeof png, "%s/fig6_%s.png", fig6,
                     budgets[bi] ? (snprintf(b, sizeof b, "%gMiB", budgets[bi] / 1048576.0), b) : "full");
            hoct_image *w = im ? im : ref[zi];
            if (hoct_image_write_png(w, png, &err)) fprintf(stderr, "bench_render: %s\n", err.msg);
            if (md)
              fprintf(md, "| %s | %lld | %lld | %lld | %lld | %.1f | %.1f | %.2f | %.4f |\n", cutname,
                      (long long)p.cut->bytes, (long long)p.cut->count, (long long)st.polygons,
                      (long long)st.pieces, f * 1e3, cpu * 1e3, q, ss);
          }
          hoct_image_free(im);
        }
      /* like for like with vtk_vr.py: its transfer function and ResetCamera's framing, volume */
      for (int zi = 0; zi < nsizes && zi < 4 && bi < 8 && !fig6; zi++) {
        hoct_scene sc;
        hoct_render_stats st;
        vtk_scene(&sc, sizes[zi]);
        lk[bi][zi][0] = frame(p.d, NULL, sc, runs, (int)threads, NULL, &st, &lk[bi][zi][1]);
        if (gl) lk[bi][zi][2] = frame(p.d, gl, sc, runs, (int)threads, NULL, &st, &lk[bi][zi][3]);
        if (vtk_png && !budgets[bi] && zi == 0)
          for (int sg = -1; sg <= 1; sg += 2) { /* VTK's image is one Azimuth(10) on */
            hoct_image *im = NULL;
            double c;
            sc.camera.azimuth = -90 + 10 * sg;
            frame(p.d, NULL, sc, 1, (int)threads, &im, &st, &c);
            char png[4200];
            snprintf(png, sizeof png, "%s/hoct_%s_%d_az%+d.png", vtk_png, scans[si].name, sizes[zi], 10 * sg);
            if (im && hoct_image_write_png(im, png, &err)) fprintf(stderr, "bench_render: %s\n", err.msg);
            hoct_image_free(im);
          }
      }
      hoct_render_gl_close(gl);
      hoct_cut_free(p.cut);
      hoct_render_data_free(p.d);
    }
    if (md) fclose(md);
    for (int zi = 0; zi < 4; zi++) hoct_image_free(ref[zi]);
    if (!fig6 && system("command -v xvfb-run >/dev/null 2>&1") != 0)
      printf("\n  VTK (vtk_vr.py): xvfb-run is not installed here; recorded on a quiet host (PEERS.md, "
             "cthead, sample 1.0, its own transfer function): CPU ray caster 45 ms at 512, 168 ms at "
             "1024; GPU mapper on llvmpipe 136 ms and 479 ms\n");
    else if (!fig6) {
      printf("\n### %s against VTK (vtk_vr.py), same run: wall ms (median frame) and CPU ms per frame "
             "(hoct: median frame's process CPU; VTK: (CPU of 11 frames - CPU of 1) / 10)\n", scans[si].name);
      printf("\nLike for like: vtk_vr.py's transfer function (opacity per world unit), ResetCamera's "
             "framing (from +z, whole volume in view), volume only, black background, no shading\n\n");
      printf("| size | hoct | hoct ms | hoct CPU ms | VTK ms | VTK CPU ms | ratio wall | ratio CPU |\n");
      printf("|---|---|---|---|---|---|---|---|\n");
      for (int zi = 0; zi < nsizes && zi < 4; zi++) {
        double vw[2], vc[2]; /* cpu, gpu */
        vtk_peer(path, sizes[zi], "cpu", &vw[0], &vc[0]);
        if (use_gl) vtk_peer(path, sizes[zi], "gpu", &vw[1], &vc[1]);
        else vw[1] = vc[1] = NAN;
        if (vtk_png && zi == 0) { /* one Azimuth(10) after ResetCamera */
          char png[4200];
          double a, b;
          snprintf(png, sizeof png, "%s/vtk_cpu_%s_%d.png", vtk_png, scans[si].name, sizes[zi]);
          vtk_run(path, sizes[zi], "cpu", 1, png, &a, &b);
          if (use_gl) {
            snprintf(png, sizeof png, "%s/vtk_gpu_%s_%d.png", vtk_png, scans[si].name, sizes[zi]);
            vtk_run(path, sizes[zi], "gpu", 1, png, &a, &b);
          }
        }
        for (int bi = 0; bi < nbud && bi < 8; bi++) {
          char what[96];
          char mib[32];
          if (budgets[bi]) snprintf(mib, sizeof mib, "%g MiB", budgets[bi] / 1048576.0);
          else snprintf(mib, sizeof mib, "full");
          snprintf(what, sizeof what, "CPU %s / VTK CPU", mib);
          ratio_line(sizes[zi], what, lk[bi][zi][0], lk[bi][zi][1], vw[0], vc[0]);
          if (use_gl) {
            snprintf(what, sizeof what, "GL %s / VTK GPU", mib);
            ratio_line(sizes[zi], what, lk[bi][zi][2], lk[bi][zi][3], vw[1], vc[1]);
          }
        }
        printf("RESULT tool=vtk bench=render scan=%s size=%d tf=vtk_vr cpu_frame_s=%.5f cpu_cpu_s=%.5f "
               "gpu_frame_s=%.5f gpu_cpu_s=%.5f\n", scans[si].name, sizes[zi], vw[0], vc[0], vw[1], vc[1]);
        char nl[128];
        snprintf(nl, sizeof nl, "(not like for like) CPU full, %s, own view / VTK CPU", scans[si].tf);
        ratio_line(sizes[zi], nl, vol_cpu[zi][0], vol_cpu[zi][1], vw[0], vc[0]);
        if (use_gl) {
          snprintf(nl, sizeof nl, "(not like for like) GL full, %s, own view / VTK GPU", scans[si].tf);
          ratio_line(sizes[zi], nl, vol_gl[zi][0], vol_gl[zi][1], vw[1], vc[1]);
        }
      }
    }
    hoct_hsurface_free(s);
    hoct_tree_free(t);
  }
  return rc;
}
