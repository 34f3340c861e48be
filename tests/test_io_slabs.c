/* The slab reader (hoct/slab.h) against the whole-file reader: for every format it reads
 * (raw both endians, NRRD raw/gzip attached/detached, NIfTI .nii/.nii.gz with and without
 * scaling, MetaImage raw/compressed, binary VTK), every sample type, the shared scans and every file of
 * tests/bad, slabs laid end to end (in order, at random sizes, in random order, backwards)
 * hold exactly the bytes of hoct_volume_read, and the reported dims, type and geometry are
 * its. Bad input: truncated files, a file that shrinks after opening, slabs out of range,
 * short buffers, gzip damaged mid-stream or cut short: a clear error naming the file. */
#include <dirent.h>
#include <math.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>
#include "testutil.h"

static uint64_t rng = 0x9e3779b97f4a7c15ull;

/* Every slab read of `path`, concatenated, in four orders, equals `whole` byte for byte. */
static void check_slabs(const char *path, const hoct_read_opts *o, const hoct_volume *whole) {
  hoct_error err;
  hoct_slab_reader *r;
  if (hoct_slab_reader_open(path, o, &r, &err)) {
    CHECKF(0, "%s: open: %s", path, err.msg);
    return;
  }
  const hoct_volume *inf = hoct_slab_reader_info(r);
  CHECKF(inf->data == NULL, "%s: info holds data", path);
  CHECKF(inf->type == whole->type, "%s: type %s, whole read %s", path,
         hoct_type_name(inf->type), hoct_type_name(whole->type));
  int geo = inf->space == whole->space;
  for (int a = 0; a < 3; a++) {
    geo &= inf->dims[a] == whole->dims[a] && inf->spacing[a] == whole->spacing[a] &&
           inf->origin[a] == whole->origin[a];
    for (int b = 0; b < 3; b++) geo &= inf->direction[a][b] == whole->direction[a][b];
  }
  CHECKF(geo, "%s: dims or geometry differ from the whole read", path);
  int64_t nz = whole->dims[2];
  size_t sb = hoct_slab_reader_slice_bytes(r);
  CHECKF(sb == (size_t)(whole->dims[0] * whole->dims[1]) * hoct_type_size(whole->type),
         "%s: slice bytes %zu", path, sb);
  unsigned char *all = malloc(sb * (size_t)nz);
  for (int order = 0; order < 4 && all; order++) {
    memset(all, 0xa5, sb * (size_t)nz);
    int64_t cuts[66], ncut = 0, z = 0;
    cuts[ncut++] = 0;
    while (z < nz && ncut < 64) {
      int64_t step = order == 0 ? 1 : 1 + (int64_t)(hoct_test_rand(&rng) % (uint64_t)(nz / 3 + 1));
      z = z + step > nz ? nz : z + step;
      cuts[ncut++] = z;
    }
    if (cuts[ncut - 1] != nz) cuts[ncut++] = nz;
    int64_t nslab = ncut - 1, idx[65];
    for (int64_t i = 0; i < nslab; i++) idx[i] = order == 3 ? nslab - 1 - i : i;
    if (order == 2)
      for (int64_t i = nslab - 1; i > 0; i--) {
        int64_t j = (int64_t)(hoct_test_rand(&rng) % (uint64_t)(i + 1)), t = idx[i];
        idx[i] = idx[j], idx[j] = t;
      }
    int ok = 1;
    for (int64_t i = 0; i < nslab && ok; i++) {
      int64_t z0 = cuts[idx[i]], z1 = cuts[idx[i] + 1];
      if (hoct_slab_reader_read(r, z0, z1, all + (size_t)z0 * sb, sb * (size_t)(z1 - z0), &err)) {
        CHECKF(0, "%s: order %d: slab [%lld, %lld): %s", path, order, (long long)z0,
               (long long)z1, err.msg);
        ok = 0;
      }
    }
    if (ok)
      CHECKF(memcmp(all, whole->data, sb * (size_t)nz) == 0,
             "%s: order %d: slabs differ from the whole read", path, order);
  }
  free(all);
  hoct_slab_reader_close(r);
}

/* Reads path whole and by slabs; both must succeed and agree. */
static void check_file(const char *path, const hoct_read_opts *o) {
  hoct_error err;
  hoct_volume *v;
  if (hoct_volume_read(path, o, &v, &err)) {
    CHECKF(0, "%s: whole read: %s", path, err.msg);
    return;
  }
  check_slabs(path, o, v);
  hoct_volume_free(v);
}

/* Reads path whole and by slabs; the result is the same (both fail, with the same status,
 * or both read the same bytes). Returns 1 when it failed, -1 for an ASCII VTK file (not
 * read by slabs). */
static int same_verdict(const char *path, const hoct_read_opts *o) {
  hoct_error e1, e2;
  hoct_volume *v;
  hoct_status s1 = hoct_volume_read(path, o, &v, &e1);
  hoct_slab_reader *r;
  if (hoct_slab_reader_open(path, o, &r, &e2) == HOCT_ERR_UNSUPPORTED &&
      strstr(e2.msg, "ASCII VTK")) { /* read whole only, for now */
    if (s1 == HOCT_OK) hoct_volume_free(v);
    return -1;
  }
  hoct_slab_reader_close(r);
  if (s1 == HOCT_OK) {
    check_slabs(path, o, v);
    hoct_volume_free(v);
    return 0;
  }
  hoct_status s2 = hoct_slab_reader_open(path, o, &r, &e2);
  if (s2 == HOCT_OK) {
    const hoct_volume *inf = hoct_slab_reader_info(r);
    size_t sb = hoct_slab_reader_slice_bytes(r);
    void *buf = malloc(sb);
    for (int64_t z = 0; z < inf->dims[2] && !s2 && buf; z++)
      s2 = hoct_slab_reader_read(r, z, z + 1, buf, sb, &e2);
    free(buf);
    hoct_slab_reader_close(r);
  }
  CHECKF(s2 == s1, "%s: whole read fails (%d: %s), slabs give %d%s%s", path, (int)s1, e1.msg,
         (int)s2, s2 ? ": " : "", s2 ? e2.msg : "");
  if (s2 && s2 == s1) {
    CHECKF(strncmp(e2.msg, path, strlen(path)) == 0, "%s: message does not name the file: %s",
           path, e2.msg);
    if (strcmp(e1.msg, e2.msg) != 0) printf("  %s\n    whole: %s\n    slabs: %s\n", path, e1.msg, e2.msg);
  }
  return 1;
}

/* Writes a MetaImage file by hand (hoct has no MetaImage writer). */
static void write_mha(const char *path, const hoct_volume *v, const char *etype, int msb,
                      int compress) {
  size_t ts = hoct_type_size(v->type);
  int64_t n = hoct_volume_count(v);
  unsigned char *b = malloc((size_t)n * ts);
  memcpy(b, v->data, (size_t)n * ts);
  int swap = msb && ts > 1; /* this test runs on little-endian machines (checked in main) */
  for (int64_t i = 0; swap && i < n; i++)
    for (size_t k = 0; k < ts / 2; k++) {
      unsigned char t = b[i * ts + k];
      b[i * ts + k] = b[i * ts + ts - 1 - k], b[i * ts + ts - 1 - k] = t;
    }
  FILE *fp = fopen(path, "wb");
  fprintf(fp, "ObjectType = Image\nNDims = 3\nDimSize = %lld %lld %lld\nElementType = %s\n"
          "ElementSpacing = 0.5 0.75 2\nOffset = 1 -2 3.5\n"
          "TransformMatrix = 0 1 0 -1 0 0 0 0 1\nElementByteOrderMSB = %s\n"
          "CompressedData = %s\nElementDataFile = LOCAL\n", (long long)v->dims[0],
          (long long)v->dims[1], (long long)v->dims[2], etype, msb ? "True" : "False",
          compress ? "True" : "False");
  if (compress) {
    uLongf zn = compressBound((uLong)((size_t)n * ts));
    unsigned char *z = malloc(zn);
    compress2(z, &zn, b, (uLong)((size_t)n * ts), 6);
    fwrite(z, 1, zn, fp);
    free(z);
  } else {
    fwrite(b, ts, (size_t)n, fp);
  }
  fclose(fp);
  free(b);
}

/* Writes a binary VTK legacy file by hand (big-endian, as the format fixes it). */
static void write_vtk(const char *path, const hoct_volume *v, const char *vtype) {
  size_t ts = hoct_type_size(v->type);
  int64_t n = hoct_volume_count(v);
  unsigned char *b = malloc((size_t)n * ts);
  memcpy(b, v->data, (size_t)n * ts);
  for (int64_t i = 0; ts > 1 && i < n; i++)
    for (size_t k = 0; k < ts / 2; k++) {
      unsigned char t = b[i * ts + k];
      b[i * ts + k] = b[i * ts + ts - 1 - k], b[i * ts + ts - 1 - k] = t;
    }
  FILE *fp = fopen(path, "wb");
  fprintf(fp, "# vtk DataFile Version 3.0\nhoct test\nBINARY\nDATASET STRUCTURED_POINTS\n"
          "DIMENSIONS %lld %lld %lld\nSPACING 0.5 0.75 2\nORIGIN 1 -2 3.5\nPOINT_DATA %lld\n"
          "SCALARS v %s 1\nLOOKUP_TABLE default\n", (long long)v->dims[0],
          (long long)v->dims[1], (long long)v->dims[2], (long long)n, vtype);
  fwrite(b, ts, (size_t)n, fp);
  fclose(fp);
  free(b);
}

/* Gzips src into dst with zlib. */
static void gzip_file(const char *src, const char *dst) {
  FILE *in = fopen(src, "rb");
  gzFile out = gzopen(dst, "wb6");
  char buf[1 << 16];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, in)) > 0) gzwrite(out, buf, (unsigned)n);
  gzclose(out);
  fclose(in);
}

/* Sets scl_slope and scl_inter (bytes 112 and 116) of a .nii file. */
static void set_scaling(const char *path, float slope, float inter) {
  FILE *fp = fopen(path, "r+b");
  fseek(fp, 112, SEEK_SET);
  fwrite(&slope, 4, 1, fp);
  fwrite(&inter, 4, 1, fp);
  fclose(fp);
}

static const char *vtk_name(hoct_type t) {
  switch (t) {
  case HOCT_UINT8: return "unsigned_char";
  case HOCT_INT8: return "char";
  case HOCT_UINT16: return "unsigned_short";
  case HOCT_INT16: return "short";
  case HOCT_INT32: return "int";
  case HOCT_FLOAT32: return "float";
  }
  return "?";
}

static const char *meta_name(hoct_type t) {
  switch (t) {
  case HOCT_UINT8: return "MET_UCHAR";
  case HOCT_INT8: return "MET_CHAR";
  case HOCT_UINT16: return "MET_USHORT";
  case HOCT_INT16: return "MET_SHORT";
  case HOCT_INT32: return "MET_INT";
  case HOCT_FLOAT32: return "MET_FLOAT";
  }
  return "?";
}

/* Every format and type, on generated phantoms. */
static void generated(void) {
  static const hoct_type types[] = {HOCT_UINT8, HOCT_INT8, HOCT_UINT16, HOCT_INT16,
                                    HOCT_INT32, HOCT_FLOAT32};
  hoct_error err;
  for (size_t t = 0; t < sizeof types / sizeof types[0]; t++) {
    const int64_t dims[3] = {23, 17, 29 + (int64_t)t};
    hoct_volume *v;
    REQUIRE_OK(hoct_phantom_random(dims, types[t], 7 + t, types[t] == HOCT_UINT8 ? 0 : -100,
                                   types[t] == HOCT_INT8 ? 100 : 250, 1, &v, &err), err);
    /* a non-trivial geometry, so that every reader's geometry is compared */
    v->spacing[0] = 0.5, v->spacing[1] = 0.75, v->spacing[2] = 2;
    v->origin[0] = 1, v->origin[1] = -2, v->origin[2] = 3.5;
    v->space = HOCT_SPACE_LPS;
    const char *name = hoct_type_name(types[t]);
    char p[6][64];
    snprintf(p[0], 64, "%s.nrrd", name);
    snprintf(p[1], 64, "%s_gz.nrrd", name);
    snprintf(p[2], 64, "%s.nhdr", name);
    snprintf(p[3], 64, "%s_gzd.nhdr", name);
    snprintf(p[4], 64, "%s.nii", name);
    snprintf(p[5], 64, "%s.nii.gz", name);
    REQUIRE_OK(hoct_volume_write_nrrd(v, hoct_test_path(p[0]), 0, &err), err);
    REQUIRE_OK(hoct_volume_write_nrrd(v, hoct_test_path(p[1]), 1, &err), err);
    REQUIRE_OK(hoct_volume_write_nrrd(v, hoct_test_path(p[2]), 0, &err), err);
    REQUIRE_OK(hoct_volume_write_nrrd(v, hoct_test_path(p[3]), 1, &err), err);
    REQUIRE_OK(hoct_volume_write_nifti(v, hoct_test_path(p[4]), &err), err);
    REQUIRE_OK(hoct_volume_write_nifti(v, hoct_test_path(p[5]), &err), err);
    for (int k = 0; k < 6; k++) check_file(hoct_test_path(p[k]), NULL);
    for (int msb = 0; msb < 2; msb++)
      for (int z = 0; z < 2; z++) {
        char m[64];
        snprintf(m, sizeof m, "%s_%d%d.mha", name, msb, z);
        write_mha(hoct_test_path(m), v, meta_name(types[t]), msb, z);
        check_file(hoct_test_path(m), NULL);
      }
    char vt[64];
    snprintf(vt, sizeof vt, "%s.vtk", name);
    write_vtk(hoct_test_path(vt), v, vtk_name(types[t]));
    check_file(hoct_test_path(vt), NULL);
    /* raw, both byte orders (the little-endian file is the .nhdr's data, at offset 0; the
     * big-endian one is the MetaImage MSB file after its header) */
    hoct_raw_desc d = {{dims[0], dims[1], dims[2]}, types[t], {0.5, 0.75, 2}, 0, 0};
    hoct_read_opts o = {0};
    o.raw = &d;
    char raw[64];
    snprintf(raw, sizeof raw, "%s.raw", name);
    check_file(hoct_test_path(raw), &o);
    char m[64];
    snprintf(m, sizeof m, "%s_10.mha", name);
    int64_t fsz = 0;
    FILE *fp = fopen(hoct_test_path(m), "rb");
    if (fp) {
      fseek(fp, 0, SEEK_END);
      fsz = ftell(fp);
      fclose(fp);
    }
    d.big_endian = 1;
    d.offset = fsz - (int64_t)(hoct_volume_count(v) * (int64_t)hoct_type_size(types[t]));
    check_file(hoct_test_path(m), &o);
    hoct_volume_free(v);
  }

  /* NIfTI scaling: uint8 * 2 + 1 overflows uint8 (float32 result); int16 - 100 fits */
  for (int k = 0; k < 2; k++) {
    const int64_t dims[3] = {19, 13, 21};
    hoct_volume *v;
    hoct_type ty = k ? HOCT_INT16 : HOCT_UINT8;
    REQUIRE_OK(hoct_phantom_random(dims, ty, 3, 0, 200, 0, &v, &err), err);
    const char *nii = hoct_test_path(k ? "scaled_i16.nii" : "scaled_u8.nii");
    REQUIRE_OK(hoct_volume_write_nifti(v, nii, &err), err);
    set_scaling(nii, k ? 1.0f : 2.0f, k ? -100.0f : 1.0f);
    char gz[256];
    snprintf(gz, sizeof gz, "%s.gz", nii);
    gzip_file(nii, gz);
    hoct_volume *w;
    REQUIRE_OK(hoct_volume_read(nii, NULL, &w, &err), err);
    CHECKF(w->type == (k ? HOCT_INT16 : HOCT_FLOAT32), "scaled %d: whole read gives %s", k,
           hoct_type_name(w->type));
    hoct_volume_free(w);
    check_file(nii, NULL);
    check_file(gz, NULL);
    if (k == 0) {
      /* after the stream: bytes that are not a gzip member are ignored by both readers; a
       * member that holds more data is refused by both (gzread reads it as more data) */
      FILE *fp = fopen(gz, "ab");
      fputs("trailing bytes", fp);
      fclose(fp);
      check_file(gz, NULL);
      gzip_file(nii, gz);
      gzFile g = gzopen(gz, "ab");
      gzwrite(g, "more", 4);
      gzclose(g);
      CHECK(same_verdict(gz, NULL) == 1);
    }
    hoct_volume_free(v);
  }

  /* float NaN: refused by both with the same message; with nan_as_min, the same minimum */
  {
    const int64_t dims[3] = {11, 9, 14};
    hoct_volume *v;
    REQUIRE_OK(hoct_phantom_random(dims, HOCT_FLOAT32, 5, -3, 9, 0, &v, &err), err);
    float *f = v->data;
    f[11 * 9 * 10 + 3] = NAN;
    f[11 * 9 * 2 + 5] = NAN;
    const char *p = hoct_test_path("nan.nrrd"), *pg = hoct_test_path("nan_gz.nrrd");
    REQUIRE_OK(hoct_volume_write_nrrd(v, p, 0, &err), err);
    REQUIRE_OK(hoct_volume_write_nrrd(v, pg, 1, &err), err);
    hoct_read_opts o = {0};
    o.nan_as_min = 1;
    for (int g = 0; g < 2; g++) {
      const char *q = g ? pg : p;
      hoct_error e1, e2;
      hoct_volume *w;
      hoct_slab_reader *r;
      hoct_status s1 = hoct_volume_read(q, NULL, &w, &e1);
      hoct_status s2 = hoct_slab_reader_open(q, NULL, &r, &e2);
      CHECKF(s1 == HOCT_ERR_DATA && s2 == s1 && strcmp(e1.msg, e2.msg) == 0,
             "%s: NaN: whole %d (%s), slabs %d (%s)", q, (int)s1, e1.msg, (int)s2, e2.msg);
      check_file(q, &o);
    }
    hoct_volume_free(v);
  }
}

/* The shared scans, by their .nhdr and as raw files. */
static int shared(void) {
  int any = 0;
  for (int s = 0; hoct_test_scans[s]; s++) {
    char rel[64];
    snprintf(rel, sizeof rel, "%s/%s.nhdr", hoct_test_scans[s], hoct_test_scans[s]);
    const char *hdr = hoct_test_data(rel);
    if (!hdr) continue;
    any = 1;
    char path[1024];
    snprintf(path, sizeof path, "%s", hdr);
    hoct_error err;
    hoct_volume *v;
    REQUIRE_OK(hoct_volume_read(path, NULL, &v, &err), err);
    check_slabs(path, NULL, v);
    hoct_raw_desc d = {{v->dims[0], v->dims[1], v->dims[2]}, v->type,
                       {v->spacing[0], v->spacing[1], v->spacing[2]}, 0, 0};
    hoct_read_opts o = {0};
    o.raw = &d;
    snprintf(path + strlen(path) - 5, 6, ".raw");
    check_slabs(path, &o, v);
    hoct_volume_free(v);
  }
  return any;
}

/* Every hostile volume of tests/bad: the slab reader refuses what the whole reader refuses
 * (same status), and reads the same bytes from what it accepts. */
static void bad_files(void) {
  const char *src = getenv("HOCT_TEST_SRC");
  if (!src) {
    printf("SKIP tests/bad: HOCT_TEST_SRC not set\n");
    return;
  }
  char dir[1024];
  snprintf(dir, sizeof dir, "%s/bad", src);
  DIR *d = opendir(dir);
  CHECKF(d != NULL, "cannot open %s", dir);
  if (!d) return;
  struct dirent *e;
  int n = 0, refused = 0, ascii = 0;
  while ((e = readdir(d))) {
    const char *nm = e->d_name;
    size_t l = strlen(nm);
    int vol = (l > 5 && (!strcmp(nm + l - 5, ".nrrd") || !strcmp(nm + l - 5, ".nhdr"))) ||
              (l > 4 && (!strcmp(nm + l - 4, ".nii") || !strcmp(nm + l - 4, ".mha") ||
                         !strcmp(nm + l - 4, ".mhd") || !strcmp(nm + l - 4, ".vtk"))) ||
              (l > 7 && !strcmp(nm + l - 7, ".nii.gz"));
    if (!vol) continue;
    char p[2048];
    snprintf(p, sizeof p, "%s/%s", dir, nm);
    int k = same_verdict(p, NULL);
    if (k < 0) {
      ascii++;
      continue;
    }
    refused += k;
    n++;
  }
  closedir(d);
  printf("tests/bad: %d files, %d refused by both readers; %d ASCII VTK skipped\n", n,
         refused, ascii);
  CHECK(n > 40 && refused > 30);
}

/* Errors of the slab reader's own: bounds, short buffers, files that change or break. */
static void errors(void) {
  hoct_error err;
  const int64_t dims[3] = {64, 48, 40};
  hoct_volume *v;
  REQUIRE_OK(hoct_phantom_random(dims, HOCT_UINT16, 11, 0, 4000, 1, &v, &err), err);
  const char *p = hoct_test_path("e.nrrd"), *pg = hoct_test_path("e_gz.nrrd");
  REQUIRE_OK(hoct_volume_write_nrrd(v, p, 0, &err), err);
  REQUIRE_OK(hoct_volume_write_nrrd(v, pg, 1, &err), err);
  size_t sb = 64 * 48 * 2;
  unsigned char *buf = malloc(sb * 40);

  hoct_slab_reader *r;
  REQUIRE_OK(hoct_slab_reader_open(p, NULL, &r, &err), err);
  const int64_t bad[][2] = {{-1, 2}, {0, 41}, {5, 5}, {7, 3}, {40, 41}};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    hoct_status st = hoct_slab_reader_read(r, bad[i][0], bad[i][1], buf, sb * 40, &err);
    CHECKF(st == HOCT_ERR_ARG && strstr(err.msg, p) && strstr(err.msg, "not a range of the 40"),
           "slab [%lld, %lld): %d %s", (long long)bad[i][0], (long long)bad[i][1], (int)st,
           err.msg);
  }
  hoct_status st = hoct_slab_reader_read(r, 0, 2, buf, sb * 2 - 1, &err);
  CHECKF(st == HOCT_ERR_ARG && strstr(err.msg, p) && strstr(err.msg, "buffer"), "short: %s",
         err.msg);
  /* the file shrinks while open: an error, not SIGBUS */
  FILE *fp = fopen(p, "r+b");
  fseek(fp, 0, SEEK_END);
  long full = ftell(fp);
  fclose(fp);
  CHECK(truncate(p, full - (long)sb * 3) == 0);
  REQUIRE_OK(hoct_slab_reader_read(r, 0, 30, buf, sb * 40, &err), err);
  st = hoct_slab_reader_read(r, 30, 40, buf, sb * 40, &err);
  CHECKF(st == HOCT_ERR_FORMAT && strstr(err.msg, p) && strstr(err.msg, "truncated"),
         "shrunk: %d %s", (int)st, err.msg);
  hoct_slab_reader_close(r);
  /* truncated before opening */
  st = hoct_slab_reader_open(p, NULL, &r, &err);
  CHECKF(st == HOCT_ERR_FORMAT && r == NULL && strstr(err.msg, p) && strstr(err.msg, "truncated"),
         "truncated: %d %s", (int)st, err.msg);

  /* gzip damaged mid-stream: the slabs before the damage read right, a later one (at the
   * latest the last, with the checksum) fails naming the file; slab 0 reads again after */
  int64_t zs = 0;
  fp = fopen(pg, "rb");
  fseek(fp, 0, SEEK_END);
  zs = ftell(fp);
  fclose(fp);
  unsigned char *zb = malloc((size_t)zs);
  fp = fopen(pg, "rb");
  CHECK(fread(zb, 1, (size_t)zs, fp) == (size_t)zs);
  fclose(fp);
  const char *pd = hoct_test_path("damaged.nrrd"), *pt = hoct_test_path("cut.nrrd");
  for (int k = 0; k < 2; k++) {
    const char *q = k ? pt : pd;
    fp = fopen(q, "wb");
    if (k) {
      fwrite(zb, 1, (size_t)(zs * 6 / 10), fp);
    } else {
      for (int64_t i = zs * 6 / 10; i < zs * 6 / 10 + 64; i++) zb[i] ^= 0x5a;
      fwrite(zb, 1, (size_t)zs, fp);
    }
    fclose(fp);
    REQUIRE_OK(hoct_slab_reader_open(q, NULL, &r, &err), err);
    int64_t z = 0;
    for (; z < 40; z += 4)
      if ((st = hoct_slab_reader_read(r, z, z + 4, buf + z * sb, sb * 4, &err))) break;
    /* damaged bytes may still inflate, to wrong samples: then the stream's end or its
     * checksum is what fails */
    CHECKF(st == HOCT_ERR_FORMAT && strstr(err.msg, q) &&
               (k ? strstr(err.msg, "truncated") != NULL
                  : strstr(err.msg, "corrupt compressed data") || strstr(err.msg, "mismatch")),
           "%s: %d %s", q, (int)st, err.msg);
    CHECKF(z >= 16 && z < 40, "%s: failed at slab %lld", q, (long long)z);
    /* the damage lies at 60% of the stream: the first 40% of the slices are right */
    CHECKF(memcmp(buf, v->data, 16 * sb) == 0, "%s: slabs before the damage differ", q);
    memset(buf, 0, sb * 4);
    st = hoct_slab_reader_read(r, 0, 4, buf, sb * 4, &err);
    CHECKF(st == HOCT_OK && memcmp(buf, v->data, sb * 4) == 0, "%s: slab 0 after the error: %s",
           q, err.msg);
    hoct_slab_reader_close(r);
  }
  free(zb);

  /* formats not read by slabs: ASCII VTK (which the whole reader reads), DICOM */
  const char *vtk = hoct_test_path("v.vtk");
  fp = fopen(vtk, "wb");
  fputs("# vtk DataFile Version 3.0\nx\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\n"
        "POINT_DATA 8\nSCALARS v short 1\nLOOKUP_TABLE default\n1 2 3 4 5 6 7 8\n", fp);
  fclose(fp);
  hoct_volume *w;
  REQUIRE_OK(hoct_volume_read(vtk, NULL, &w, &err), err);
  hoct_volume_free(w);
  st = hoct_slab_reader_open(vtk, NULL, &r, &err);
  CHECKF(st == HOCT_ERR_UNSUPPORTED && r == NULL && strstr(err.msg, vtk) &&
             strstr(err.msg, "not supported for ASCII VTK"), "vtk: %s", err.msg);
  st = hoct_slab_reader_open(hoct_test_tmpdir(), NULL, &r, &err);
  CHECKF(st == HOCT_ERR_UNSUPPORTED && strstr(err.msg, "not supported for DICOM"), "dicom: %s",
         err.msg);
  st = hoct_slab_reader_open(hoct_test_path("x.unknown"), NULL, &r, &err);
  CHECKF(st == HOCT_ERR_UNSUPPORTED && strstr(err.msg, "unknown file type"), "unknown: %s",
         err.msg);
  st = hoct_slab_reader_open(hoct_test_path("missing.nrrd"), NULL, &r, &err);
  CHECKF(st == HOCT_ERR_IO && strstr(err.msg, "missing.nrrd") && strstr(err.msg, "cannot open"),
         "missing: %s", err.msg);
  free(buf);
  hoct_volume_free(v);
}

int main(void) {
  const uint16_t one = 1;
  if (*(const unsigned char *)&one != 1) {
    printf("SKIP: the hand-written MetaImage files assume a little-endian machine\n");
    return 77;
  }
  generated();
  if (!shared()) printf("SKIP shared scans: none found\n");
  bad_files();
  errors();
  return hoct_test_done("test_io_slabs");
}
