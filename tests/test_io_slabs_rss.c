/* Memory of the slab reader: reading a volume slab by slab keeps the peak resident set under
 * the slab plus a constant, whatever the file's size. Files written here, a slice at a time
 * (the test itself never holds a volume): 256 MiB raw uint16 (read with pread), 64 MiB of
 * gzip NRRD (the inflated path, read forward then once backwards) and 64 MiB raw float32
 * with NaN read as the minimum (the pass over every sample at open). Every sample read is
 * checked against the formula that wrote it. The peak is VmHWM, reset before each phase
 * (util/rss.c). */
#include <math.h>
#include <string.h>
#include <zlib.h>
#include "testutil.h"
#include "util/util.h"

#define NX 1024
#define NY 1024
#define MiB ((int64_t)1 << 20)
/* What the reader may hold besides the caller's slab (hoct/slab.h: under 5 MiB: the 4 MiB
 * buffer of the pass at open, zlib's state and 320 KiB of buffers), and 1 MiB of slack for
 * the allocator and stdio. */
#if defined(__SANITIZE_ADDRESS__)
/* AddressSanitizer keeps freed blocks in its quarantine, resident: the pass's buffer is still
 * there when the slab is allocated */
#define SLACK (14 * MiB)
#else
#define SLACK (6 * MiB)
#endif

static uint16_t u16_at(int64_t i, int64_t j, int64_t k) {
  return (uint16_t)(i * 7 + j * 13 + k * 101 + ((i * j) >> 6));
}
static float f32_at(int64_t i, int64_t j, int64_t k) {
  if (i == 100 && j == 200 && k == 3) return NAN;
  return (float)(i - j) * 0.25f + (float)k;
}

static int can_reset;

static int64_t start_phase(void) {
  can_reset = util_peak_rss_reset() == 0;
  return util_rss() >= 0 ? util_rss() : util_peak_rss();
}

static void end_phase(const char *what, int64_t base, int64_t slab) {
  int64_t peak = util_peak_rss(), grew = peak - base;
  printf("%s: peak RSS %.1f MiB over the %.1f MiB before (slab %.1f MiB, bound slab + %lld "
         "MiB)%s\n", what, (double)grew / MiB, (double)base / MiB, (double)slab / MiB,
         (long long)(SLACK / MiB), can_reset ? "" : " (peak not resettable: whole life)");
  CHECKF(peak > 0 && grew <= slab + SLACK, "%s: peak grew by %lld bytes, more than %lld", what,
         (long long)grew, (long long)(slab + SLACK));
}

/* Reads slabs of `per` slices in order and checks every sample; returns the bad ones. */
static int64_t read_all(hoct_slab_reader *r, int64_t nz, int64_t per, void *buf, int fl,
                        float lo) {
  hoct_error err;
  int64_t bad = 0;
  for (int64_t z = 0; z < nz; z += per) {
    int64_t z1 = z + per > nz ? nz : z + per;
    size_t cap = (size_t)(z1 - z) * hoct_slab_reader_slice_bytes(r);
    REQUIRE_OK(hoct_slab_reader_read(r, z, z1, buf, cap, &err), err);
    for (int64_t k = z; k < z1; k++)
      for (int64_t j = 0; j < NY; j++)
        for (int64_t i = 0; i < NX; i++) {
          int64_t at = ((k - z) * NY + j) * NX + i;
          if (fl) {
            float want = f32_at(i, j, k);
            if (isnan(want)) want = lo;
            bad += ((const float *)buf)[at] != want;
          } else {
            bad += ((const uint16_t *)buf)[at] != u16_at(i, j, k);
          }
        }
  }
  return bad;
}

int main(void) {
  static uint16_t slice[NX * NY];
  static float fslice[NX * NY];
  hoct_error err;
  const uint16_t one = 1;
  if (*(const unsigned char *)&one != 1) {
    printf("SKIP: the files are written in this machine's order, read as little-endian\n");
    return 77;
  }

  /* 1. raw uint16, 1024 x 1024 x 128 = 256 MiB, slabs of 4 slices (8 MiB), pread */
  const char *raw = hoct_test_path("big.raw");
  FILE *fp = fopen(raw, "wb");
  CHECK(fp != NULL);
  if (!fp) return hoct_test_done("test_io_slabs_rss");
  for (int64_t k = 0; k < 128; k++) {
    for (int64_t j = 0; j < NY; j++)
      for (int64_t i = 0; i < NX; i++) slice[j * NX + i] = u16_at(i, j, k);
    CHECK(fwrite(slice, sizeof slice, 1, fp) == 1);
  }
  CHECK(fclose(fp) == 0);
  {
    hoct_raw_desc d = {{NX, NY, 128}, HOCT_UINT16, {1, 1, 1}, 0, 0};
    hoct_read_opts o = {0};
    o.raw = &d;
    int64_t base = start_phase(), slab = 4 * NX * NY * 2;
    hoct_slab_reader *r;
    REQUIRE_OK(hoct_slab_reader_open(raw, &o, &r, &err), err);
    void *buf = malloc((size_t)slab);
    CHECKF(read_all(r, 128, 4, buf, 0, 0) == 0, "raw: wrong samples");
    free(buf);
    hoct_slab_reader_close(r);
    end_phase("raw 256 MiB (pread)", base, slab);
  }
  remove(raw);

  /* 2. NRRD gzip, 1024 x 1024 x 32 uint16 = 64 MiB, slabs of 2 slices, forward then back */
  const char *gzp = hoct_test_path("big_gz.nrrd");
  fp = fopen(gzp, "wb");
  fprintf(fp, "NRRD0004\ntype: uint16\ndimension: 3\nsizes: %d %d 32\nendian: little\n"
          "encoding: gzip\n\n", NX, NY);
  z_stream zs;
  memset(&zs, 0, sizeof zs);
  CHECK(deflateInit2(&zs, 1, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) == Z_OK);
  static unsigned char zout[1 << 18];
  for (int64_t k = 0; k < 32; k++) {
    for (int64_t j = 0; j < NY; j++)
      for (int64_t i = 0; i < NX; i++) slice[j * NX + i] = u16_at(i, j, k);
    zs.next_in = (unsigned char *)slice;
    zs.avail_in = sizeof slice;
    int flush = k == 31 ? Z_FINISH : Z_NO_FLUSH, rc;
    do {
      zs.next_out = zout;
      zs.avail_out = sizeof zout;
      rc = deflate(&zs, flush);
      fwrite(zout, 1, sizeof zout - zs.avail_out, fp);
    } while (zs.avail_out == 0 || (flush == Z_FINISH && rc != Z_STREAM_END));
  }
  deflateEnd(&zs);
  CHECK(fclose(fp) == 0);
  {
    int64_t base = start_phase(), slab = 2 * NX * NY * 2;
    hoct_slab_reader *r;
    REQUIRE_OK(hoct_slab_reader_open(gzp, NULL, &r, &err), err);
    void *buf = malloc((size_t)slab);
    CHECKF(read_all(r, 32, 2, buf, 0, 0) == 0, "gzip: wrong samples");
    /* an earlier slab after the last: the stream starts again */
    REQUIRE_OK(hoct_slab_reader_read(r, 5, 7, buf, (size_t)slab, &err), err);
    CHECKF(((uint16_t *)buf)[NX * NY + 3 * NX + 9] == u16_at(9, 3, 6), "gzip: slab 5 again");
    free(buf);
    hoct_slab_reader_close(r);
    end_phase("NRRD gzip 64 MiB (inflated)", base, slab);
  }
  remove(gzp);

  /* 3. raw float32 with one NaN, 1024 x 1024 x 16 = 64 MiB, NaN read as the minimum: the
   * pass at open, then slabs of 1 slice */
  const char *fraw = hoct_test_path("big_f32.raw");
  fp = fopen(fraw, "wb");
  float lo = INFINITY;
  for (int64_t k = 0; k < 16; k++) {
    for (int64_t j = 0; j < NY; j++)
      for (int64_t i = 0; i < NX; i++) {
        float f = fslice[j * NX + i] = f32_at(i, j, k);
        if (f < lo) lo = f;
      }
    CHECK(fwrite(fslice, sizeof fslice, 1, fp) == 1);
  }
  CHECK(fclose(fp) == 0);
  {
    hoct_raw_desc d = {{NX, NY, 16}, HOCT_FLOAT32, {1, 1, 1}, 0, 0};
    hoct_read_opts o = {0};
    o.raw = &d;
    o.nan_as_min = 1;
    int64_t base = start_phase(), slab = NX * NY * 4;
    hoct_slab_reader *r;
    REQUIRE_OK(hoct_slab_reader_open(fraw, &o, &r, &err), err);
    void *buf = malloc((size_t)slab);
    CHECKF(read_all(r, 16, 1, buf, 1, lo) == 0, "float: wrong samples");
    free(buf);
    hoct_slab_reader_close(r);
    end_phase("raw float32 64 MiB (pass at open)", base, slab);
  }
  remove(fraw);
  return hoct_test_done("test_io_slabs_rss");
}
