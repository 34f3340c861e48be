/* The bounded-memory build (hoct_tree_build_file with opts.memory): the same file, byte for
 * byte, as reading the volume whole, building and saving it, on generated volumes of every
 * type (several 64^3 chunks along each axis, sizes that are not multiples of 64), at u from 0
 * to 16, with the error split towards the octree, float32 at u > 0 (two octrees tried), few
 * values present (their indices coded), upper nodes that are exactly trilinear, raw, NRRD
 * gzip and NIfTI inputs, 1 and 3 threads, and the shared scans; its peak resident memory on a
 * 64 MiB volume under a 16 MiB bound; a box decoded from an opened file in memory for the
 * chunks it needs; and its errors (a bound below the need, a truncated
 * input, an output folder that does not exist), which name the file and leave no output. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include "testutil.h"
#include "util/util.h"

#define MiB ((int64_t)1 << 20)
#if defined(__SANITIZE_ADDRESS__)
#define SLACK (96 * MiB) /* the shadow of what the build touches, and the quarantine */
#else
#define SLACK (8 * MiB) /* the allocator, stdio, the chunk table, the record being written */
#endif

static unsigned char *slurp(const char *path, size_t *n) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long m = ftell(f);
  fseek(f, 0, SEEK_SET);
  unsigned char *p = malloc(m > 0 ? (size_t)m : 1);
  *n = p && fread(p, 1, (size_t)m, f) == (size_t)m ? (size_t)m : 0;
  fclose(f);
  return p;
}

static int same_files(const char *a, const char *b) {
  size_t na = 0, nb = 0;
  unsigned char *pa = slurp(a, &na), *pb = slurp(b, &nb);
  int same = pa && pb && na == nb && na > 0 && memcmp(pa, pb, na) == 0;
  free(pa);
  free(pb);
  return same;
}

static int compared;

/* The file `in` built both ways at u (q < 0: the default split) on `threads` threads. */
static void both(const char *in, const char *what, double u, double q, int threads) {
  hoct_error err;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = u;
  o.q = q;
  o.threads = threads;
  const char *pa = hoct_test_path("whole.hoct"), *pb = hoct_test_path("bounded.hoct");
  REQUIRE_OK(hoct_tree_build_file(in, NULL, &o, pa, NULL, &err), err);
  o.memory = 1 << 30;
  hoct_tree_info info;
  REQUIRE_OK(hoct_tree_build_file(in, NULL, &o, pb, &info, &err), err);
  struct stat sb;
  CHECKF(stat(pb, &sb) == 0 && info.compressed_bytes == (int64_t)sb.st_size,
         "%s u=%g: info says %lld bytes", what, u, (long long)info.compressed_bytes);
  CHECKF(same_files(pa, pb), "%s u=%g q=%g threads %d: the bounded build's file differs", what, u,
         q, threads);
  compared++;
}

static hoct_volume *make(const int64_t dims[3], hoct_type type) {
  hoct_volume *v;
  hoct_error err;
  REQUIRE_OK(hoct_volume_create(dims, type, &v, &err), err);
  return v;
}

static void put(hoct_volume *v, int64_t i, double x) {
  switch (v->type) {
  case HOCT_UINT8: ((uint8_t *)v->data)[i] = (uint8_t)x; break;
  case HOCT_INT8: ((int8_t *)v->data)[i] = (int8_t)x; break;
  case HOCT_UINT16: ((uint16_t *)v->data)[i] = (uint16_t)x; break;
  case HOCT_INT16: ((int16_t *)v->data)[i] = (int16_t)x; break;
  case HOCT_INT32: ((int32_t *)v->data)[i] = (int32_t)x; break;
  case HOCT_FLOAT32: ((float *)v->data)[i] = (float)x; break;
  }
}

static void save(const hoct_volume *v, const char *name, int gzip) {
  hoct_error err;
  const char *p = hoct_test_path(name);
  if (strstr(name, ".nii")) REQUIRE_OK(hoct_volume_write_nifti(v, p, &err), err);
  else REQUIRE_OK(hoct_volume_write_nrrd(v, p, gzip, &err), err);
}

/* Smooth plus noise, with a region that is exactly trilinear (a ramp) so that some nodes
 * above the chunks are terminal where the octree takes a share of u. */
static hoct_volume *field(const int64_t d[3], hoct_type type, uint64_t seed, double amp,
                          int ramp_half) {
  hoct_volume *v = make(d, type);
  uint64_t s = seed;
  double lo = hoct_type_min(type), hi = hoct_type_max(type);
  if (type == HOCT_FLOAT32) lo = -1e6, hi = 1e6;
  if (type == HOCT_INT32) lo = -1e6, hi = 1e6;
  for (int64_t k = 0; k < d[2]; k++)
    for (int64_t j = 0; j < d[1]; j++)
      for (int64_t i = 0; i < d[0]; i++) {
        int64_t at = i + d[0] * (j + d[1] * k);
        double x = (double)(i + 2 * j + 3 * k) * (type == HOCT_UINT8 || type == HOCT_INT8 ? 0.2 : 1);
        if (!(ramp_half && i < d[0] / 2)) {
          x += amp * sin(i * 0.11) * cos(j * 0.07 + k * 0.05);
          x += (double)(hoct_test_rand(&s) % 7) - 3;
        }
        if (type == HOCT_FLOAT32 && !(ramp_half && i < d[0] / 2)) x += 0.001 * (double)(hoct_test_rand(&s) % 1000);
        if (type != HOCT_FLOAT32) x = floor(x);
        put(v, at, x < lo ? lo : x > hi ? hi : x);
      }
  return v;
}

static void same_bytes(void) {
  static const struct {
    hoct_type type;
    int64_t d[3];
  } cases[] = {
    {HOCT_UINT16, {150, 131, 140}}, {HOCT_INT16, {66, 200, 129}}, {HOCT_UINT8, {129, 65, 193}},
    {HOCT_INT8, {130, 140, 70}},    {HOCT_INT32, {140, 70, 130}}, {HOCT_FLOAT32, {100, 130, 97}},
  };
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
    hoct_volume *v = field(cases[c].d, cases[c].type, 7 + c, 40, (int)(c % 2));
    char name[64];
    snprintf(name, sizeof name, "f%zu.nrrd", c);
    save(v, name, c == 2);
    const char *p = hoct_test_path(name);
    char *in = strdup(p);
    snprintf(name, sizeof name, "%s", hoct_type_name(cases[c].type));
    if (cases[c].type == HOCT_FLOAT32) {
      both(in, name, 0, -1, 2);
      both(in, name, 0.5, -1, 2);
      both(in, name, 3, -1, 1);
    } else {
      both(in, name, 0, -1, 2);
      both(in, name, 1, -1, 3);
      both(in, name, 4, -1, 1);
      both(in, name, 16, -1, 2);
      both(in, name, 4, 0, 2); /* all of u to the octree */
      both(in, name, 16, 5, 2);
    }
    free(in);
    hoct_volume_free(v);
  }
  /* few values present (every third one): the indices are coded, at u = 0 */
  {
    const int64_t d[3] = {140, 100, 75};
    hoct_volume *v = make(d, HOCT_UINT16);
    uint64_t s = 3;
    for (int64_t i = 0; i < hoct_volume_count(v); i++)
      put(v, i, 3.0 * (double)((i % 140) / 9 + (int64_t)(hoct_test_rand(&s) % 3)));
    save(v, "few.nii.gz", 0);
    char *in = strdup(hoct_test_path("few.nii.gz"));
    both(in, "few values, NIfTI gzip", 0, -1, 2);
    both(in, "few values, NIfTI gzip", 2, -1, 2);
    free(in);
    hoct_volume_free(v);
  }
  /* an exactly trilinear volume: the root is terminal */
  {
    const int64_t d[3] = {100, 70, 80};
    hoct_volume *v = make(d, HOCT_INT16);
    for (int64_t k = 0, at = 0; k < d[2]; k++)
      for (int64_t j = 0; j < d[1]; j++)
        for (int64_t i = 0; i < d[0]; i++, at++) put(v, at, (double)(i + 2 * j - 3 * k));
    save(v, "ramp.nrrd", 0);
    char *in = strdup(hoct_test_path("ramp.nrrd"));
    both(in, "trilinear", 0, -1, 2);
    free(in);
    hoct_volume_free(v);
  }
  static const char *scans[] = {"cthead/cthead.nhdr", "stent/stent.nhdr"};
  for (int s = 0; s < 2; s++) {
    const char *p = hoct_test_data(scans[s]);
    if (!p) continue;
    char *in = strdup(p);
    both(in, scans[s], 0, -1, 2);
    both(in, scans[s], 4, -1, 2);
    free(in);
  }
  printf("bounded = whole on %d builds\n", compared);
}

/* An nx x ny x nz float32 volume, written a slice at a time, built under a bound of `cap`:
 * 256^3 (64 MiB) under 16 MiB, and a thin one of many slices (where pages straddle them). */
static void peak_memory(int64_t nx, int64_t ny, int64_t nz, int64_t cap) {
  const char *p = hoct_test_path("big.raw");
  FILE *fp = fopen(p, "wb");
  CHECK(fp != NULL);
  if (!fp) return;
  float *slice = malloc((size_t)(nx * ny) * sizeof *slice);
  uint64_t s = 11;
  for (int64_t k = 0; k < nz; k++) {
    for (int64_t j = 0; j < ny; j++)
      for (int64_t i = 0; i < nx; i++)
        slice[j * nx + i] = (float)(100 * sin(i * 0.05) * cos(j * 0.03 + k * 0.02)) +
                            (float)(hoct_test_rand(&s) % 100) * 0.01f;
    CHECK(fwrite(slice, (size_t)(nx * ny) * sizeof *slice, 1, fp) == 1);
  }
  free(slice);
  CHECK(fclose(fp) == 0);
  hoct_raw_desc d = {{nx, ny, nz}, HOCT_FLOAT32, {1, 1, 1}, 0, 0};
  hoct_read_opts ro = {0};
  ro.raw = &d;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = 0;
  o.threads = 2;
  o.memory = cap;
  hoct_error err;
  int can_reset = util_peak_rss_reset() == 0;
  int64_t base = util_rss() >= 0 ? util_rss() : util_peak_rss();
  const char *pb = hoct_test_path("big_bounded.hoct");
  REQUIRE_OK(hoct_tree_build_file(p, &ro, &o, pb, NULL, &err), err);
  int64_t grew = util_peak_rss() - base;
  printf("%lld x %lld x %lld float32 (%.1f MiB) under a %.0f MiB bound: peak RSS grew %.1f "
         "MiB (bound + %lld MiB)%s\n", (long long)nx, (long long)ny, (long long)nz,
         (double)(nx * ny * nz * 4) / MiB, (double)cap / MiB, (double)grew / MiB,
         (long long)(SLACK / MiB), can_reset ? "" : " (whole life)");
  CHECKF(grew <= o.memory + SLACK, "peak grew by %.1f MiB", (double)grew / MiB);
  /* the same bytes as the whole build (after the measurement: it holds the volume) */
  const char *pa = hoct_test_path("big_whole.hoct");
  o.memory = 0;
  REQUIRE_OK(hoct_tree_build_file(p, &ro, &o, pa, NULL, &err), err);
  CHECKF(same_files(pa, pb), "float32 under a bound: the bounded build's file differs");
  remove(pa);
  remove(pb);
  remove(p);
}

/* Opening a 320^3 uint16 file (62.5 MiB decoded) and decoding one 64^3 box: the box's
 * samples equal those of a whole decode, and memory grows by the file, the structure and the
 * pages of the chunks the box needs, not by the volume and its written marks (93.8 MiB, what
 * the first box used to allocate). The file is written and built without holding the volume,
 * so that the heap the box starts from is small. */
static uint16_t box_at(int64_t i, int64_t j, int64_t k, uint64_t *s) {
  return (uint16_t)(1000 + 300 * sin(i * 0.11) * cos(j * 0.07 + k * 0.05) + (double)(i + 2 * j + 3 * k) +
                    (double)(hoct_test_rand(s) % 7));
}

static void box_memory(void) {
  const int64_t n = 320;
  const char *raw = hoct_test_path("box.raw"), *p = hoct_test_path("box.hoct");
  FILE *fp = fopen(raw, "wb");
  CHECK(fp != NULL);
  if (!fp) return;
  uint16_t *slice = malloc((size_t)(n * n) * sizeof *slice);
  uint64_t s = 9;
  for (int64_t k = 0; k < n; k++) {
    for (int64_t j = 0; j < n; j++)
      for (int64_t i = 0; i < n; i++) slice[j * n + i] = box_at(i, j, k, &s);
    CHECK(fwrite(slice, (size_t)(n * n) * sizeof *slice, 1, fp) == 1);
  }
  CHECK(fclose(fp) == 0);
  hoct_raw_desc d = {{n, n, n}, HOCT_UINT16, {1, 1, 1}, 0, 0};
  hoct_read_opts ro = {0};
  ro.raw = &d;
  hoct_error err;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = 2;
  o.threads = 2;
  o.memory = 64 * MiB;
  REQUIRE_OK(hoct_tree_build_file(raw, &ro, &o, p, NULL, &err), err);
  const int64_t lo[3] = {100, 170, 230}, hi[3] = {163, 233, 293};
  struct stat sb;
  CHECK(stat(p, &sb) == 0);
  int can_reset = util_peak_rss_reset() == 0;
  int64_t base = util_rss() >= 0 ? util_rss() : util_peak_rss();
  hoct_tree *ot;
  hoct_volume *box;
  REQUIRE_OK(hoct_tree_open(p, &ot, &err), err);
  hoct_tree_set_threads(ot, 2);
  REQUIRE_OK(hoct_tree_decode_box(ot, lo, hi, &box, &err), err);
  int64_t grew = util_peak_rss() - base;
  /* at most half of what a whole decode holds; under ASan (its shadow and quarantine) only
   * the samples are checked */
  const int64_t whole = n * n * n * 3, allow = SLACK > 8 * MiB ? INT64_MAX : whole / 2;
  printf("a 64^3 box of a 62.5 MiB volume (file %.1f MiB): peak RSS grew %.1f MiB (a whole "
         "decode holds %.1f)%s\n", (double)sb.st_size / MiB, (double)grew / MiB,
         (double)whole / MiB, can_reset ? "" : " (whole life)");
  CHECKF(grew <= allow, "the box took %.1f MiB", (double)grew / MiB);
  /* no node ranges before the volume is decoded */
  CHECK(hoct_tree_node_error(ot, 0, 0, 0, 0, 0) == -1 && hoct_tree_node_max(ot, 1, 0, 0, 0) == 0);
  /* the same samples as the whole decode, which still works after the box, within u */
  REQUIRE_OK(hoct_tree_decode_all(ot, &err), err);
  const hoct_volume *all = hoct_tree_volume(ot);
  int64_t bad = 0, far = 0;
  for (int64_t z = 0; z < box->dims[2]; z++)
    for (int64_t y = 0; y < box->dims[1]; y++)
      for (int64_t x = 0; x < box->dims[0]; x++)
        bad += hoct_volume_get(box, x, y, z) != hoct_volume_get(all, lo[0] + x, lo[1] + y, lo[2] + z);
  CHECKF(bad == 0, "the box differs from the whole decode in %lld samples", (long long)bad);
  s = 9;
  for (int64_t k = 0; k < n; k++)
    for (int64_t j = 0; j < n; j++)
      for (int64_t i = 0; i < n; i++)
        far += fabs(hoct_volume_get(all, i, j, k) - box_at(i, j, k, &s)) > o.u;
  CHECKF(far == 0, "%lld samples are not within u", (long long)far);
  /* node ranges come with the decoded volume */
  CHECK(hoct_tree_node_max(ot, 0, 0, 0, 0) >= hoct_tree_node_min(ot, 0, 0, 0, 0));
  free(slice);
  hoct_volume_free(box);
  hoct_tree_free(ot);
  remove(p);
  remove(raw);
}

static void errors(void) {
  hoct_error err;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = 1;
  o.memory = 1 << 20;
  const int64_t d[3] = {300, 200, 70};
  hoct_volume *v = field(d, HOCT_UINT16, 5, 30, 0);
  save(v, "err.nrrd", 0);
  hoct_volume_free(v);
  char *in = strdup(hoct_test_path("err.nrrd"));
  const char *out = hoct_test_path("err.hoct");
  remove(out);
  struct stat sb;
  CHECK(hoct_tree_build_file(in, NULL, &o, out, NULL, &err) == HOCT_ERR_ARG);
  CHECKF(strstr(err.msg, in) && strstr(err.msg, "below"), "small bound: %s", err.msg);
  CHECK(stat(out, &sb) != 0);
  /* truncated: the header promises more samples than the file holds */
  o.memory = 1 << 30;
  const char *tr = hoct_test_path("trunc.nrrd");
  {
    size_t n = 0;
    unsigned char *b = slurp(in, &n);
    FILE *f = fopen(tr, "wb");
    CHECK(b && f && fwrite(b, 1, n - 1000, f) == n - 1000);
    fclose(f);
    free(b);
  }
  CHECK(hoct_tree_build_file(tr, NULL, &o, out, NULL, &err) != HOCT_OK);
  CHECKF(strstr(err.msg, tr) && strstr(err.msg, "truncated"), "truncated: %s", err.msg);
  CHECK(stat(out, &sb) != 0);
  /* an output folder that does not exist: nothing written, the error names it */
  const char *nowhere = hoct_test_path("no/such/folder/x.hoct");
  CHECK(hoct_tree_build_file(in, NULL, &o, nowhere, NULL, &err) != HOCT_OK);
  CHECKF(strstr(err.msg, "no/such/folder"), "no folder: %s", err.msg);
  /* an existing output stays as it was when the build fails */
  FILE *f = fopen(out, "wb");
  fputs("keep me", f);
  fclose(f);
  CHECK(hoct_tree_build_file(tr, NULL, &o, out, NULL, &err) != HOCT_OK);
  size_t n = 0;
  unsigned char *b = slurp(out, &n);
  CHECK(b && n == 7 && memcmp(b, "keep me", 7) == 0);
  free(b);
  free(in);
}

int main(void) {
  same_bytes();
  errors();
  peak_memory(256, 256, 256, 16 * MiB);
  peak_memory(66, 66, 3000, 12 * MiB);
  box_memory();
  return hoct_test_done("test_bounded");
}
