/* bench_slabs: reading a large volume slab by slab (hoct/slab.h) against reading it whole
 * (hoct_volume_read, the peer: what every build does today), in the same run: wall time
 * (the best of --repeat runs) and peak resident memory, each measured in a child process of
 * its own (ru_maxrss from wait4), for a NRRD with detached raw data (mapped) and a gzip
 * NRRD (inflated).
 *
 *   bench_slabs [--slices N] [--slab K] [--repeat R] [--dir DIR]
 *
 * The volume, 1024 x 1024 x N uint16 (default N = 256: 512 MiB), is written a slice at a
 * time into DIR (default $TMPDIR or /tmp) and removed at the end; slabs of K slices
 * (default 8: 16 MiB). Every sample read by slabs is summed, so the reads are not optimised
 * away and both readers are seen to agree. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <zlib.h>
#include "hoct.h"

#define NX 1024
#define NY 1024

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static uint16_t at(int64_t i, int64_t j, int64_t k) {
  return (uint16_t)((i * 3 + j * 5 + k * 7) % 4096 + ((i ^ j) & 15));
}

static int write_files(const char *nhdr, const char *raw, const char *gz, int64_t nz) {
  static uint16_t s[NX * NY];
  static unsigned char zo[1 << 18];
  FILE *h = fopen(nhdr, "w"), *r = fopen(raw, "wb"), *g = fopen(gz, "wb");
  if (!h || !r || !g) return 0;
  const char *slash = strrchr(raw, '/');
  fprintf(h, "NRRD0004\ntype: uint16\ndimension: 3\nsizes: %d %d %lld\nendian: little\n"
          "encoding: raw\ndata file: %s\n\n", NX, NY, (long long)nz, slash ? slash + 1 : raw);
  fprintf(g, "NRRD0004\ntype: uint16\ndimension: 3\nsizes: %d %d %lld\nendian: little\n"
          "encoding: gzip\n\n", NX, NY, (long long)nz);
  z_stream zs;
  memset(&zs, 0, sizeof zs);
  if (deflateInit2(&zs, 1, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) return 0;
  for (int64_t k = 0; k < nz; k++) {
    for (int64_t j = 0; j < NY; j++)
      for (int64_t i = 0; i < NX; i++) s[j * NX + i] = at(i, j, k);
    if (fwrite(s, sizeof s, 1, r) != 1) return 0;
    zs.next_in = (unsigned char *)s;
    zs.avail_in = sizeof s;
    int fl = k == nz - 1 ? Z_FINISH : Z_NO_FLUSH, rc;
    do {
      zs.next_out = zo;
      zs.avail_out = sizeof zo;
      rc = deflate(&zs, fl);
      if (fwrite(zo, 1, sizeof zo - zs.avail_out, g) != sizeof zo - zs.avail_out) return 0;
    } while (zs.avail_out == 0 || (fl == Z_FINISH && rc != Z_STREAM_END));
  }
  deflateEnd(&zs);
  return fclose(h) == 0 && fclose(r) == 0 && fclose(g) == 0;
}

/* In the child: reads `path` whole (slab 0) or by slabs of `slab` slices; writes the sum of
 * the samples to fd. */
static int child(const char *path, int64_t slab, int fd) {
  hoct_error err;
  uint64_t sum = 0;
  if (slab == 0) {
    hoct_volume *v;
    if (hoct_volume_read(path, NULL, &v, &err)) {
      fprintf(stderr, "%s\n", err.msg);
      return 1;
    }
    const uint16_t *p = v->data;
    for (int64_t i = 0, n = hoct_volume_count(v); i < n; i++) sum += p[i];
    hoct_volume_free(v);
  } else {
    hoct_slab_reader *r;
    if (hoct_slab_reader_open(path, NULL, &r, &err)) {
      fprintf(stderr, "%s\n", err.msg);
      return 1;
    }
    int64_t nz = hoct_slab_reader_info(r)->dims[2];
    size_t sb = hoct_slab_reader_slice_bytes(r);
    uint16_t *buf = malloc(sb * (size_t)slab);
    for (int64_t z = 0; z < nz && buf; z += slab) {
      int64_t z1 = z + slab > nz ? nz : z + slab;
      if (hoct_slab_reader_read(r, z, z1, buf, sb * (size_t)slab, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        return 1;
      }
      for (size_t i = 0, n = sb / 2 * (size_t)(z1 - z); i < n; i++) sum += buf[i];
    }
    free(buf);
    hoct_slab_reader_close(r);
  }
  return write(fd, &sum, sizeof sum) == sizeof sum ? 0 : 1;
}

/* One measured run in a child: seconds, peak RSS in MiB, and the sum. */
static int run(const char *path, int64_t slab, double *secs, double *mib, uint64_t *sum) {
  int p[2];
  if (pipe(p) != 0) return 0;
  double t0 = now();
  pid_t pid = fork();
  if (pid == 0) {
    close(p[0]);
    _exit(child(path, slab, p[1]));
  }
  close(p[1]);
  int status = 0;
  struct rusage ru;
  if (pid < 0 || wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) ||
      WEXITSTATUS(status) != 0 || read(p[0], sum, sizeof *sum) != sizeof *sum) {
    close(p[0]);
    return 0;
  }
  *secs = now() - t0;
  *mib = ru.ru_maxrss / 1024.0;
  close(p[0]);
  return 1;
}

int main(int argc, char **argv) {
  int64_t nz = 256, slab = 8;
  int repeat = 3;
  const char *dir = getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--slices") && i + 1 < argc) nz = atoll(argv[++i]);
    else if (!strcmp(argv[i], "--slab") && i + 1 < argc) slab = atoll(argv[++i]);
    else if (!strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--dir") && i + 1 < argc) dir = argv[++i];
    else {
      fprintf(stderr, "usage: bench_slabs [--slices N] [--slab K] [--repeat R] [--dir DIR]\n");
      return 2;
    }
  }
  if (nz < 2 || slab < 1 || repeat < 1) return 2;
  char nhdr[4096], raw[4096], gz[4096];
  snprintf(nhdr, sizeof nhdr, "%s/bench_slabs_%d.nhdr", dir, (int)getpid());
  snprintf(raw, sizeof raw, "%s/bench_slabs_%d.raw", dir, (int)getpid());
  snprintf(gz, sizeof gz, "%s/bench_slabs_%d.nrrd", dir, (int)getpid());
  double mb = (double)NX * NY * 2 * nz / (1 << 20);
  printf("volume %d x %d x %lld uint16 (%.0f MiB), slabs of %lld slices (%.0f MiB), best of %d\n",
         NX, NY, (long long)nz, mb, (long long)slab, (double)NX * NY * 2 * slab / (1 << 20),
         repeat);
  if (!write_files(nhdr, raw, gz, nz)) {
    fprintf(stderr, "bench_slabs: cannot write the files in %s\n", dir);
    remove(nhdr), remove(raw), remove(gz);
    return 1;
  }
  int ok = 1;
  const char *names[2] = {"NRRD raw (detached)", "NRRD gzip"};
  const char *paths[2] = {nhdr, gz};
  printf("%-20s %12s %12s %12s %12s %8s %8s\n", "file", "whole s", "whole MiB", "slabs s",
         "slabs MiB", "time x", "RSS x");
  for (int f = 0; f < 2 && ok; f++) {
    double best[2] = {1e30, 1e30}, peak[2] = {0, 0};
    uint64_t sums[2] = {0, 0};
    for (int rep = 0; rep < repeat && ok; rep++)
      for (int w = 0; w < 2 && ok; w++) {
        double s = 0, m = 0;
        ok = run(paths[f], w ? slab : 0, &s, &m, &sums[w]);
        if (s < best[w]) best[w] = s;
        if (m > peak[w]) peak[w] = m;
      }
    if (!ok) break;
    if (sums[0] != sums[1]) {
      fprintf(stderr, "bench_slabs: %s: the readers disagree\n", names[f]);
      ok = 0;
      break;
    }
    printf("%-20s %12.3f %12.1f %12.3f %12.1f %8.2f %8.3f\n", names[f], best[0], peak[0],
           best[1], peak[1], best[1] / best[0], peak[1] / peak[0]);
  }
  remove(nhdr), remove(raw), remove(gz);
  if (!ok) fprintf(stderr, "bench_slabs: a run failed\n");
  return ok ? 0 : 1;
}
