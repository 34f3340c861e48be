/* bench_large: issue 16's benchmark, a scan larger than memory. A 16-bit volume (default
 * 1024^3, 2 GiB) is built by the hoct program unbounded (the peer: what a build does today)
 * and with --memory BOUND, then a surface is extracted from the built file, and the MPI
 * build runs at 1, 2 and 4 ranks. Every run is a child process (fork + exec) of its own:
 * wall time, and peak resident memory from wait4's ru_maxrss.
 *
 *   bench_large [--n N] [--u U] [--memory-list 512MiB,1GiB] [--iso V] [--threads T]
 *               [--ranks 1,2,4] [--runs R] [--hoct PATH] [--dir DIR] [--keep]
 *
 *   --n N            the volume is N^3 uint16 (default 1024: 2 GiB; N >= 16)
 *   --u U            the builds' -u (default 4)
 *   --memory-list L  the bounds given to hoct build --memory, as hoct spells them (default
 *                    512MiB,1GiB; suffixes K, M, G, T with or without "iB", binary)
 *   --iso V          hoct surface's isovalue (default 1500: the phantom's bone)
 *   --threads T      hoct's --threads for the single-process builds and the surface (default 2)
 *   --ranks L        the MPI rows' rank counts (default 1,2,4; each rank gets --threads 1)
 *   --runs R         runs per row; the least wall time and the largest peak RSS are kept
 *                    (default 1)
 *   --hoct PATH      the hoct program (default: ../hoct beside this program, as in the build
 *                    tree, else the path CMake compiled in); hoct-mpi is looked for beside it
 *   --dir DIR        where the volume, the .hoct files and the mesh go (default $TMPDIR, else
 *                    /tmp); all removed at the end unless --keep
 *
 * The volume is a procedural CT-like phantom (nested ellipsoids of soft tissue, bone, brain
 * and ventricles, dense inclusions, partial-volume edges about 1.5 voxels wide, a smooth
 * variation of a few tens of units and seeded noise of sd 3), the same object at every N. It
 * is written a slice at a time as a NRRD with detached raw data, so this program never holds
 * more than a slice. DIR must have room for 3 x the raw size.
 *
 * Targets (issue 16): a bounded build's peak RSS <= bound + 64 MiB, its time <= 1.3 x the
 * unbounded build's, and its file the same bytes as the unbounded one; 2 MPI ranks >= 1.7 x
 * faster than 1. A hoct without --memory (getopt's "unrecognized option") gives "--memory:
 * not in this hoct" rows, no hoct-mpi beside hoct gives "not built" rows; neither is a
 * failure. Exit status: 0 when every run that could run worked and every file compared had
 * the same bytes (missed time and memory targets do not change it), 1 otherwise, 2 on a
 * usage error. */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <sys/time.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>
#include "clock.h"

#define MIB (1024.0 * 1024.0)
#define SLACK_MIB 64.0 /* the constant over the bound */
#define MAXLIST 16

/* ---- the phantom ------------------------------------------------------------------- */

typedef struct {
  double c[3], r[3]; /* centre and radii on [-1, 1]^3 */
  double value;      /* what the inside is painted with, over what is below it */
} ellipsoid;

/* Painted in order, each over the ones before it (air is 24). */
static const ellipsoid g_phantom[] = {
    {{0, 0, 0}, {0.86, 0.72, 0.92}, 1040},         /* body: soft tissue */
    {{0, 0.02, 0.04}, {0.78, 0.65, 0.85}, 1900},   /* skull, outer surface */
    {{0, 0.03, 0.05}, {0.71, 0.58, 0.78}, 1065},   /* brain */
    {{-0.16, 0.05, 0.1}, {0.1, 0.26, 0.16}, 1008}, /* ventricles */
    {{0.16, 0.05, 0.1}, {0.1, 0.26, 0.16}, 1008},
    {{0.3, -0.35, -0.3}, {0.07, 0.07, 0.07}, 3000}, /* dense inclusions (teeth, an implant) */
    {{-0.28, -0.4, -0.34}, {0.06, 0.05, 0.09}, 2600},
    {{0.05, 0.3, 0.45}, {0.12, 0.09, 0.07}, 1300}, /* a lesion */
};
#define NELL ((int)(sizeof g_phantom / sizeof g_phantom[0]))

static uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

/* Writes slice k of the N^3 phantom into s (n * n samples). Every sample depends only on
 * its (i, j, k) and n, so slices can be written in any order. cx/sx: per-i tables. */
static void phantom_slice(int64_t n, int64_t k, const double *cx, const double *sx,
                          uint16_t *s) {
  double h = 2.0 / (double)n, z = (2.0 * (double)k + 1.0) / (double)n - 1.0;
  double ramp = 1.5 * h; /* partial-volume edge width */
  double sz = 22.0 * sin(4.7 * z + 1.1);
  for (int64_t j = 0; j < n; j++) {
    double y = (2.0 * (double)j + 1.0) / (double)n - 1.0, cy = cos(2.3 * y - 0.4);
    double ayz[NELL], rmin[NELL], lim[NELL];
    int live[NELL];
    for (int e = 0; e < NELL; e++) {
      const ellipsoid *E = &g_phantom[e];
      double qy = (y - E->c[1]) / E->r[1], qz = (z - E->c[2]) / E->r[2];
      rmin[e] = fmin(E->r[0], fmin(E->r[1], E->r[2]));
      lim[e] = 1.0 + 2.0 * ramp / rmin[e]; /* beyond this f the ramp is 0 */
      ayz[e] = qy * qy + qz * qz;
      live[e] = ayz[e] < lim[e] * lim[e];
    }
    uint16_t *row = s + j * n;
    for (int64_t i = 0; i < n; i++) {
      double v = 24.0, body = 0;
      for (int e = 0; e < NELL; e++) {
        if (!live[e]) continue;
        const ellipsoid *E = &g_phantom[e];
        double qx = (cx[i] - E->c[0]) / E->r[0], f2 = qx * qx + ayz[e];
        if (f2 >= lim[e] * lim[e]) continue;
        double d = (sqrt(f2) - 1.0) * rmin[e]; /* about the signed distance */
        double t = 0.5 - d / ramp;
        t = t < 0 ? 0 : t > 1 ? 1 : t;
        v += t * (E->value - v);
        if (e == 0) body = t;
      }
      v += body * (40.0 * sx[i] * cy + sz); /* smooth variation, inside the body */
      uint64_t r = mix64((uint64_t)((k * n + j) * n + i) ^ 0x5eed0016ull);
      double noise = ((double)(r & 255) + (double)(r >> 8 & 255) + (double)(r >> 16 & 255) +
                      (double)(r >> 24 & 255) - 510.0) / 49.0; /* sd about 3 */
      long q = lrint(v + noise);
      row[i] = (uint16_t)(q < 0 ? 0 : q > 65535 ? 65535 : q);
    }
  }
}

/* NHDR + raw, a slice at a time; 0 and a message on failure. */
static int write_volume(const char *nhdr, const char *raw, int64_t n) {
  uint16_t *s = malloc((size_t)(n * n) * sizeof *s);
  double *cx = malloc((size_t)n * sizeof *cx), *sx = malloc((size_t)n * sizeof *sx);
  FILE *h = fopen(nhdr, "w"), *r = fopen(raw, "wb");
  int ok = s && cx && sx && h && r;
  if (!ok) fprintf(stderr, "bench_large: cannot write %s / %s: %s\n", nhdr, raw, strerror(errno));
  for (int64_t i = 0; ok && i < n; i++) {
    cx[i] = (2.0 * (double)i + 1.0) / (double)n - 1.0;
    sx[i] = sin(3.1 * cx[i] + 0.5);
  }
  if (ok) {
    const char *slash = strrchr(raw, '/');
    ok = fprintf(h, "NRRD0004\ntype: uint16\ndimension: 3\nsizes: %lld %lld %lld\n"
                    "spacings: 1 1 1\nendian: little\nencoding: raw\ndata file: %s\n\n",
                 (long long)n, (long long)n, (long long)n, slash ? slash + 1 : raw) > 0;
  }
  /* little-endian on disk whatever the host */
  const uint16_t one = 1;
  int swap = *(const unsigned char *)&one == 0;
  for (int64_t k = 0; ok && k < n; k++) {
    phantom_slice(n, k, cx, sx, s);
    if (swap)
      for (int64_t i = 0; i < n * n; i++) s[i] = (uint16_t)(s[i] << 8 | s[i] >> 8);
    if (fwrite(s, sizeof *s, (size_t)(n * n), r) != (size_t)(n * n)) {
      fprintf(stderr, "bench_large: writing %s: %s\n", raw, strerror(errno));
      ok = 0;
    }
    if (ok && n >= 512 && (k + 1) % (n / 8) == 0)
      fprintf(stderr, "bench_large: volume %lld / %lld slices\n", (long long)(k + 1), (long long)n);
  }
  if (h && fclose(h) != 0 && ok) {
    fprintf(stderr, "bench_large: writing %s: %s\n", nhdr, strerror(errno));
    ok = 0;
  }
  if (r && fclose(r) != 0 && ok) {
    fprintf(stderr, "bench_large: writing %s: %s\n", raw, strerror(errno));
    ok = 0;
  }
  free(s), free(cx), free(sx);
  return ok;
}

/* ---- children ---------------------------------------------------------------------- */

typedef struct {
  int ran;         /* the child was started and waited for */
  int ok;          /* it exited with status 0 */
  int unknown_opt; /* it refused an option (exit 2, getopt's "unrecognized option") */
  double secs, rss_mib;
  char tail[1600]; /* the end of its stdout + stderr */
} result;

/* The last bytes of the log, from a line start where one is near. */
static void read_tail(const char *log, char *out, size_t cap) {
  out[0] = 0;
  FILE *f = fopen(log, "rb");
  if (!f) return;
  fseek(f, 0, SEEK_END);
  long sz = ftell(f), from = sz > (long)cap - 1 ? sz - (long)cap + 1 : 0;
  fseek(f, from, SEEK_SET);
  size_t m = fread(out, 1, cap - 1, f);
  out[m] = 0;
  fclose(f);
  char *nl = from > 0 ? strchr(out, '\n') : NULL;
  if (nl) memmove(out, nl + 1, strlen(nl + 1) + 1);
}

/* Runs argv (argv[0] a path, or a name looked up in PATH) with stdout and stderr into log;
 * `opt`, if not NULL, is the option whose refusal is recognised as "not in this hoct". */
/* read + build + save seconds from hoct build --json's report in log; 0 if absent */
static double json_build_secs(const char *log) {
  FILE *f = fopen(log, "r");
  if (!f) return 0;
  static char buf[1 << 16];
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = 0;
  const char *sec = strstr(buf, "\"seconds\"");
  if (!sec) return 0;
  double sum = 0;
  static const char *keys[] = {"\"read\":", "\"build\":", "\"save\":"};
  for (int i = 0; i < 3; i++) {
    const char *k = strstr(sec, keys[i]);
    if (!k) return 0;
    sum += atof(k + strlen(keys[i]));
  }
  return sum;
}

static void run_child(char *const argv[], const char *log, const char *opt, result *r) {
  memset(r, 0, sizeof *r);
  fflush(stdout), fflush(stderr);
  double t0 = now();
  pid_t pid = fork();
  if (pid == 0) {
    int fd = open(log, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0 || dup2(fd, 1) < 0 || dup2(fd, 2) < 0) _exit(127);
    close(fd);
    int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, 0), close(devnull);
    execvp(argv[0], argv);
    fprintf(stderr, "bench_large: cannot run %s: %s\n", argv[0], strerror(errno));
    _exit(127);
  }
  if (pid < 0) {
    snprintf(r->tail, sizeof r->tail, "fork: %s", strerror(errno));
    return;
  }
  int status = 0;
  struct rusage ru;
  memset(&ru, 0, sizeof ru);
  pid_t w;
  while ((w = wait4(pid, &status, 0, &ru)) < 0 && errno == EINTR) {}
  r->secs = now() - t0;
  if (w != pid) {
    snprintf(r->tail, sizeof r->tail, "wait4: %s", strerror(errno));
    return;
  }
  r->ran = 1;
  r->rss_mib = (double)ru.ru_maxrss / 1024.0; /* KiB on Linux */
  r->ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  read_tail(log, r->tail, sizeof r->tail);
  if (!WIFEXITED(status)) {
    size_t m = strlen(r->tail);
    snprintf(r->tail + m, sizeof r->tail - m, "%s(killed by signal %d)", m ? "\n" : "",
             WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  }
  if (opt && WIFEXITED(status) && WEXITSTATUS(status) == 2 && strstr(r->tail, opt) &&
      (strstr(r->tail, "unrecognized option") || strstr(r->tail, "unrecognised option") ||
       strstr(r->tail, "unknown option")))
    r->unknown_opt = 1;
}

static void print_tail(const char *what, const result *r) {
  fprintf(stderr, "bench_large: %s failed; the end of its output:\n", what);
  const char *p = r->tail;
  while (*p) {
    const char *e = strchr(p, '\n');
    int len = e ? (int)(e - p) : (int)strlen(p);
    fprintf(stderr, "  | %.*s\n", len, p);
    p += len + (e != NULL);
  }
}

/* 1 same bytes, 0 different, -1 cannot read one of them. */
static int same_bytes(const char *a, const char *b) {
  FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
  static unsigned char ba[1 << 20], bb[1 << 20];
  int res = fa && fb ? 1 : -1;
  while (res == 1) {
    size_t na = fread(ba, 1, sizeof ba, fa), nb = fread(bb, 1, sizeof bb, fb);
    if (na != nb || memcmp(ba, bb, na) != 0) res = 0;
    else if (na == 0) break;
  }
  if (res == 1 && (ferror(fa) || ferror(fb))) res = -1;
  if (fa) fclose(fa);
  if (fb) fclose(fb);
  return res;
}

/* ---- rows -------------------------------------------------------------------------- */

enum { ROW_RAN, ROW_FAILED, ROW_NO_OPTION, ROW_NOT_BUILT, ROW_NO_MPIRUN };

typedef struct {
  char name[64];
  int state;
  double secs, rss_mib;
  double bound_mib; /* bounded rows; 0 otherwise */
  int ranks;        /* MPI rows; 0 otherwise */
  int same;         /* 1, 0, -1 unreadable, -2 not compared */
} row;

/* A run of a row that builds a file: its time and memory, and on the first run whether the
 * file is the unbounded one's bytes; 1 when it is not. */
static int took(row *w, const result *r, int rep, const char *unb, const char *out) {
  w->secs = fmin(w->secs, r->secs);
  w->rss_mib = fmax(w->rss_mib, r->rss_mib);
  if (rep > 0) return 0;
  w->same = same_bytes(unb, out);
  if (w->same == 1) return 0;
  fprintf(stderr, "bench_large: %s: %s\n", w->name,
          w->same == 0 ? "not the same bytes as the unbounded build"
                       : "cannot read the files to compare them");
  return 1;
}

static row g_rows[3 * MAXLIST + 4];
static int g_nrows;

/* The bound in MiB from "512MiB", "1GiB", "2G", "1048576"; 0 if it is not a size. */
static double parse_size(const char *s) {
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (end == s || errno || !(v > 0)) return 0;
  double mul = 1.0 / MIB;
  if (*end) {
    switch (*end) {
    case 'k': case 'K': mul = 1.0 / 1024.0; break;
    case 'm': case 'M': mul = 1.0; break;
    case 'g': case 'G': mul = 1024.0; break;
    case 't': case 'T': mul = 1024.0 * 1024.0; break;
    default: return 0;
    }
    end++;
    if (*end == 'i' && end[1] == 'B') end += 2;
    else if (*end == 'B') end++;
  }
  return *end ? 0 : v * mul;
}

/* Splits a comma list in place; the number of items, or -1 when there are too many. */
static int split(char *s, char **items) {
  int n = 0;
  for (char *p = strtok(s, ","); p; p = strtok(NULL, ",")) {
    if (n == MAXLIST) return -1;
    items[n++] = p;
  }
  return n;
}

static int executable(const char *p) { return access(p, X_OK) == 0; }

static int in_path(const char *name) {
  const char *path = getenv("PATH");
  if (!path) return 0;
  char buf[4096];
  for (const char *p = path; *p;) {
    const char *e = strchr(p, ':');
    size_t len = e ? (size_t)(e - p) : strlen(p);
    snprintf(buf, sizeof buf, "%.*s/%s", (int)len, len ? p : ".", name);
    if (executable(buf)) return 1;
    p += len + (e != NULL);
  }
  return 0;
}

/* MemAvailable from /proc/meminfo, 0 where it is not known. */
static double mem_available_mib(void) {
  FILE *f = fopen("/proc/meminfo", "r");
  char line[256];
  double kb = 0;
  while (f && fgets(line, sizeof line, f))
    if (sscanf(line, "MemAvailable: %lf kB", &kb) == 1) break;
  if (f) fclose(f);
  return kb / 1024.0;
}

static void usage(FILE *f) {
  fprintf(f, "usage: bench_large [--n N] [--u U] [--memory-list 512MiB,1GiB] [--iso V] "
             "[--threads T]\n                   [--ranks 1,2,4] [--runs R] [--hoct PATH] "
             "[--dir DIR] [--keep]\n");
}

static const char *verdict(int checked, int pass) {
  return checked == 0 ? "not measured" : pass == checked ? "PASS" : "FAIL";
}

int main(int argc, char **argv) {
  int64_t n = 1024;
  double u = 4, iso = 1500;
  int threads = 2, runs = 1, keep = 0;
  char mem_arg[1024] = "512MiB,1GiB", ranks_arg[256] = "1,2,4";
  const char *hoct = NULL;
  const char *dir = getenv("TMPDIR") && *getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    char *end = NULL;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(stdout);
      return 0;
    } else if (!strcmp(a, "--keep")) {
      keep = 1;
      continue;
    } else if (!v) {
      usage(stderr);
      return 2;
    } else if (!strcmp(a, "--n")) n = strtoll(v, &end, 10);
    else if (!strcmp(a, "--u")) u = strtod(v, &end);
    else if (!strcmp(a, "--iso")) iso = strtod(v, &end);
    else if (!strcmp(a, "--threads")) threads = (int)strtol(v, &end, 10);
    else if (!strcmp(a, "--runs")) runs = (int)strtol(v, &end, 10);
    else if (!strcmp(a, "--memory-list")) snprintf(mem_arg, sizeof mem_arg, "%s", v);
    else if (!strcmp(a, "--ranks")) snprintf(ranks_arg, sizeof ranks_arg, "%s", v);
    else if (!strcmp(a, "--hoct")) hoct = v;
    else if (!strcmp(a, "--dir")) dir = v;
    else {
      fprintf(stderr, "bench_large: unknown option '%s'\n", a);
      usage(stderr);
      return 2;
    }
    if (end && *end) {
      fprintf(stderr, "bench_large: %s '%s': not a number\n", a, v);
      return 2;
    }
    i++;
  }
  char *mems[MAXLIST], *rk[MAXLIST];
  int nmem = split(mem_arg, mems), nrk = split(ranks_arg, rk);
  double bounds[MAXLIST];
  int ranks[MAXLIST];
  if (n < 16 || n > 8192 || !(u >= 0) || threads < 1 || threads > 64 || runs < 1 || nmem < 0 ||
      nrk < 0) {
    fprintf(stderr, "bench_large: want N in 16 .. 8192, U >= 0, T in 1 .. 64, R >= 1 and at "
                    "most %d list items\n", MAXLIST);
    return 2;
  }
  for (int i = 0; i < nmem; i++)
    if (!(bounds[i] = parse_size(mems[i]))) {
      fprintf(stderr, "bench_large: --memory-list: '%s' is not a size (e.g. 512MiB, 1GiB)\n",
              mems[i]);
      return 2;
    }
  for (int i = 0; i < nrk; i++)
    if ((ranks[i] = atoi(rk[i])) < 1 || ranks[i] > 256) {
      fprintf(stderr, "bench_large: --ranks: '%s' is not a rank count (1 .. 256)\n", rk[i]);
      return 2;
    }

  /* the programs */
  char hbuf[PATH_MAX], mpi[PATH_MAX + 32];
  if (!hoct) {
    char self[4000];
    ssize_t m = readlink("/proc/self/exe", self, sizeof self - 1);
    if (m > 0) {
      self[m] = 0;
      char *slash = strrchr(self, '/');
      if (slash) *slash = 0;
      char up[4096 + 16];
      snprintf(up, sizeof up, "%s/../hoct", self);
      if (executable(up) && realpath(up, hbuf)) hoct = hbuf;
    }
#ifdef HOCT_BENCH_HOCT
    if (!hoct && executable(HOCT_BENCH_HOCT)) hoct = HOCT_BENCH_HOCT;
#endif
    if (!hoct) {
      fprintf(stderr, "bench_large: no hoct program beside this one; give --hoct PATH\n");
      return 1;
    }
  } else if (!executable(hoct)) {
    fprintf(stderr, "bench_large: --hoct %s: not an executable file\n", hoct);
    return 1;
  }
  {
    snprintf(mpi, sizeof mpi, "%s", hoct);
    char *slash = strrchr(mpi, '/');
    snprintf(slash ? slash + 1 : mpi, sizeof mpi - (size_t)(slash ? slash + 1 - mpi : 0),
             "hoct-mpi");
  }
  int have_mpi = executable(mpi), have_mpirun = in_path("mpirun");

  /* room on the disk */
  double raw_bytes = 2.0 * (double)n * (double)n * (double)n;
  struct statvfs fs;
  if (statvfs(dir, &fs) != 0) {
    fprintf(stderr, "bench_large: --dir %s: %s\n", dir, strerror(errno));
    return 1;
  }
  double avail = (double)fs.f_bavail * (double)fs.f_frsize;
  if (avail < 3 * raw_bytes) {
    fprintf(stderr, "bench_large: %s has %.0f MiB free; a %lld^3 run needs 3 x the raw %.0f MiB "
                    "= %.0f MiB (give --dir DIR or a smaller --n)\n", dir, avail / MIB,
            (long long)n, raw_bytes / MIB, 3 * raw_bytes / MIB);
    return 1;
  }

  char base[4096], nhdr[4200], raw[4200], unb[4200], out[4200], ply[4200], log[4200];
  snprintf(base, sizeof base, "%s/bench_large_%d", dir, (int)getpid());
  snprintf(nhdr, sizeof nhdr, "%s.nhdr", base);
  snprintf(raw, sizeof raw, "%s.raw", base);
  snprintf(unb, sizeof unb, "%s_unbounded.hoct", base);
  snprintf(ply, sizeof ply, "%s_mesh.ply", base);
  snprintf(log, sizeof log, "%s.log", base);

  struct utsname un;
  double load[3] = {0, 0, 0};
  if (uname(&un) != 0) snprintf(un.machine, sizeof un.machine, "?");
  if (getloadavg(load, 3) < 0) load[0] = -1;
  long pages = sysconf(_SC_PHYS_PAGES), psz = sysconf(_SC_PAGE_SIZE);
  printf("# bench_large: a %lld^3 uint16 volume (%.0f MiB), hoct build -u %g --threads %d\n\n",
         (long long)n, raw_bytes / MIB, u, threads);
  printf("machine %s %s, %ld cores, %.1f GiB memory, load average %.2f; hoct: %s\n",
         un.sysname, un.machine, sysconf(_SC_NPROCESSORS_ONLN),
         pages > 0 && psz > 0 ? (double)pages * (double)psz / (MIB * 1024) : 0.0, load[0], hoct);
  double avail_mib = mem_available_mib();
  if (avail_mib > 0 && avail_mib < 5 * raw_bytes / MIB) /* measured: 4.2 x at 512^3 */
    printf("WARNING: %.0f MiB of memory available; the unbounded build needs about 4 to 5 x "
           "the raw volume (%.0f MiB)\n", avail_mib, 5 * raw_bytes / MIB);
  printf("runs per row: %d (least wall time, largest peak RSS); files in %s\n", runs, dir);
  printf("peer: the unbounded build in the same run; its time is the read, build and save of "
         "its --json report (not the read-back check it then does, which a bounded build "
         "skips); its peak RSS includes that check. Other rows: the whole command\n\n");

  fprintf(stderr, "bench_large: writing the volume %s ...\n", nhdr);
  double t0 = now();
  int ok = write_volume(nhdr, raw, n);
  double t_write = now() - t0;
  if (!ok) {
    remove(nhdr), remove(raw);
    return 1;
  }
  printf("volume written in %.1f s (procedural phantom, smooth plus noise)\n\n", t_write);

  char us[32], ts[16], is[32];
  snprintf(us, sizeof us, "%g", u);
  snprintf(ts, sizeof ts, "%d", threads);
  snprintf(is, sizeof is, "%g", iso);
  int failures = 0;

  /* 1. unbounded: the peer of every other row */
  row *ur = &g_rows[g_nrows++];
  snprintf(ur->name, sizeof ur->name, "build unbounded");
  ur->same = -2;
  ur->secs = INFINITY;
  for (int rep = 0; rep < runs; rep++) {
    char *av[] = {(char *)hoct, "build", nhdr, "-u", us, "-o", unb, "--threads", ts, "--json",
                  NULL};
    result r;
    fprintf(stderr, "bench_large: %s (run %d) ...\n", ur->name, rep + 1);
    remove(unb);
    run_child(av, log, NULL, &r);
    if (!r.ok) {
      print_tail("hoct build (unbounded)", &r);
      remove(nhdr), remove(raw), remove(unb), remove(log);
      return 1;
    }
    /* the command's read, build and save, without the decode and compare it adds to check
     * the file (the bounded build does not decode back) */
    double own = json_build_secs(log);
    ur->secs = fmin(ur->secs, own > 0 ? own : r.secs);
    ur->rss_mib = fmax(ur->rss_mib, r.rss_mib);
  }
  ur->state = ROW_RAN;

  /* 2. bounded */
  for (int b = 0; b < nmem; b++) {
    row *w = &g_rows[g_nrows++];
    snprintf(w->name, sizeof w->name, "build --memory %s", mems[b]);
    w->bound_mib = bounds[b];
    w->same = -2;
    w->secs = INFINITY;
    w->state = ROW_RAN;
    snprintf(out, sizeof out, "%s_memory_%s.hoct", base, mems[b]);
    for (int rep = 0; rep < runs && w->state == ROW_RAN; rep++) {
      char *av[] = {(char *)hoct, "build", nhdr, "-u", us, "-o", out, "--threads", ts,
                    "--memory", mems[b], NULL};
      result r;
      fprintf(stderr, "bench_large: %s (run %d) ...\n", w->name, rep + 1);
      remove(out);
      run_child(av, log, "--memory", &r);
      if (r.unknown_opt) {
        w->state = ROW_NO_OPTION;
      } else if (!r.ok) {
        print_tail(w->name, &r);
        w->state = ROW_FAILED;
        failures++;
      } else
        failures += took(w, &r, rep, unb, out);
    }
    if (!keep) remove(out);
  }

  /* 3. surface from the built file */
  row *sr = &g_rows[g_nrows++];
  snprintf(sr->name, sizeof sr->name, "surface --iso %g", iso);
  sr->same = -2;
  sr->secs = INFINITY;
  sr->state = ROW_RAN;
  for (int rep = 0; rep < runs && sr->state == ROW_RAN; rep++) {
    char *av[] = {(char *)hoct, "surface", unb, "--iso", is, "-o", ply, "--threads", ts, NULL};
    result r;
    fprintf(stderr, "bench_large: %s (run %d) ...\n", sr->name, rep + 1);
    remove(ply);
    run_child(av, log, NULL, &r);
    if (!r.ok) {
      print_tail("hoct surface", &r);
      sr->state = ROW_FAILED;
      failures++;
    } else {
      sr->secs = fmin(sr->secs, r.secs);
      sr->rss_mib = fmax(sr->rss_mib, r.rss_mib);
    }
  }
  struct stat st;
  double ply_mib = stat(ply, &st) == 0 ? (double)st.st_size / MIB : 0;
  if (!keep) remove(ply);

  /* 4. MPI: mpirun -np R hoct-mpi build ..., one thread a rank */
  for (int k = 0; k < nrk; k++) {
    row *w = &g_rows[g_nrows++];
    snprintf(w->name, sizeof w->name, "MPI build, %d rank%s", ranks[k], ranks[k] > 1 ? "s" : "");
    w->ranks = ranks[k];
    w->same = -2;
    w->secs = INFINITY;
    w->state = !have_mpi ? ROW_NOT_BUILT : !have_mpirun ? ROW_NO_MPIRUN : ROW_RAN;
    snprintf(out, sizeof out, "%s_mpi%d.hoct", base, ranks[k]);
    for (int rep = 0; rep < runs && w->state == ROW_RAN; rep++) {
      char np[16];
      snprintf(np, sizeof np, "%d", ranks[k]);
      char *av[16];
      int a = 0;
      av[a++] = "mpirun";
      if (geteuid() == 0) av[a++] = "--allow-run-as-root";
      av[a++] = "--oversubscribe";
      av[a++] = "-np", av[a++] = np, av[a++] = mpi, av[a++] = "build", av[a++] = nhdr;
      av[a++] = "-u", av[a++] = us, av[a++] = "-o", av[a++] = out;
      av[a++] = "--threads", av[a++] = "1", av[a] = NULL;
      result r;
      fprintf(stderr, "bench_large: %s (run %d) ...\n", w->name, rep + 1);
      remove(out);
      run_child(av, log, NULL, &r);
      if (!r.ok) {
        print_tail(w->name, &r);
        w->state = ROW_FAILED;
        failures++;
      } else
        failures += took(w, &r, rep, unb, out);
    }
    if (!keep) remove(out);
  }

  /* the table */
  double t_unb = ur->secs, t_mpi1 = 0;
  for (int i = 0; i < g_nrows; i++)
    if (g_rows[i].ranks == 1 && g_rows[i].state == ROW_RAN) t_mpi1 = g_rows[i].secs;
  printf("| row | wall s | peak RSS MiB | RSS / (bound + 64 MiB) | time / unbounded | same "
         "bytes | note |\n|---|---|---|---|---|---|---|\n");
  for (int i = 0; i < g_nrows; i++) {
    const row *w = &g_rows[i];
    if (w->state != ROW_RAN) {
      const char *why = w->state == ROW_FAILED      ? "FAILED (output above)"
                        : w->state == ROW_NO_OPTION ? "--memory: not in this hoct"
                        : w->state == ROW_NOT_BUILT ? "not built (no hoct-mpi beside hoct)"
                                                    : "no mpirun in PATH";
      printf("| %s | - | - | - | - | - | %s |\n", w->name, why);
      continue;
    }
    char rel[32] = "-", same[8] = "-", note[96] = "";
    if (w->bound_mib > 0)
      snprintf(rel, sizeof rel, "%.3f", w->rss_mib / (w->bound_mib + SLACK_MIB));
    if (w->same != -2) snprintf(same, sizeof same, "%s", w->same == 1 ? "yes" : w->same == 0 ? "no" : "?");
    if (i == 0) snprintf(note, sizeof note, "peer; RSS / raw volume %.2f", w->rss_mib * MIB / raw_bytes);
    else if (w->ranks > 1 && t_mpi1 > 0)
      snprintf(note, sizeof note, "%.2fx faster than 1 rank", t_mpi1 / w->secs);
    else if (w->ranks == 0 && w->bound_mib == 0)
      snprintf(note, sizeof note, "from the unbounded file; mesh %.1f MiB", ply_mib);
    printf("| %s | %.2f | %.1f | %s | %.3f | %s | %s |\n", w->name, w->secs, w->rss_mib, rel,
           w->secs / t_unb, same, note);
  }

  printf("\n");
  for (int i = 0; i < g_nrows; i++) {
    const row *w = &g_rows[i];
    if (w->state != ROW_RAN)
      printf("RESULT tool=hoct bench=large op=row name=\"%s\" ok=0 state=%s\n", w->name,
             w->state == ROW_FAILED      ? "failed"
             : w->state == ROW_NO_OPTION ? "no_memory_option"
             : w->state == ROW_NOT_BUILT ? "not_built"
                                         : "no_mpirun");
    else
      printf("RESULT tool=hoct bench=large op=row name=\"%s\" ok=1 n=%lld u=%g wall_sec=%.4f "
             "peak_rss_mib=%.1f bound_mib=%.0f ranks=%d time_over_unbounded=%.4f "
             "same_bytes=%d\n",
             w->name, (long long)n, u, w->secs, w->rss_mib, w->bound_mib, w->ranks,
             w->secs / t_unb, w->same);
  }

  /* the targets */
  int c1 = 0, p1 = 0, c2 = 0, p2 = 0, c3 = 0, p3 = 0, c4 = 0, p4 = 0;
  double worst1 = 0, worst2 = 0, speed2 = 0;
  for (int i = 0; i < g_nrows; i++) {
    const row *w = &g_rows[i];
    if (w->state != ROW_RAN) continue;
    if (w->bound_mib > 0) {
      double m = w->rss_mib / (w->bound_mib + SLACK_MIB), t = w->secs / t_unb;
      c1++, p1 += m <= 1, worst1 = fmax(worst1, m);
      c2++, p2 += t <= 1.3, worst2 = fmax(worst2, t);
    }
    if (w->same != -2) c3++, p3 += w->same == 1;
    if (w->ranks == 2 && t_mpi1 > 0) c4++, speed2 = t_mpi1 / w->secs, p4 += speed2 >= 1.7;
  }
  printf("\n| target (issue 16) | rows measured | passing | worst | verdict |\n|---|---|---|---|---|\n");
  printf("| bounded build: peak RSS <= bound + 64 MiB | %d | %d | %.3f of it | %s |\n", c1, p1,
         worst1, verdict(c1, p1));
  printf("| bounded build: time <= 1.3 x unbounded | %d | %d | %.3f x | %s |\n", c2, p2, worst2,
         verdict(c2, p2));
  printf("| bounded and MPI files: same bytes as unbounded | %d | %d | - | %s |\n", c3, p3,
         verdict(c3, p3));
  printf("| MPI: 2 ranks >= 1.7 x faster than 1 (%ld cores here) | %d | %d | %.2f x | %s |\n",
         sysconf(_SC_NPROCESSORS_ONLN), c4, p4, speed2, verdict(c4, p4));
  printf("RESULT tool=hoct bench=large op=target name=rss_bound checked=%d pass=%d worst=%.4g\n",
         c1, p1, worst1);
  printf("RESULT tool=hoct bench=large op=target name=time_1.3 checked=%d pass=%d worst=%.4g\n",
         c2, p2, worst2);
  printf("RESULT tool=hoct bench=large op=target name=same_bytes checked=%d pass=%d\n", c3, p3);
  printf("RESULT tool=hoct bench=large op=target name=mpi2_1.7 checked=%d pass=%d speedup=%.4g\n",
         c4, p4, speed2);
  printf("\nOn %ld shared cores the MPI rows show what a laptop gets; on a cluster each rank "
         "would also bring its own memory bandwidth, page cache and disk, so the bound holds "
         "per node.\n\n", sysconf(_SC_NPROCESSORS_ONLN));

  if (keep) printf("kept: %s, %s, %s\n", nhdr, raw, unb);
  else remove(nhdr), remove(raw), remove(unb);
  remove(log);
  if (failures) fprintf(stderr, "bench_large: %d failure(s)\n", failures);
  return failures ? 1 : 0;
}
