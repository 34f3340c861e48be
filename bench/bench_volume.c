/* bench_volume.c: the volume encoding (hoct_tree_build + hoct_tree_save) against ZFP 1.0
 * fixed-accuracy compression, measured in the same run on the same machine.
 *
 * usage: bench_volume [options] [DATA_DIR]
 *   --data DIR     the scan folder (also the positional DATA_DIR, else $HOCT_DATA_DIR, else
 *                  /work/shared/data); scan NAME is DIR/NAME/NAME.nhdr
 *   --scans a,b    scans to run (default cthead,tooth,engine,stent)
 *   --u list       thresholds u (default 0,1,2,4,8,16)
 *   --runs N       timed runs per measurement, the best is kept (default 3)
 *   --quick        one run, u in {0,4,16} (--runs / --u given explicitly still win)
 *   --threads N    hoct's threads for building and decoding (default 2; CharLS uses one)
 *   --tmp DIR      where the .hoct files are written (default $TMPDIR, else /tmp)
 *
 * Per scan and u, one forked child builds the tree from the volume in memory and saves it to
 * a .hoct file (--threads; best of N), reports its peak memory, then loads the file back,
 * decodes it and compares every sample with the original; then times opening the file and
 * decoding its samples (as hoct decode does), and opening it and decoding one 64^3 box. The parent then runs ZFP on the
 * volume converted to float32 (serial; tolerance u, reversible mode at u = 0) and over a
 * ladder of tolerances for the comparison at equal measured error.
 *
 * Where CharLS is found at build time (HOCT_BENCH_CHARLS), JPEG-LS runs too, at NEAR = floor(u),
 * slice by slice on one thread as ../shared/bench/peers/jpegls_bench does, and a second table
 * per scan gives its bytes and its encode/decode speeds beside hoct's, as ratios.
 *
 * Output: one Markdown table per scan, one "RESULT key=value ..." line per row, and a table
 * of the targets. Exit status: 0 when every measurement ran and every decoded sample kept
 * its guarantee, 1 otherwise (targets missed do not change it), 2 on a usage error. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <zfp.h>
#if HOCT_BENCH_CHARLS
#include <charls/charls.h>
#endif

#include "hoct.h"
#include "clock.h"

#define MAX_U 32
#define MAX_SCANS 32
#define MAX_RUNS 100
/* ZFP's fixed-accuracy mode rounds every tolerance down to a power of two, so the ladder of
 * tolerances for the equal-measured-error comparison steps by factors of 2: 2^-4 .. 2^8. */
#define LADDER_LO (-4)
#define LADDER_HI 8
#define MAX_ZFP_POINTS (1 + (LADDER_HI - LADDER_LO + 1) + MAX_U)

typedef struct options {
  const char *data_dir;
  const char *tmp_dir;
  char *scans[MAX_SCANS];
  int nscans;
  double u[MAX_U];
  int nu;
  int runs;
  int threads;     /* hoct's build and decodes (CharLS runs on one, as the library does) */
} options;

static int g_threads = 2; /* options.threads, for the forked measurement and the tables */

/* What the child measures for one (scan, u); sent back through a pipe as plain bytes. */
typedef struct hoct_row {
  int ok;
  char msg[1024];
  double t_total, t_build, t_save; /* the fastest run (build + save) and its two parts, s */
  double cpu_total;                /* the least CPU time (user + system) of a run, s */
  double t_first;                  /* the first run (build + save), fresh heap, s */
  double t_load_decode;            /* load the file (every sample and node range), once, s */
  double t_decode;                 /* open the file and decode its samples, fastest run, s */
  double t_box;                    /* open the file and decode one 64^3 box, fastest run, s */
  long base_kb, peak_kb;           /* child's ru_maxrss at start and after the timed runs */
  hoct_tree_info info;
  int64_t file_bytes;              /* stat of the written .hoct */
  double max_err, rmse;
  int64_t over_u;                  /* decoded samples with |error| > u (must be 0) */
} hoct_row;

typedef struct zfp_point {
  double tol;      /* the tolerance asked for; 0 = reversible */
  double tol_used; /* what zfp_stream_set_accuracy returned (a power of two) */
  int reversible;
  size_t bytes;
  double max_err, rmse;
  double c_sec;    /* best compress time over the timed runs (or the single run) */
} zfp_point;

/* Everything printed for one row; kept for the target summary. */
typedef struct row {
  char scan[64];
  hoct_type type;
  double u;
  int64_t voxels;
  int64_t raw_bytes;
  hoct_row h;
  int have_zfp;
  zfp_point zg;     /* ZFP at equal guaranteed error */
  zfp_point zm;     /* ZFP at equal measured error */
  int zm_found, zm_top;
  int have_jls;     /* JPEG-LS (CharLS) at NEAR = floor(u), slice by slice */
  size_t jls_bytes;
  double jls_enc_s, jls_dec_s; /* best of runs, one thread */
  int jls_maxerr;
} row;

static row *g_rows;
static int g_nrows, g_caprows;

/* The machine's load average (other work slows every timing here); "?" when unknown. */
static void load_average(char *s, size_t n) {
  snprintf(s, n, "?");
  FILE *f = fopen("/proc/loadavg", "r");
  if (!f) return;
  double a, b, c;
  if (fscanf(f, "%lf %lf %lf", &a, &b, &c) == 3) snprintf(s, n, "%.2f %.2f %.2f", a, b, c);
  fclose(f);
}

static double sample_at(const void *data, hoct_type type, int64_t i) {
  switch (type) {
  case HOCT_UINT8: return ((const uint8_t *)data)[i];
  case HOCT_INT8: return ((const int8_t *)data)[i];
  case HOCT_UINT16: return ((const uint16_t *)data)[i];
  case HOCT_INT16: return ((const int16_t *)data)[i];
  case HOCT_INT32: return ((const int32_t *)data)[i];
  case HOCT_FLOAT32: return ((const float *)data)[i];
  }
  return 0;
}

/* ---- options ------------------------------------------------------------------------- */

static void usage(FILE *f, const char *argv0) {
  fprintf(f,
          "usage: %s [--data DIR] [--scans a,b] [--u list] [--runs N] [--quick] [--threads N] "
          "[--tmp DIR] [DATA_DIR]\n"
          "  defaults: data $HOCT_DATA_DIR or /work/shared/data, scans cthead,tooth,engine,stent,\n"
          "  u 0,1,2,4,8,16, runs 3, threads 2; --quick: runs 1, u 0,4,16\n",
          argv0);
}

static int parse_u_list(const char *s, options *o) {
  char *copy = strdup(s);
  if (!copy) return -1;
  o->nu = 0;
  int bad = 0;
  for (char *tok = strtok(copy, ","); tok; tok = strtok(NULL, ",")) {
    char *end;
    errno = 0;
    double v = strtod(tok, &end);
    if (errno || end == tok || *end || !(v >= 0) || !isfinite(v) || o->nu >= MAX_U) {
      bad = 1;
      break;
    }
    o->u[o->nu++] = v;
  }
  free(copy);
  return bad || o->nu == 0 ? -1 : 0;
}

static int parse_scans(const char *s, options *o) {
  char *copy = strdup(s);
  if (!copy) return -1;
  o->nscans = 0;
  int bad = 0;
  for (char *tok = strtok(copy, ","); tok; tok = strtok(NULL, ",")) {
    if (o->nscans >= MAX_SCANS || strlen(tok) >= 64 || strchr(tok, '/')) {
      bad = 1;
      break;
    }
    o->scans[o->nscans++] = strdup(tok);
  }
  free(copy);
  return bad || o->nscans == 0 ? -1 : 0;
}

static int parse_options(int argc, char **argv, options *o) {
  memset(o, 0, sizeof *o);
  const char *env = getenv("HOCT_DATA_DIR");
  o->data_dir = env && *env ? env : "/work/shared/data";
  env = getenv("TMPDIR");
  o->tmp_dir = env && *env ? env : "/tmp";
  int quick = 0, runs = -1;
  const char *ulist = NULL, *scans = NULL;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int has_val = i + 1 < argc;
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      usage(stdout, argv[0]);
      exit(0);
    } else if (!strcmp(a, "--quick")) {
      quick = 1;
    } else if (!strcmp(a, "--threads") && has_val) {
      o->threads = atoi(argv[++i]);
      if (o->threads < 1 || o->threads > 64) {
        fprintf(stderr, "--threads: expected 1 .. 64, got '%s'\n", argv[i]);
        return -1;
      }
    } else if (!strcmp(a, "--runs") && has_val) {
      char *end;
      long v = strtol(argv[++i], &end, 10);
      if (*end || v < 1 || v > MAX_RUNS) {
        fprintf(stderr, "--runs: expected 1 .. %d, got '%s'\n", MAX_RUNS, argv[i]);
        return -1;
      }
      runs = (int)v;
    } else if (!strcmp(a, "--u") && has_val) {
      ulist = argv[++i];
    } else if (!strcmp(a, "--scans") && has_val) {
      scans = argv[++i];
    } else if (!strcmp(a, "--data") && has_val) {
      o->data_dir = argv[++i];
    } else if (!strcmp(a, "--tmp") && has_val) {
      o->tmp_dir = argv[++i];
    } else if (a[0] == '-') {
      fprintf(stderr, "unknown option or missing value: %s\n", a);
      return -1;
    } else {
      o->data_dir = a;
    }
  }
  o->runs = runs > 0 ? runs : quick ? 1 : 3;
  if (o->threads < 1) o->threads = 2;
  g_threads = o->threads;
  if (parse_u_list(ulist ? ulist : quick ? "0,4,16" : "0,1,2,4,8,16", o)) {
    fprintf(stderr, "--u: expected a comma-separated list of numbers >= 0 (at most %d)\n", MAX_U);
    return -1;
  }
  if (parse_scans(scans ? scans : "cthead,tooth,engine,stent", o)) {
    fprintf(stderr, "--scans: expected a comma-separated list of scan names\n");
    return -1;
  }
  return 0;
}

/* ---- the hoct measurement, in a forked child ------------------------------------------ */

static long maxrss_kb(void) {
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss; /* kilobytes on Linux */
}

static void hoct_measure(const hoct_volume *vol, double u, int runs, int threads, const char *path,
                         hoct_row *r) {
  hoct_error err;
  memset(&err, 0, sizeof err);
  r->base_kb = maxrss_kb();
  hoct_build_opts opts;
  hoct_build_opts_init(&opts);
  opts.u = u;
  opts.threads = threads;
  hoct_tree *t = NULL;
  r->t_total = INFINITY;
  r->cpu_total = INFINITY;
  for (int run = 0; run < runs; run++) {
    double c0 = cpu_now();
    double t0 = now();
    hoct_status st = hoct_tree_build(vol, &opts, &t, &err);
    double t1 = now();
    if (!st) st = hoct_tree_save(t, path, &err);
    double t2 = now();
    double c2 = cpu_now();
    if (st) {
      snprintf(r->msg, sizeof r->msg, "build/save u=%g: %s: %.900s", u, hoct_status_name(st),
               err.msg);
      hoct_tree_free(t);
      return;
    }
    if (run == 0) r->t_first = t2 - t0;
    if (c2 - c0 < r->cpu_total) r->cpu_total = c2 - c0;
    if (t2 - t0 < r->t_total) {
      r->t_total = t2 - t0;
      r->t_build = t1 - t0;
      r->t_save = t2 - t1;
    }
    if (run + 1 < runs) {
      hoct_tree_free(t);
      t = NULL;
    }
  }
  r->peak_kb = maxrss_kb();
  hoct_tree_get_info(t, &r->info);
  hoct_tree_free(t);

  struct stat sb;
  if (stat(path, &sb) != 0) {
    snprintf(r->msg, sizeof r->msg, "stat %.600s: %s", path, strerror(errno));
    return;
  }
  r->file_bytes = (int64_t)sb.st_size;

  /* what the file holds: load it back and decode every sample */
  double t3 = now();
  hoct_tree *lt = NULL;
  hoct_volume *dec = NULL;
  hoct_status st = hoct_tree_open(path, &lt, &err);
  if (!st) hoct_tree_set_threads(lt, threads);
  if (!st) st = hoct_tree_decode_all(lt, &err);
  r->t_load_decode = now() - t3;
  if (!st) st = hoct_tree_decode(lt, &dec, &err);
  hoct_tree_free(lt);
  /* the samples alone (what hoct decode writes), and one 64^3 box in the middle: each from
   * a file just opened */
  const int64_t *d = vol->dims;
  const int64_t all0[3] = {0, 0, 0}, all1[3] = {d[0] - 1, d[1] - 1, d[2] - 1};
  int64_t b0[3], b1[3];
  for (int a = 0; a < 3; a++) {
    int64_t len = d[a] < 64 ? d[a] : 64;
    b0[a] = (d[a] - len) / 2;
    b1[a] = b0[a] + len - 1;
  }
  r->t_decode = r->t_box = INFINITY;
  for (int run = 0; run < runs && !st; run++)
    for (int box = 0; box < 2 && !st; box++) {
      hoct_volume *part = NULL;
      double t4 = now();
      st = hoct_tree_open(path, &lt, &err);
      if (!st) {
        hoct_tree_set_threads(lt, threads);
        st = hoct_tree_decode_box(lt, box ? b0 : all0, box ? b1 : all1, &part, &err);
        hoct_tree_free(lt);
      }
      double dt = now() - t4;
      hoct_volume_free(part);
      double *best = box ? &r->t_box : &r->t_decode;
      if (dt < *best) *best = dt;
    }
  unlink(path);
  if (st) {
    snprintf(r->msg, sizeof r->msg, "load/decode u=%g: %s: %.900s", u, hoct_status_name(st),
             err.msg);
    return;
  }
  if (dec->type != vol->type || dec->dims[0] != vol->dims[0] || dec->dims[1] != vol->dims[1] ||
      dec->dims[2] != vol->dims[2]) {
    snprintf(r->msg, sizeof r->msg, "decoded volume has another type or size");
    hoct_volume_free(dec);
    return;
  }
  int64_t n = hoct_volume_count(vol);
  double maxe = 0, sse = 0;
  int64_t over = 0;
  for (int64_t i = 0; i < n; i++) {
    double e = fabs(sample_at(dec->data, dec->type, i) - sample_at(vol->data, vol->type, i));
    if (e > maxe) maxe = e;
    if (e > u) over++;
    sse += e * e;
  }
  hoct_volume_free(dec);
  r->max_err = maxe;
  r->rmse = sqrt(sse / (double)n);
  r->over_u = over;
  r->ok = 1;
}

static int write_all(int fd, const void *p, size_t n) {
  const char *c = p;
  while (n) {
    ssize_t w = write(fd, c, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return -1;
    c += w;
    n -= (size_t)w;
  }
  return 0;
}

static size_t read_all(int fd, void *p, size_t n) {
  char *c = p;
  size_t got = 0;
  while (got < n) {
    ssize_t r = read(fd, c + got, n - got);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    got += (size_t)r;
  }
  return got;
}

static void hoct_forked(const hoct_volume *vol, double u, int runs, const char *path,
                        hoct_row *r) {
  memset(r, 0, sizeof *r);
  int fd[2];
  if (pipe(fd) != 0) {
    snprintf(r->msg, sizeof r->msg, "pipe: %s", strerror(errno));
    return;
  }
  fflush(stdout);
  fflush(stderr);
  pid_t pid = fork();
  if (pid < 0) {
    snprintf(r->msg, sizeof r->msg, "fork: %s", strerror(errno));
    close(fd[0]);
    close(fd[1]);
    return;
  }
  if (pid == 0) {
    close(fd[0]);
    hoct_row cr;
    memset(&cr, 0, sizeof cr);
    hoct_measure(vol, u, runs, g_threads, path, &cr);
    int bad = write_all(fd[1], &cr, sizeof cr);
    close(fd[1]);
    _exit(bad ? 3 : 0);
  }
  close(fd[1]);
  size_t got = read_all(fd[0], r, sizeof *r);
  close(fd[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  unlink(path); /* in case the child died before removing it */
  if (got != sizeof *r || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    memset(r, 0, sizeof *r);
    if (WIFSIGNALED(status))
      snprintf(r->msg, sizeof r->msg, "u=%g: the measuring child died of signal %d", u,
               WTERMSIG(status));
    else
      snprintf(r->msg, sizeof r->msg, "u=%g: the measuring child failed (exit %d)", u,
               WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  }
  r->msg[sizeof r->msg - 1] = 0;
}

/* ---- ZFP --------------------------------------------------------------------------------- */

typedef struct zfp_ctx {
  zfp_stream *zs;
  zfp_field *fin, *fout;
  const float *in;
  float *out;
  size_t n;
} zfp_ctx;

/* Compresses at tolerance tol (reversible when tol <= 0), timed_runs timed runs after one
 * warm-up (timed_runs = 0: one run, its time kept), then decompresses once and measures the
 * error against the float32 input. */
static int zfp_measure(zfp_ctx *z, double tol, int timed_runs, zfp_point *p) {
  memset(p, 0, sizeof *p);
  p->tol = tol > 0 ? tol : 0;
  if (tol > 0) {
    p->tol_used = zfp_stream_set_accuracy(z->zs, tol);
  } else {
    zfp_stream_set_reversible(z->zs);
    p->reversible = 1;
  }
  size_t cap = zfp_stream_maximum_size(z->zs, z->fin);
  void *buf = malloc(cap);
  if (!buf) return -1;
  bitstream *bs = stream_open(buf, cap);
  zfp_stream_set_bit_stream(z->zs, bs);
  p->c_sec = INFINITY;
  int total = timed_runs > 0 ? timed_runs + 1 : 1;
  for (int r = 0; r < total; r++) {
    zfp_stream_rewind(z->zs);
    double t0 = now();
    size_t bytes = zfp_compress(z->zs, z->fin);
    double t1 = now();
    if (!bytes) {
      stream_close(bs);
      free(buf);
      return -1;
    }
    p->bytes = bytes;
    if ((timed_runs == 0 || r > 0) && t1 - t0 < p->c_sec) p->c_sec = t1 - t0;
  }
  zfp_stream_rewind(z->zs);
  size_t dbytes = zfp_decompress(z->zs, z->fout);
  stream_close(bs);
  free(buf);
  if (!dbytes) return -1;
  double maxe = 0, sse = 0;
  for (size_t i = 0; i < z->n; i++) {
    double e = fabs((double)z->out[i] - (double)z->in[i]);
    if (e > maxe) maxe = e;
    sse += e * e;
  }
  p->max_err = maxe;
  p->rmse = sqrt(sse / (double)z->n);
  return 0;
}

/* ---- output ------------------------------------------------------------------------------ */

static void print_tol(char *s, size_t n, const zfp_point *p) {
  if (p->reversible)
    snprintf(s, n, "rev");
  else
    snprintf(s, n, "%g", p->tol_used);
}

static void print_scan_table(const char *scan, const row *rows, int nrows) {
  printf("\n### %s\n\n", scan);
  printf("| u | u split (nodal+quant) | build+save ms | Mvox/s | CPU Mvox/s | peak MB | meta B/vox "
         "| .hoct bytes | ratio | bits/sample | max err | RMSE | non-leaf share | ZFP tol "
         "| ZFP bytes "
         "| ZFP ratio | ZFP max err | ZFP Mvox/s | (a) ratio / ZFP, equal bound "
         "| ZFP tol at equal err | its max err | its ratio | (b) ratio / ZFP, equal measured err "
         "| speed / ZFP |\n");
  printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---"
         "|---|---|\n");
  for (int i = 0; i < nrows; i++) {
    const row *w = &rows[i];
    const hoct_row *h = &w->h;
    if (!h->ok) {
      printf("| %g | FAILED: %s ||||||||||||||||||||||\n", w->u, h->msg);
      continue;
    }
    double vox = (double)w->voxels;
    double mvs = vox / 1e6 / h->t_total;
    double ratio = (double)w->raw_bytes / (double)h->file_bytes;
    printf("| %g | %g+%g | %.1f | %.1f | %.1f | %.1f | %.3f | %lld | %.2f | %.3f | %g%s | %.3g "
           "| %.3f |",
           w->u, h->info.u_nodal, h->info.u_quant, 1e3 * h->t_total, mvs,
           vox / 1e6 / h->cpu_total,
           (double)(h->peak_kb - h->base_kb) / 1024.0, (double)h->info.metadata_bytes / vox,
           (long long)h->file_bytes, ratio, 8.0 * (double)h->file_bytes / vox, h->max_err,
           h->over_u ? " (OVER u!)" : "", h->rmse, (double)h->info.samples_from_nonleaf / vox);
    if (!w->have_zfp) {
      printf(" - | - | - | - | - | - | - | - | - | - | - |\n");
      continue;
    }
    char tg[32], tm[32];
    print_tol(tg, sizeof tg, &w->zg);
    double zr = (double)w->raw_bytes / (double)w->zg.bytes;
    double zmvs = vox / 1e6 / w->zg.c_sec;
    printf(" %s | %zu | %.2f | %.3g | %.1f | %.3f |", tg, w->zg.bytes, zr, w->zg.max_err, zmvs,
           ratio / zr);
    if (w->zm_found) {
      print_tol(tm, sizeof tm, &w->zm);
      double mr = (double)w->raw_bytes / (double)w->zm.bytes;
      printf(" %s%s | %.3g | %.2f | %.3f |", tm, w->zm_top ? " (ladder top)" : "", w->zm.max_err,
             mr, ratio / mr);
    } else {
      printf(" none | - | - | - |");
    }
    printf(" %.2f |\n", mvs / zmvs);
  }
  printf("\n");
}

static void print_result(const row *w, int runs) {
  const hoct_row *h = &w->h;
  if (!h->ok) {
    printf("RESULT tool=hoct bench=volume op=row scan=%s u=%g ok=0\n", w->scan, w->u);
    return;
  }
  double vox = (double)w->voxels;
  double ratio = (double)w->raw_bytes / (double)h->file_bytes;
  printf("RESULT tool=hoct bench=volume op=row scan=%s type=%s dims=%lldx%lldx%lld u=%g ok=1 "
         "u_nodal=%g u_quant=%g runs=%d build_save_sec=%.6f build_sec=%.6f save_sec=%.6f "
         "mvox_s=%.4g cpu_sec=%.6f cpu_mvox_s=%.4g first_run_sec=%.6f load_decode_sec=%.6f "
         "peak_delta_MB=%.3f peak_MB=%.3f base_MB=%.3f "
         "meta_bytes=%lld meta_bpv=%.4g bytes=%lld info_bytes=%lld ratio=%.4g bps=%.4g "
         "max_err=%g rmse=%.4g over_u=%lld nonleaf_share=%.4g stored_samples=%lld depth=%d",
         w->scan, hoct_type_name(w->type), (long long)h->info.dims[0], (long long)h->info.dims[1],
         (long long)h->info.dims[2], w->u, h->info.u_nodal, h->info.u_quant, runs, h->t_total,
         h->t_build, h->t_save, vox / 1e6 / h->t_total, h->cpu_total,
         vox / 1e6 / h->cpu_total, h->t_first, h->t_load_decode,
         (double)(h->peak_kb - h->base_kb) / 1024.0, (double)h->peak_kb / 1024.0,
         (double)h->base_kb / 1024.0, (long long)h->info.metadata_bytes,
         (double)h->info.metadata_bytes / vox, (long long)h->file_bytes,
         (long long)h->info.compressed_bytes, ratio, 8.0 * (double)h->file_bytes / vox, h->max_err,
         h->rmse, (long long)h->over_u, (double)h->info.samples_from_nonleaf / vox,
         (long long)h->info.stored_samples, h->info.depth);
  if (w->have_zfp) {
    double zr = (double)w->raw_bytes / (double)w->zg.bytes;
    double zmvs = vox / 1e6 / w->zg.c_sec;
    printf(" zfp_mode=%s zfp_tol=%g zfp_bytes=%zu zfp_ratio=%.4g zfp_max_err=%.4g zfp_rmse=%.4g "
           "zfp_c_sec=%.6f zfp_mvox_s=%.4g ratio_vs_zfp_bound=%.4g",
           w->zg.reversible ? "reversible" : "accuracy", w->zg.tol_used, w->zg.bytes, zr,
           w->zg.max_err, w->zg.rmse, w->zg.c_sec, zmvs, ratio / zr);
    if (w->zm_found) {
      double mr = (double)w->raw_bytes / (double)w->zm.bytes;
      printf(" zfp_eq_mode=%s zfp_eq_tol=%g zfp_eq_max_err=%.4g zfp_eq_bytes=%zu zfp_eq_ratio=%.4g "
             "ratio_vs_zfp_measured=%.4g zfp_eq_ladder_top=%d",
             w->zm.reversible ? "reversible" : "accuracy", w->zm.tol_used, w->zm.max_err,
             w->zm.bytes, mr, ratio / mr, w->zm_top);
    }
    printf(" speed_vs_zfp=%.4g", (vox / 1e6 / h->t_total) / zmvs);
  }
  printf("\n");
}

/* ---- one scan ------------------------------------------------------------------------- */

static int add_row(const row *w) {
  if (g_nrows == g_caprows) {
    int cap = g_caprows ? 2 * g_caprows : 64;
    row *p = realloc(g_rows, (size_t)cap * sizeof *p);
    if (!p) return -1;
    g_rows = p;
    g_caprows = cap;
  }
  g_rows[g_nrows++] = *w;
  return 0;
}

/* ---- JPEG-LS (CharLS), the near-lossless codec of DICOM ------------------------------- */

#if HOCT_BENCH_CHARLS
/* Codes the volume slice by slice (z), as DICOM stores it, at NEAR = near, best of runs;
 * samples shifted to unsigned (which changes no difference). 0 when it ran. */
static int jls_measure(const hoct_volume *vol, int near, int runs, row *w) {
  if (vol->type == HOCT_FLOAT32 || vol->type == HOCT_INT32) return -1;
  size_t nx = (size_t)vol->dims[0], ny = (size_t)vol->dims[1], nz = (size_t)vol->dims[2];
  size_t slice = nx * ny, n = slice * nz;
  int bytes = hoct_type_size(vol->type) == 1 ? 1 : 2;
  double lo = 0, hi = 0;
  hoct_volume_range(vol, &lo, &hi);
  int offset = lo < 0 ? (int)-lo : 0;
  unsigned mx = (unsigned)(hi + offset);
  int bits = 2;
  while ((1u << bits) <= mx) bits++;
  if (bytes == 1 && bits > 8) bits = 8;
  unsigned char *src = malloc(n * (size_t)bytes), *dec = malloc(n * (size_t)bytes);
  size_t cap = slice * (size_t)bytes * 2 + 4096;
  unsigned char *enc = malloc(cap * nz);
  size_t *len = malloc(nz * sizeof *len);
  int bad = !src || !dec || !enc || !len;
  for (size_t i = 0; !bad && i < n; i++) {
    unsigned v = (unsigned)((int)sample_at(vol->data, vol->type, (int64_t)i) + offset);
    if (bytes == 1) src[i] = (unsigned char)v;
    else ((uint16_t *)src)[i] = (uint16_t)v;
  }
  double te = INFINITY, td = INFINITY;
  size_t total = 0;
  for (int r = 0; !bad && r < runs; r++) {
    double t0 = now();
    total = 0;
    for (size_t z = 0; z < nz && !bad; z++) {
      charls_jpegls_encoder *e = charls_jpegls_encoder_create();
      charls_frame_info fi = {(uint32_t)nx, (uint32_t)ny, bits, 1};
      if (!e || charls_jpegls_encoder_set_frame_info(e, &fi) ||
          charls_jpegls_encoder_set_near_lossless(e, near) ||
          charls_jpegls_encoder_set_destination_buffer(e, enc + z * cap, cap) ||
          charls_jpegls_encoder_encode_from_buffer(e, src + z * slice * (size_t)bytes,
                                                   slice * (size_t)bytes, 0) ||
          charls_jpegls_encoder_get_bytes_written(e, &len[z]))
        bad = 1;
      total += len[z];
      charls_jpegls_encoder_destroy(e);
    }
    double t1 = now();
    for (size_t z = 0; z < nz && !bad; z++) {
      charls_jpegls_decoder *d = charls_jpegls_decoder_create();
      if (!d || charls_jpegls_decoder_set_source_buffer(d, enc + z * cap, len[z]) ||
          charls_jpegls_decoder_read_header(d) ||
          charls_jpegls_decoder_decode_to_buffer(d, dec + z * slice * (size_t)bytes,
                                                 slice * (size_t)bytes, 0))
        bad = 1;
      charls_jpegls_decoder_destroy(d);
    }
    double t2 = now();
    if (t1 - t0 < te) te = t1 - t0;
    if (t2 - t1 < td) td = t2 - t1;
  }
  int maxerr = 0;
  for (size_t i = 0; !bad && i < n; i++) {
    int a = bytes == 1 ? src[i] : ((uint16_t *)src)[i];
    int b = bytes == 1 ? dec[i] : ((uint16_t *)dec)[i];
    if (abs(a - b) > maxerr) maxerr = abs(a - b);
  }
  free(src);
  free(dec);
  free(enc);
  free(len);
  if (bad) return -1;
  w->have_jls = 1;
  w->jls_bytes = total;
  w->jls_enc_s = te;
  w->jls_dec_s = td;
  w->jls_maxerr = maxerr;
  return 0;
}
#endif

/* hoct against JPEG-LS: bytes and speeds, as ratios */
static void print_jls_table(const char *scan, const row *rows, int nrows) {
  printf("\n### %s: hoct (%d threads) vs JPEG-LS (CharLS, NEAR = u, slice by slice, one "
         "thread)\n\n", scan, g_threads);
  printf("| u | hoct bytes | JPEG-LS bytes | JPEG-LS / hoct bytes | hoct build+save Mvox/s | "
         "CharLS encode Mvox/s | build / encode | hoct open+decode Mvox/s | CharLS decode "
         "Mvox/s | decode / decode | hoct load (tree) Mvox/s | open + 64^3 box ms | box / "
         "decode |\n");
  printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (int k = 0; k < nrows; k++) {
    const row *w = &rows[k];
    if (!w->h.ok || !w->have_jls) {
      printf("| %g | - | - | - | - | - | - | - | - | - | - | - | - |\n", w->u);
      continue;
    }
    double vox = (double)w->voxels / 1e6;
    double hb = vox / w->h.t_total, hd = vox / w->h.t_decode, hl = vox / w->h.t_load_decode;
    double je = vox / w->jls_enc_s, jd = vox / w->jls_dec_s;
    printf("| %g | %lld | %zu | %.3f | %.1f | %.1f | %.2f | %.1f | %.1f | %.2f | %.1f | %.1f | "
           "%.3f |\n",
           w->u, (long long)w->h.file_bytes, w->jls_bytes,
           (double)w->jls_bytes / (double)w->h.file_bytes, hb, je, hb / je, hd, jd, hd / jd, hl,
           1e3 * w->h.t_box, w->h.t_box / w->h.t_decode);
    printf("RESULT tool=hoct bench=volume op=jpegls scan=%s u=%g threads=%d hoct_bytes=%lld "
           "jls_bytes=%zu jls_over_hoct=%.4f hoct_build_mvox=%.2f jls_enc_mvox=%.2f "
           "hoct_decode_mvox=%.2f jls_dec_mvox=%.2f hoct_load_mvox=%.2f box_sec=%.6f "
           "box_over_decode=%.4f jls_maxerr=%d\n",
           scan, w->u, g_threads, (long long)w->h.file_bytes, w->jls_bytes,
           (double)w->jls_bytes / (double)w->h.file_bytes, hb, je, hd, jd, hl, w->h.t_box,
           w->h.t_box / w->h.t_decode, w->jls_maxerr);
  }
}

/* Runs one scan in the scan's own process (see run_scan): prints its table and RESULT lines,
 * writes its rows to out_fd. Returns the number of failed measurements (or guarantee
 * violations); -1 when the scan was skipped. */
static int scan_worker(const options *o, const char *scan, const char *tmpdir, int out_fd) {
  char path[4096];
  snprintf(path, sizeof path, "%s/%s/%s.nhdr", o->data_dir, scan, scan);
  hoct_volume *vol = NULL;
  hoct_error err;
  memset(&err, 0, sizeof err);
  hoct_status st = access(path, R_OK) == 0
                       ? hoct_volume_read(path, NULL, &vol, &err)
                       : hoct_fail(&err, HOCT_ERR_IO, "%s: %s", path, strerror(errno));
  if (st) {
    printf("\n### %s\n\nskipped: %s\n\n", scan, err.msg);
    printf("RESULT tool=hoct bench=volume op=skip scan=%s status=\"%s\"\n", scan,
           hoct_status_name(st));
    fprintf(stderr, "bench_volume: %s: skipped: %s\n", scan, err.msg);
    return -1;
  }
  int64_t n = hoct_volume_count(vol);
  int64_t raw_bytes = n * (int64_t)hoct_type_size(vol->type);
  double vmin, vmax;
  hoct_volume_range(vol, &vmin, &vmax);
  printf("\n# scan %s: %lldx%lldx%lld %s, %.3f Mvoxels, %.3f MB native raw, values %g .. %g\n",
         scan, (long long)vol->dims[0], (long long)vol->dims[1], (long long)vol->dims[2],
         hoct_type_name(vol->type), (double)n / 1e6, (double)raw_bytes / 1e6, vmin, vmax);
  fflush(stdout);

  row rows[MAX_U];
  memset(rows, 0, sizeof rows);
  int failures = 0;

  /* hoct first, while the parent holds nothing but the volume */
  for (int k = 0; k < o->nu; k++) {
    row *w = &rows[k];
    snprintf(w->scan, sizeof w->scan, "%s", scan);
    w->type = vol->type;
    w->u = o->u[k];
    w->voxels = n;
    w->raw_bytes = raw_bytes;
    char hpath[4200];
    snprintf(hpath, sizeof hpath, "%s/%s_u%g.hoct", tmpdir, scan, w->u);
    fprintf(stderr, "bench_volume: %s u=%g: hoct ...\n", scan, w->u);
    hoct_forked(vol, w->u, o->runs, hpath, &w->h);
    if (!w->h.ok) {
      failures++;
      fprintf(stderr, "bench_volume: %s: %s\n", scan, w->h.msg);
    } else if (w->h.over_u) {
      failures++;
      fprintf(stderr, "bench_volume: %s u=%g: %lld decoded samples exceed u (max error %g)\n",
              scan, w->u, (long long)w->h.over_u, w->h.max_err);
    } else if (w->h.file_bytes != w->h.info.compressed_bytes) {
      fprintf(stderr, "bench_volume: %s u=%g: file holds %lld bytes, tree info says %lld\n", scan,
              w->u, (long long)w->h.file_bytes, (long long)w->h.info.compressed_bytes);
    }
  }

  /* ZFP on float32 (the integer types are exact in float32); the conversion is not timed */
  zfp_ctx z;
  memset(&z, 0, sizeof z);
  z.n = (size_t)n;
  float *in = malloc(z.n * sizeof *in);
  z.out = malloc(z.n * sizeof *z.out);
  z.in = in;
  int zfp_ok = in && z.out;
  if (zfp_ok) {
    for (size_t i = 0; i < z.n; i++) in[i] = (float)sample_at(vol->data, vol->type, (int64_t)i);
    z.fin = zfp_field_3d(in, zfp_type_float, (size_t)vol->dims[0], (size_t)vol->dims[1],
                         (size_t)vol->dims[2]);
    z.fout = zfp_field_3d(z.out, zfp_type_float, (size_t)vol->dims[0], (size_t)vol->dims[1],
                          (size_t)vol->dims[2]);
    z.zs = zfp_stream_open(NULL);
    zfp_ok = z.fin && z.fout && z.zs && zfp_stream_set_execution(z.zs, zfp_exec_serial);
  }
  zfp_point pts[MAX_ZFP_POINTS];
  int npts = 0;
  if (zfp_ok) {
    fprintf(stderr, "bench_volume: %s: zfp ...\n", scan);
    /* at equal guaranteed error: tolerance u (reversible at u = 0), timed */
    for (int k = 0; k < o->nu && zfp_ok; k++) {
      if (zfp_measure(&z, o->u[k], o->runs, &rows[k].zg)) zfp_ok = 0;
      rows[k].have_zfp = zfp_ok;
      if (zfp_ok) pts[npts++] = rows[k].zg;
    }
    /* the ladder, untimed, for the comparison at equal measured error */
    zfp_point p;
    if (zfp_ok && !zfp_measure(&z, 0, 0, &p)) pts[npts++] = p;
    for (int e = LADDER_LO; e <= LADDER_HI && zfp_ok; e++) {
      if (zfp_measure(&z, ldexp(1.0, e), 0, &p)) zfp_ok = 0;
      else pts[npts++] = p;
    }
  }
  if (!zfp_ok) {
    fprintf(stderr, "bench_volume: %s: ZFP failed; its columns are left empty\n", scan);
    for (int k = 0; k < o->nu; k++) rows[k].have_zfp = 0;
    failures++;
  }
  /* top rung's error, to flag a hoct error beyond the ladder */
  double top_err = 0;
  for (int i = 0; i < npts; i++)
    if (pts[i].max_err > top_err) top_err = pts[i].max_err;
  for (int k = 0; k < o->nu && zfp_ok; k++) {
    row *w = &rows[k];
    if (!w->h.ok) continue;
    int best = -1;
    for (int i = 0; i < npts; i++) {
      if (pts[i].max_err > w->h.max_err) continue;
      if (best < 0 || pts[i].max_err > pts[best].max_err ||
          (pts[i].max_err == pts[best].max_err && pts[i].bytes < pts[best].bytes))
        best = i;
    }
    if (best >= 0) {
      w->zm = pts[best];
      w->zm_found = 1;
      w->zm_top = pts[best].max_err == top_err && w->h.max_err > top_err;
    }
  }
#if HOCT_BENCH_CHARLS
  fprintf(stderr, "bench_volume: %s: JPEG-LS ...\n", scan);
  for (int k = 0; k < o->nu; k++)
    if (jls_measure(vol, (int)floor(o->u[k]), o->runs, &rows[k]) == 0 &&
        rows[k].jls_maxerr > o->u[k]) {
      fprintf(stderr, "bench_volume: %s u=%g: JPEG-LS max error %d\n", scan, o->u[k],
              rows[k].jls_maxerr);
      failures++;
    }
#endif
  if (z.zs) zfp_stream_close(z.zs);
  if (z.fin) zfp_field_free(z.fin);
  if (z.fout) zfp_field_free(z.fout);
  free(in);
  free(z.out);
  hoct_volume_free(vol);

  print_scan_table(scan, rows, o->nu);
  print_jls_table(scan, rows, o->nu);
  for (int k = 0; k < o->nu; k++) print_result(&rows[k], o->runs);
  fflush(stdout);
  int count = o->nu;
  if (write_all(out_fd, &count, sizeof count) ||
      write_all(out_fd, rows, (size_t)count * sizeof *rows))
    failures++;
  return failures;
}

/* Each scan runs in a process of its own, forked from this one, which never holds a volume:
 * it reads the scan as the CLI would, then forks one child per measurement, so that every
 * child starts with the memory state of a program that has just read the volume (fork resets
 * the high-water mark to the memory then resident), and no heap left over from an earlier
 * scan hides what a build allocates. Returns as scan_worker does. */
static int run_scan(const options *o, const char *scan, const char *tmpdir) {
  int fd[2];
  if (pipe(fd) != 0) {
    fprintf(stderr, "bench_volume: pipe: %s\n", strerror(errno));
    return 1;
  }
  fflush(stdout);
  fflush(stderr);
  pid_t pid = fork();
  if (pid < 0) {
    fprintf(stderr, "bench_volume: fork: %s\n", strerror(errno));
    close(fd[0]);
    close(fd[1]);
    return 1;
  }
  if (pid == 0) {
    close(fd[0]);
    int f = scan_worker(o, scan, tmpdir, fd[1]);
    close(fd[1]);
    fflush(stdout);
    fflush(stderr);
    _exit(f < 0 ? 10 : f > 0 ? 1 : 0);
  }
  close(fd[1]);
  int failures = 0, count = 0;
  if (read_all(fd[0], &count, sizeof count) == sizeof count) {
    for (int k = 0; k < count && k < MAX_U; k++) {
      row w;
      if (read_all(fd[0], &w, sizeof w) != sizeof w) {
        failures++;
        break;
      }
      if (add_row(&w)) failures++;
    }
  }
  close(fd[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 10) return -1;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    if (WIFSIGNALED(status))
      fprintf(stderr, "bench_volume: %s: the scan's process died of signal %d\n", scan,
              WTERMSIG(status));
    failures++;
  }
  return failures;
}

/* ---- targets ------------------------------------------------------------------------ */

static void print_targets(void) {
  /* 1: build + save >= 100 Mvox/s on one core for 16-bit data */
  int n1 = 0, p1 = 0;
  double w1 = INFINITY;
  char where1[128] = "-";
  /* 2: metadata <= 1 byte per voxel */
  int n2 = 0, p2 = 0;
  double w2 = 0;
  char where2[128] = "-";
  /* 3: at u >= 1, .hoct bytes <= ZFP bytes at tolerance u (all four scans are CT) */
  int n3 = 0, p3 = 0;
  double w3 = INFINITY;
  char where3[128] = "-";
  for (int i = 0; i < g_nrows; i++) {
    const row *w = &g_rows[i];
    if (!w->h.ok) continue;
    double vox = (double)w->voxels;
    if (w->type == HOCT_UINT16 || w->type == HOCT_INT16) {
      double mvs = vox / 1e6 / w->h.t_total;
      n1++;
      p1 += mvs >= 100;
      if (mvs < w1) {
        w1 = mvs;
        snprintf(where1, sizeof where1, "%s u=%g", w->scan, w->u);
      }
    }
    double m = (double)w->h.info.metadata_bytes / vox;
    n2++;
    p2 += m <= 1;
    if (m > w2) {
      w2 = m;
      snprintf(where2, sizeof where2, "%s u=%g", w->scan, w->u);
    }
    if (w->u >= 1 && w->have_zfp) {
      double rel = (double)w->zg.bytes / (double)w->h.file_bytes; /* >= 1 passes */
      n3++;
      p3 += w->h.file_bytes <= (int64_t)w->zg.bytes;
      if (rel < w3) {
        w3 = rel;
        snprintf(where3, sizeof where3, "%s u=%g", w->scan, w->u);
      }
    }
  }
  /* 4: bytes <= JPEG-LS's at every u; 5: the median row's JPEG-LS / hoct >= 1.15; 6: build
   * and decode at least as fast as CharLS encodes and decodes */
  int n4 = 0, p4 = 0, n6 = 0, p6 = 0;
  double w4 = INFINITY, rel[4096], w6 = INFINITY;
  char where4[128] = "-", where6[128] = "-";
  for (int i = 0; i < g_nrows; i++) {
    const row *w = &g_rows[i];
    if (!w->h.ok || !w->have_jls) continue;
    double r = (double)w->jls_bytes / (double)w->h.file_bytes;
    if (n4 < 4096) rel[n4] = r;
    n4++;
    p4 += r >= 1;
    if (r < w4) {
      w4 = r;
      snprintf(where4, sizeof where4, "%s u=%g", w->scan, w->u);
    }
    double sb = w->jls_enc_s / w->h.t_total, sd = w->jls_dec_s / w->h.t_decode;
    double sw = sb < sd ? sb : sd;
    n6++;
    p6 += sw >= 1;
    if (sw < w6) {
      w6 = sw;
      snprintf(where6, sizeof where6, "%s u=%g (%s)", w->scan, w->u, sb < sd ? "build" : "decode");
    }
  }
  /* 7: decoding >= 100 Mvox/s; 8: open + one 64^3 box <= 5 % of a whole decode; 9: peak
   * memory of a build (the child holds the input too) <= 2x raw + 64 MiB */
  int n7 = 0, p7 = 0, p8 = 0, p9 = 0;
  double w7 = INFINITY, w8 = 0, w9 = 0;
  char where7[128] = "-", where8[128] = "-", where9[128] = "-";
  for (int i = 0; i < g_nrows; i++) {
    const row *w = &g_rows[i];
    if (!w->h.ok) continue;
    double mvs = (double)w->voxels / 1e6 / w->h.t_decode, bx = w->h.t_box / w->h.t_decode;
    double mem = (double)w->h.peak_kb * 1024.0 / (2.0 * (double)w->raw_bytes + 64.0 * 1048576.0);
    n7++;
    p7 += mvs >= 100;
    p8 += bx <= 0.05;
    p9 += mem <= 1;
    if (mvs < w7) {
      w7 = mvs;
      snprintf(where7, sizeof where7, "%s u=%g", w->scan, w->u);
    }
    if (bx > w8) {
      w8 = bx;
      snprintf(where8, sizeof where8, "%s u=%g", w->scan, w->u);
    }
    if (mem > w9) {
      w9 = mem;
      snprintf(where9, sizeof where9, "%s u=%g", w->scan, w->u);
    }
  }
  double med = 0;
  int m4 = n4 < 4096 ? n4 : 4096;
  for (int i = 1; i < m4; i++) /* insertion sort: a few dozen rows */
    for (int j = i; j > 0 && rel[j - 1] > rel[j]; j--) {
      double tmp = rel[j];
      rel[j] = rel[j - 1];
      rel[j - 1] = tmp;
    }
  if (m4) med = m4 % 2 ? rel[m4 / 2] : 0.5 * (rel[m4 / 2 - 1] + rel[m4 / 2]);
  char load[64];
  load_average(load, sizeof load);
  printf("\n### targets\n\n(load average at the end: %s)\n\n", load);
  printf("| target | rows checked | rows passing | worst row | worst value | verdict |\n");
  printf("|---|---|---|---|---|---|\n");
  printf("| build+save >= 100 Mvox/s, one core, 16-bit scans | %d | %d | %s | %.1f Mvox/s | %s |\n",
         n1, p1, where1, n1 ? w1 : 0.0, n1 == 0 ? "not checked" : p1 == n1 ? "PASS" : "FAIL");
  printf("| metadata <= 1 byte per voxel | %d | %d | %s | %.3f B/voxel | %s |\n", n2, p2, where2,
         w2, n2 == 0 ? "not checked" : p2 == n2 ? "PASS" : "FAIL");
  printf("| u >= 1: .hoct <= ZFP bytes at tolerance u (CT scans) | %d | %d | %s | ZFP/hoct bytes "
         "%.3f | %s |\n",
         n3, p3, where3, n3 ? w3 : 0.0, n3 == 0 ? "not checked" : p3 == n3 ? "PASS" : "FAIL");
  printf("| .hoct bytes <= JPEG-LS bytes at NEAR = u | %d | %d | %s | JPEG-LS/hoct bytes %.3f | "
         "%s |\n",
         n4, p4, where4, n4 ? w4 : 0.0, n4 == 0 ? "not checked" : p4 == n4 ? "PASS" : "FAIL");
  printf("| median row: JPEG-LS / hoct bytes >= 1.15 | %d | %d | median | %.3f | %s |\n", n4,
         n4 && med >= 1.15, med, n4 == 0 ? "not checked" : med >= 1.15 ? "PASS" : "FAIL");
  printf("| build+save and load+decode at least as fast as CharLS encode and decode | %d | %d | "
         "%s | CharLS time / hoct time %.3f | %s |\n",
         n6, p6, where6, n6 ? w6 : 0.0, n6 == 0 ? "not checked" : p6 == n6 ? "PASS" : "FAIL");
  printf("| open + decode >= 100 Mvox/s (%d threads) | %d | %d | %s | %.1f Mvox/s | %s |\n",
         g_threads, n7, p7, where7, n7 ? w7 : 0.0,
         n7 == 0 ? "not checked" : p7 == n7 ? "PASS" : "FAIL");
  printf("| open + one 64^3 box <= 5 %% of open + decode | %d | %d | %s | %.3f | %s |\n", n7, p8,
         where8, w8, n7 == 0 ? "not checked" : p8 == n7 ? "PASS" : "FAIL");
  printf("| build peak RSS <= 2x raw + 64 MiB (input included) | %d | %d | %s | %.3f of the "
         "bound | %s |\n",
         n7, p9, where9, w9, n7 == 0 ? "not checked" : p9 == n7 ? "PASS" : "FAIL");
  printf("RESULT tool=hoct bench=volume op=target name=decode_100mvox checked=%d pass=%d "
         "worst=%.4g\n", n7, p7, n7 ? w7 : 0.0);
  printf("RESULT tool=hoct bench=volume op=target name=box_5pct checked=%d pass=%d worst=%.4g\n",
         n7, p8, w8);
  printf("RESULT tool=hoct bench=volume op=target name=build_peak checked=%d pass=%d "
         "worst=%.4g\n", n7, p9, w9);
  printf("RESULT tool=hoct bench=volume op=target name=le_jpegls_bytes checked=%d pass=%d "
         "worst_jls_over_hoct=%.4g median=%.4g\n",
         n4, p4, n4 ? w4 : 0.0, med);
  printf("RESULT tool=hoct bench=volume op=target name=speed_vs_charls checked=%d pass=%d "
         "worst=%.4g\n",
         n6, p6, n6 ? w6 : 0.0);
  printf("RESULT tool=hoct bench=volume op=target name=build_100mvox_16bit checked=%d pass=%d "
         "worst=%.4g\n",
         n1, p1, n1 ? w1 : 0.0);
  printf("RESULT tool=hoct bench=volume op=target name=meta_1bpv checked=%d pass=%d worst=%.4g\n",
         n2, p2, w2);
  printf("RESULT tool=hoct bench=volume op=target name=le_zfp_bytes_u_ge_1 checked=%d pass=%d "
         "worst_zfp_over_hoct=%.4g\n",
         n3, p3, n3 ? w3 : 0.0);
}

static void print_header(const options *o) {
  struct utsname un;
  char cpu[256] = "unknown";
  FILE *f = fopen("/proc/cpuinfo", "r");
  if (f) {
    char line[512];
    while (fgets(line, sizeof line, f)) {
      if (!strncmp(line, "model name", 10)) {
        char *c = strchr(line, ':');
        if (c) {
          c++;
          while (*c == ' ') c++;
          c[strcspn(c, "\n")] = 0;
          snprintf(cpu, sizeof cpu, "%s", c);
        }
        break;
      }
    }
    fclose(f);
  }
  if (uname(&un) != 0) memset(&un, 0, sizeof un);
  time_t t = time(NULL);
  char when[64];
  strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S UTC", gmtime(&t));
  printf("# bench_volume: hoct volume encoding vs ZFP, measured in the same run\n");
  char load[64];
  load_average(load, sizeof load);
  printf("# %s; %s %s; CPU %s; %ld online CPUs; load average %s; %s\n", when, un.sysname,
         un.release, cpu, sysconf(_SC_NPROCESSORS_ONLN), load, zfp_version_string);
  printf("# data %s; .hoct files written to %s; runs %d (best of runs kept, hoct and ZFP)\n",
         o->data_dir, o->tmp_dir, o->runs);
  printf("# e0 (the nodal error) is computed exactly, from the original samples, for every "
         "node at or above the terminal cut (below it: e0 of the decoded volume + u, an upper "
         "bound).\n");
  printf("# hoct: hoct_tree_build(u, other options default) + hoct_tree_save on one thread, from "
         "the volume in memory to the written .hoct (the save includes fsync), in a forked child "
         "per (scan, u); runs after the first reuse the heap the first one freed "
         "(first_run_sec in RESULT is the first). Mvox/s = voxels / (build+save), wall clock; "
         "CPU Mvox/s = voxels / the least CPU time of a run (less sensitive to a busy "
         "machine; the fsync wait is not CPU time).\n");
  printf("# peak MB: the child's ru_maxrss after the timed runs minus its ru_maxrss at start "
         "(the volume already in memory), i.e. the memory the build and save add.\n");
  printf("# .hoct bytes: stat of the whole file; ratio = native raw bytes / file bytes; "
         "max err, RMSE: the file loaded back, decoded, every sample compared with the "
         "original.\n");
  printf("# meta B/vox = metadata_bytes (per-node arrays in memory) / voxels; non-leaf share = "
         "samples_from_nonleaf / voxels.\n");
  printf("# ZFP: the volume as float32, serial, fixed-accuracy at tolerance u (reversible mode at "
         "u = 0), compress time best of runs after a warm-up (into a reused buffer); ZFP rounds "
         "tolerances down to powers of two.\n");
  printf("# (a) = hoct ratio / ZFP ratio at tolerance u (equal guaranteed max error); (b) = hoct "
         "ratio / ratio of the ZFP run whose measured max error is the closest to, not above, "
         "hoct's, over the ladder reversible, 2^%d .. 2^%d; speed / ZFP = hoct Mvox/s / ZFP "
         "compress Mvox/s.\n",
         LADDER_LO, LADDER_HI);
  printf("RESULT tool=hoct bench=volume op=info zfp=\"%s\" runs=%d cpus=%ld\n", ZFP_VERSION_STRING,
         o->runs, sysconf(_SC_NPROCESSORS_ONLN));
}

int main(int argc, char **argv) {
  options o;
  if (parse_options(argc, argv, &o)) {
    usage(stderr, argv[0]);
    return 2;
  }
  char tmpl[4096];
  snprintf(tmpl, sizeof tmpl, "%s/hoct_bench_XXXXXX", o.tmp_dir);
  char *tmpdir = mkdtemp(tmpl);
  if (!tmpdir) {
    fprintf(stderr, "bench_volume: cannot make a folder in %s: %s\n", o.tmp_dir, strerror(errno));
    return 1;
  }
  print_header(&o);
  int failures = 0, done = 0;
  for (int s = 0; s < o.nscans; s++) {
    int f = run_scan(&o, o.scans[s], tmpdir);
    if (f >= 0) {
      done++;
      failures += f;
    }
  }
  rmdir(tmpdir);
  print_targets();
  for (int s = 0; s < o.nscans; s++) free(o.scans[s]);
  free(g_rows);
  if (!done) {
    fprintf(stderr, "bench_volume: no scan found under %s\n", o.data_dir);
    return 1;
  }
  if (failures) fprintf(stderr, "bench_volume: %d measurement(s) failed\n", failures);
  return failures ? 1 : 0;
}
