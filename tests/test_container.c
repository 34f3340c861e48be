/* The .hoct container: round trips, every single-bit and byte damage and every truncation of a
 * small file, hand-made hostile tables with valid checksums, zstd frames, atomic writes. */
#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>
#include "file/container.h"
#include "testutil.h"
#include "util/util.h"

#define T_TREE FILE_TAG('T', 'R', 'E', 'E')
#define T_CORN FILE_TAG('C', 'O', 'R', 'N')
#define T_EMPT FILE_TAG('E', 'M', 'P', 'T')
#define T_SURF FILE_TAG('S', 'U', 'R', 'F')
#define MAXB ((uint64_t)1 << 30)

static void write_raw(const char *path, const void *p, size_t n) {
  FILE *fp = fopen(path, "wb");
  if (!fp || (n && fwrite(p, 1, n, fp) != n) || fclose(fp) != 0) {
    perror(path);
    exit(1);
  }
}

static unsigned char *slurp(const char *path, size_t *n) {
  unsigned char *b;
  hoct_error err;
  REQUIRE_OK(util_read_file(path, MAXB, &b, n, &err), err);
  return b;
}

/* Entries in the test folder whose name starts with '.' (temporaries), other than . and .. */
static int hidden_entries(const char *dir) {
  DIR *d = opendir(dir);
  if (!d) return -1;
  int n = 0;
  struct dirent *e;
  while ((e = readdir(d)))
    if (e->d_name[0] == '.' && strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) n++;
  closedir(d);
  return n;
}

static int file_exists(const char *path) {
  struct stat sb;
  return stat(path, &sb) == 0;
}

/* Expects reading `path` to fail as damage (CORRUPT or FORMAT) with a message naming it. */
static int expect_bad(const char *path, const char *what, size_t where) {
  file_container c;
  hoct_error err = {0};
  hoct_status st = file_container_read(path, MAXB, &c, &err);
  int ok = (st == HOCT_ERR_CORRUPT || st == HOCT_ERR_FORMAT) &&
           strncmp(err.msg, path, strlen(path)) == 0 && err.msg[strlen(path)] == ':' &&
           c.buf == NULL && c.count == 0;
  CHECKF(ok, "%s at %zu: status %d, message \"%s\"", what, where, (int)st, err.msg);
  file_container_free(&c);
  return ok;
}

/* Recomputes the table and header checksums after a hand edit, so that only the structural
 * checks stand between the reader and the edit. */
static void reseal(unsigned char *b, size_t len, uint32_t count_for_table) {
  size_t tl = (size_t)count_for_table * FILE_CONTAINER_ENTRY_SIZE;
  if (FILE_CONTAINER_HEADER_SIZE + tl > len) tl = len - FILE_CONTAINER_HEADER_SIZE;
  uint32_t t = file_crc32(b + FILE_CONTAINER_HEADER_SIZE, tl);
  for (int i = 0; i < 4; i++) b[24 + i] = (unsigned char)(t >> (8 * i));
  uint32_t h = file_crc32(b, 28);
  for (int i = 0; i < 4; i++) b[28 + i] = (unsigned char)(h >> (8 * i));
}

static void set_u32(unsigned char *p, uint32_t v) {
  for (int i = 0; i < 4; i++) p[i] = (unsigned char)(v >> (8 * i));
}
static void set_u64(unsigned char *p, uint64_t v) {
  for (int i = 0; i < 8; i++) p[i] = (unsigned char)(v >> (8 * i));
}

/* A small container: four sections (one empty), a few hundred bytes. */
static unsigned char small_a[120], small_c[90], small_d[7];
static void write_small(const char *path) {
  for (size_t i = 0; i < sizeof small_a; i++) small_a[i] = (unsigned char)(i * 7 + 3);
  for (size_t i = 0; i < sizeof small_c; i++) small_c[i] = (unsigned char)(255 - i);
  memcpy(small_d, "surface", 7);
  file_section s[4] = {{T_TREE, 0, small_a, sizeof small_a},
                       {T_EMPT, 5, NULL, 0},
                       {T_CORN, 1, small_c, sizeof small_c},
                       {T_SURF, 0xffffffffu, small_d, sizeof small_d}};
  hoct_error err;
  REQUIRE_OK(file_container_write(path, FILE_CONTAINER_VERSION, s, 4, &err), err);
}

static void test_roundtrip(void) {
  const char *p = hoct_test_path("round.hoct");
  enum { N = 6 };
  static unsigned char big[100000];
  for (size_t i = 0; i < sizeof big; i++) big[i] = (unsigned char)((i * 2654435761u) >> 13);
  unsigned char one = 42, empty_but_here[1] = {9};
  file_section s[N] = {{T_EMPT, 0, NULL, 0},
                       {T_TREE, 7, big, sizeof big},
                       {T_EMPT, 1, empty_but_here, 0},
                       {T_CORN, 0, &one, 1},
                       {T_SURF, 2, big, 333},
                       {T_SURF, 3, big + 1000, 17}};
  hoct_error err;
  REQUIRE_OK(file_container_write(p, FILE_CONTAINER_VERSION, s, N, &err), err);
  CHECK(hidden_entries(hoct_test_tmpdir()) == 0);
  file_container c;
  REQUIRE_OK(file_container_read(p, MAXB, &c, &err), err);
  CHECK(c.version == FILE_CONTAINER_VERSION);
  CHECK(c.count == N);
  uint64_t total = FILE_CONTAINER_HEADER_SIZE + N * FILE_CONTAINER_ENTRY_SIZE;
  for (int i = 0; i < N && i < c.count; i++) {
    CHECKF(c.sec[i].tag == s[i].tag && c.sec[i].flags == s[i].flags && c.sec[i].size == s[i].size,
           "section %d", i);
    CHECK(c.sec[i].data != NULL);
    if (s[i].size) CHECKF(memcmp(c.sec[i].data, s[i].data, (size_t)s[i].size) == 0, "section %d bytes", i);
    total += s[i].size;
  }
  CHECK(c.len == total);
  CHECK(file_container_find(&c, T_CORN) == &c.sec[3]);
  CHECK(file_container_find(&c, T_EMPT) == &c.sec[0]);
  CHECK(file_container_find(&c, FILE_TAG('N', 'O', 'N', 'E')) == NULL);
  CHECK(file_container_index(&c, T_SURF, 0) == 4);
  CHECK(file_container_index(&c, T_SURF, 5) == 5);
  CHECK(file_container_index(&c, T_SURF, 6) == -1);
  int walked = 0;
  for (int i = -1; (i = file_container_index(&c, T_EMPT, i + 1)) >= 0;) walked++;
  CHECK(walked == 2);
  /* the tag reads in order in the file */
  CHECK(memcmp(c.buf + FILE_CONTAINER_HEADER_SIZE + FILE_CONTAINER_ENTRY_SIZE, "TREE", 4) == 0);
  CHECK(memcmp(c.buf, "HOCT\r\n\x1a\n", 8) == 0);
  file_container_free(&c);
  CHECK(c.buf == NULL && c.count == 0);
  file_container_free(&c); /* twice is fine */

  /* no sections at all */
  REQUIRE_OK(file_container_write(p, FILE_CONTAINER_VERSION, NULL, 0, &err), err);
  REQUIRE_OK(file_container_read(p, MAXB, &c, &err), err);
  CHECK(c.count == 0 && c.len == FILE_CONTAINER_HEADER_SIZE);
  file_container_free(&c);

  /* max_bytes below the file's size is refused before anything is read */
  write_small(p);
  CHECK(file_container_read(p, 100, &c, &err) == HOCT_ERR_FORMAT);
  CHECK(strstr(err.msg, p) == err.msg);
  CHECK(c.buf == NULL);

  /* a missing file is an I/O error naming the path */
  const char *missing = hoct_test_path("missing.hoct");
  CHECK(file_container_read(missing, MAXB, &c, &err) == HOCT_ERR_IO);
  CHECK(strstr(err.msg, missing) == err.msg);

  /* bad arguments to write */
  CHECK(file_container_write(p, 0, s, N, &err) == HOCT_ERR_ARG);
  CHECK(file_container_write(p, FILE_CONTAINER_VERSION + 1, s, N, &err) == HOCT_ERR_ARG);
  CHECK(file_container_write(p, FILE_CONTAINER_VERSION, s, -1, &err) == HOCT_ERR_ARG);
  CHECK(file_container_write(p, FILE_CONTAINER_VERSION, s, FILE_CONTAINER_MAX_SECTIONS + 1, &err) ==
        HOCT_ERR_ARG);
  file_section nodata = {T_TREE, 0, NULL, 5};
  CHECK(file_container_write(p, FILE_CONTAINER_VERSION, &nodata, 1, &err) == HOCT_ERR_ARG);
  CHECK(strstr(err.msg, p) == err.msg);
  /* ... leave the file as it was */
  REQUIRE_OK(file_container_read(p, MAXB, &c, &err), err);
  CHECK(c.count == 4);
  file_container_free(&c);

  /* the most sections allowed */
  file_section many[FILE_CONTAINER_MAX_SECTIONS];
  for (int i = 0; i < FILE_CONTAINER_MAX_SECTIONS; i++)
    many[i] = (file_section){(uint32_t)i, 0, big + i, (uint64_t)i};
  REQUIRE_OK(file_container_write(p, FILE_CONTAINER_VERSION, many, FILE_CONTAINER_MAX_SECTIONS, &err), err);
  REQUIRE_OK(file_container_read(p, MAXB, &c, &err), err);
  CHECK(c.count == FILE_CONTAINER_MAX_SECTIONS);
  CHECK(c.sec[63].size == 63 && memcmp(c.sec[63].data, big + 63, 63) == 0);
  file_container_free(&c);
}

/* Every bit of every byte flipped, every byte inverted, every truncation, trailing bytes. */
static void test_damage(void) {
  const char *good = hoct_test_path("small.hoct");
  const char *bad = hoct_test_path("damaged.hoct");
  write_small(good);
  size_t n;
  unsigned char *orig = slurp(good, &n);
  CHECK(n > 200 && n < 600);
  unsigned char *b = malloc(n + 64);
  int fails = 0;
  for (size_t i = 0; i < n && fails < 20; i++) {
    for (int bit = 0; bit < 8; bit++) {
      memcpy(b, orig, n);
      b[i] ^= (unsigned char)(1u << bit);
      write_raw(bad, b, n);
      if (!expect_bad(bad, "bit flip", i * 8 + (size_t)bit)) fails++;
    }
    memcpy(b, orig, n);
    b[i] ^= 0xff;
    write_raw(bad, b, n);
    if (!expect_bad(bad, "inverted byte", i)) fails++;
  }
  for (size_t len = 0; len < n && fails < 40; len++) {
    write_raw(bad, orig, len);
    if (!expect_bad(bad, "truncation", len)) fails++;
  }
  /* a cut after the header says how much is missing */
  write_raw(bad, orig, 100);
  file_container c;
  hoct_error err;
  char want[64];
  snprintf(want, sizeof want, "file cut short: 100 of %zu bytes", n);
  CHECK(file_container_read(bad, MAXB, &c, &err) == HOCT_ERR_FORMAT);
  CHECKF(strstr(err.msg, want) != NULL, "%s", err.msg);
  for (size_t extra = 1; extra <= 64; extra *= 2) {
    memcpy(b, orig, n);
    memset(b + n, 0, extra);
    write_raw(bad, b, n + extra);
    expect_bad(bad, "trailing bytes", extra);
    file_container_read(bad, MAXB, &c, &err);
    CHECKF(strstr(err.msg, "trailing bytes") != NULL, "%s", err.msg);
  }
  /* a text-mode copy: \r\n became \n */
  memcpy(b, orig, 4);
  memcpy(b + 4, orig + 5, n - 5);
  write_raw(bad, b, n - 1);
  expect_bad(bad, "line endings", 0);
  file_container_read(bad, MAXB, &c, &err);
  CHECKF(strstr(err.msg, "line endings") != NULL, "%s", err.msg);
  /* not a .hoct file at all */
  write_raw(bad, "P6\n1 1\n255\nabc", 14);
  expect_bad(bad, "other file", 0);
  free(b);
  free(orig);
}

/* Hand-edited tables with valid checksums: only the structural checks can catch them. */
static void check_sealed(const char *path, const unsigned char *orig, size_t n,
                         void (*edit)(unsigned char *b, size_t n), hoct_status want_st,
                         const char *want_msg) {
  unsigned char *b = malloc(n);
  memcpy(b, orig, n);
  edit(b, n);
  write_raw(path, b, n);
  file_container c;
  hoct_error err = {0};
  hoct_status st = file_container_read(path, MAXB, &c, &err);
  CHECKF(st == want_st && strstr(err.msg, path) == err.msg && strstr(err.msg, want_msg),
         "want %d \"%s\", got %d \"%s\"", (int)want_st, want_msg, (int)st, err.msg);
  CHECK(c.buf == NULL);
  free(b);
}

#define ENTRY(b, i) ((b) + FILE_CONTAINER_HEADER_SIZE + (size_t)(i) * FILE_CONTAINER_ENTRY_SIZE)
static void ed_newer(unsigned char *b, size_t n) { set_u32(b + 8, FILE_CONTAINER_VERSION + 1); reseal(b, n, 4); }
static void ed_v0(unsigned char *b, size_t n) { set_u32(b + 8, 0); reseal(b, n, 4); }
static void ed_count65(unsigned char *b, size_t n) { set_u32(b + 12, 65); reseal(b, n, 65); }
static void ed_counthuge(unsigned char *b, size_t n) { set_u32(b + 12, 0xffffffffu); reseal(b, n, 0); }
static void ed_count9(unsigned char *b, size_t n) { set_u32(b + 12, 9); reseal(b, n, 9); }
static void ed_count3(unsigned char *b, size_t n) { set_u32(b + 12, 3); reseal(b, n, 3); }
static void ed_overlap(unsigned char *b, size_t n) {
  uint32_t off = (uint32_t)(FILE_CONTAINER_HEADER_SIZE + 4 * FILE_CONTAINER_ENTRY_SIZE + 100);
  set_u64(ENTRY(b, 2) + 8, off); /* inside section 0 */
  reseal(b, n, 4);
}
static void ed_intable(unsigned char *b, size_t n) { set_u64(ENTRY(b, 0) + 8, 40); reseal(b, n, 4); }
static void ed_gap(unsigned char *b, size_t n) {
  set_u64(ENTRY(b, 0) + 16, 100); /* section 0 shrinks: a gap before section 1 */
  set_u32(ENTRY(b, 0) + 24, file_crc32(ENTRY(b, 4), 100));
  reseal(b, n, 4);
}
static void ed_past_end(unsigned char *b, size_t n) { set_u64(ENTRY(b, 3) + 16, 1000); reseal(b, n, 4); }
static void ed_huge_size(unsigned char *b, size_t n) { set_u64(ENTRY(b, 3) + 16, UINT64_MAX); reseal(b, n, 4); }
static void ed_huge_off(unsigned char *b, size_t n) { set_u64(ENTRY(b, 0) + 8, UINT64_MAX - 3); reseal(b, n, 4); }
static void ed_reserved(unsigned char *b, size_t n) { set_u32(ENTRY(b, 1) + 28, 1); reseal(b, n, 4); }
static void ed_crc(unsigned char *b, size_t n) { b[n - 1] ^= 1; reseal(b, n, 4); }
static void ed_declared_small(unsigned char *b, size_t n) { set_u64(b + 16, n - 3); reseal(b, n, 4); }
static void ed_declared_big(unsigned char *b, size_t n) { set_u64(b + 16, UINT64_MAX); reseal(b, n, 4); }
static void ed_short_last(unsigned char *b, size_t n) {
  /* the last section loses 2 bytes: they belong to no section */
  set_u64(ENTRY(b, 3) + 16, 5);
  set_u32(ENTRY(b, 3) + 24, file_crc32(b + n - 7, 5));
  reseal(b, n, 4);
}

static void test_hostile(void) {
  const char *good = hoct_test_path("small2.hoct");
  const char *p = hoct_test_path("hostile.hoct");
  write_small(good);
  size_t n;
  unsigned char *orig = slurp(good, &n);
  check_sealed(p, orig, n, ed_newer, HOCT_ERR_UNSUPPORTED, "made by a newer hoct, format version 4");
  check_sealed(p, orig, n, ed_v0, HOCT_ERR_FORMAT, "unknown format version 0");
  check_sealed(p, orig, n, ed_count65, HOCT_ERR_CORRUPT, "65 sections");
  check_sealed(p, orig, n, ed_counthuge, HOCT_ERR_CORRUPT, "4294967295 sections");
  check_sealed(p, orig, n, ed_count9, HOCT_ERR_CORRUPT, "section 0 (tag 'TREE') starts at byte 160, inside the header or section table");
  check_sealed(p, orig, n, ed_count3, HOCT_ERR_CORRUPT, "leaving a gap after byte 128");
  check_sealed(p, orig, n, ed_overlap, HOCT_ERR_CORRUPT, "inside the previous section");
  check_sealed(p, orig, n, ed_intable, HOCT_ERR_CORRUPT, "inside the header or section table");
  check_sealed(p, orig, n, ed_gap, HOCT_ERR_CORRUPT, "gap");
  check_sealed(p, orig, n, ed_past_end, HOCT_ERR_CORRUPT, "past the end");
  check_sealed(p, orig, n, ed_huge_size, HOCT_ERR_CORRUPT, "past the end");
  check_sealed(p, orig, n, ed_huge_off, HOCT_ERR_CORRUPT, "gap");
  check_sealed(p, orig, n, ed_reserved, HOCT_ERR_CORRUPT, "reserved");
  check_sealed(p, orig, n, ed_crc, HOCT_ERR_CORRUPT, "section 3 (tag 'SURF') checksum mismatch");
  check_sealed(p, orig, n, ed_declared_small, HOCT_ERR_FORMAT, "3 trailing bytes");
  check_sealed(p, orig, n, ed_declared_big, HOCT_ERR_FORMAT, "file cut short");
  check_sealed(p, orig, n, ed_short_last, HOCT_ERR_CORRUPT, "2 bytes after the last section");
  free(orig);
}

/* Random edits of header and table fields, checksums resealed: the structural checks see
 * arbitrary offsets, sizes and counts. Whatever is accepted must describe sections inside the
 * file, in order, without overlap. */
static void test_sealed_fuzz(void) {
  const char *good = hoct_test_path("small3.hoct");
  const char *p = hoct_test_path("fuzz.hoct");
  write_small(good);
  size_t n;
  unsigned char *orig = slurp(good, &n);
  unsigned char *b = malloc(n);
  uint64_t rng = 0x9e3779b97f4a7c15ull;
  int accepted = 0, bad = 0;
  for (int it = 0; it < 4000 && bad < 10; it++) {
    memcpy(b, orig, n);
    int edits = 1 + (int)(rng >> 61);
    for (int e = 0; e < edits; e++) {
      rng = rng * 6364136223846793005ull + 1442695040888963407ull;
      size_t at = 8 + (size_t)((rng >> 33) % (FILE_CONTAINER_HEADER_SIZE + 4 * FILE_CONTAINER_ENTRY_SIZE - 8));
      if (at >= 24 && at < 32) at -= 8; /* the checksums are recomputed anyway */
      unsigned char v = (unsigned char)(rng >> 17);
      if ((rng >> 40) & 1) v = (rng >> 41) & 1 ? 0xff : 0; /* extreme values too */
      b[at] = v;
    }
    uint32_t count = (uint32_t)b[12] | ((uint32_t)b[13] << 8) | ((uint32_t)b[14] << 16) | ((uint32_t)b[15] << 24);
    reseal(b, n, count > 64 ? 0 : count);
    write_raw(p, b, n);
    file_container c;
    hoct_error err = {0};
    hoct_status st = file_container_read(p, MAXB, &c, &err);
    if (st == HOCT_OK) {
      accepted++;
      size_t pos = FILE_CONTAINER_HEADER_SIZE + (size_t)c.count * FILE_CONTAINER_ENTRY_SIZE;
      for (int i = 0; i < c.count; i++) {
        size_t off = (size_t)(c.sec[i].data - c.buf);
        if (off != pos || c.sec[i].size > n - off) bad++;
        pos = off + (size_t)c.sec[i].size;
      }
      if (pos != n) bad++;
      file_container_free(&c);
    } else {
      int ok = (st == HOCT_ERR_CORRUPT || st == HOCT_ERR_FORMAT || st == HOCT_ERR_UNSUPPORTED) &&
               strncmp(err.msg, p, strlen(p)) == 0 && c.buf == NULL;
      CHECKF(ok, "iteration %d: status %d \"%s\"", it, (int)st, err.msg);
      if (!ok) bad++;
    }
  }
  CHECK(bad == 0);
  printf("sealed fuzz: %d of 4000 edits were still valid containers (flags, tags), all others refused\n",
         accepted);
  free(b);
  free(orig);
}

static void test_zstd(void) {
  hoct_error err;
  enum { N = 50000 };
  unsigned char *src = malloc(N), *dst = malloc(N + 16);
  for (int i = 0; i < N; i++) src[i] = (unsigned char)((i / 7) ^ (i % 13));
  file_wbuf w = {0};
  file_wbuf_bytes(&w, "pre", 3); /* compress appends */
  REQUIRE_OK(file_zstd_compress(&w, src, N, 3, &err), err);
  CHECK(!w.failed && w.len > 3 && w.len < N / 4);
  CHECK(memcmp(w.data, "pre", 3) == 0);
  const unsigned char *f = w.data + 3;
  size_t fn = w.len - 3;
  memset(dst, 0xa5, N + 16);
  REQUIRE_OK(file_zstd_decompress(f, fn, dst, N, "test frame", &err), err);
  CHECK(memcmp(dst, src, N) == 0);
  /* wrong expected sizes: nothing written beyond expected */
  size_t wrong[] = {0, 1, N - 1, N + 1, N * 2};
  for (size_t k = 0; k < sizeof wrong / sizeof wrong[0]; k++) {
    if (wrong[k] <= N) {
      memset(dst, 0xa5, N + 16);
      CHECK(file_zstd_decompress(f, fn, dst, wrong[k], "corner samples of x.hoct", &err) == HOCT_ERR_CORRUPT);
      int untouched = 1;
      for (size_t i = wrong[k]; i < N + 16; i++) untouched &= dst[i] == 0xa5;
      CHECK(untouched);
    } else {
      unsigned char *big = malloc(wrong[k]);
      CHECK(file_zstd_decompress(f, fn, big, wrong[k], "corner samples of x.hoct", &err) == HOCT_ERR_CORRUPT);
      free(big);
    }
    CHECKF(strstr(err.msg, "corner samples of x.hoct") == err.msg, "%s", err.msg);
  }
  /* empty input round trip */
  file_wbuf e = {0};
  REQUIRE_OK(file_zstd_compress(&e, NULL, 0, 3, &err), err);
  REQUIRE_OK(file_zstd_decompress(e.data, e.len, NULL, 0, "empty", &err), err);
  CHECK(file_zstd_decompress(e.data, e.len, dst, 1, "empty", &err) == HOCT_ERR_CORRUPT);
  CHECK(file_zstd_decompress(e.data, 0, dst, 0, "empty", &err) == HOCT_ERR_CORRUPT);
  file_wbuf_free(&e);

  /* a frame without content size (made by zstd's streaming API) is refused */
  {
    ZSTD_CCtx *cc = ZSTD_createCCtx();
    ZSTD_CCtx_setParameter(cc, ZSTD_c_contentSizeFlag, 0);
    ZSTD_CCtx_setParameter(cc, ZSTD_c_checksumFlag, 1);
    size_t cap = ZSTD_compressBound(N);
    unsigned char *z = malloc(cap);
    ZSTD_outBuffer ob = {z, cap, 0};
    ZSTD_inBuffer ib = {src, N, 0};
    size_t r = ZSTD_compressStream2(cc, &ob, &ib, ZSTD_e_end);
    CHECK(r == 0);
    CHECK(ZSTD_getFrameContentSize(z, ob.pos) == ZSTD_CONTENTSIZE_UNKNOWN);
    CHECK(file_zstd_decompress(z, ob.pos, dst, N, "nosize", &err) == HOCT_ERR_CORRUPT);
    CHECKF(strstr(err.msg, "size") != NULL, "%s", err.msg);
    /* and one without checksum */
    ZSTD_CCtx_reset(cc, ZSTD_reset_session_and_parameters);
    ZSTD_CCtx_setParameter(cc, ZSTD_c_checksumFlag, 0);
    r = ZSTD_compress2(cc, z, cap, src, N);
    CHECK(!ZSTD_isError(r));
    CHECK(file_zstd_decompress(z, r, dst, N, "nosum", &err) == HOCT_ERR_CORRUPT);
    free(z);
    ZSTD_freeCCtx(cc);
  }

  /* a small frame damaged at every bit, cut at every length, with bytes after it, twice.
   * A flip that changes the decoded bytes must be refused (zstd's content checksum); a few
   * bits of the entropy-coded body do not change the output at all (unused table bits), and
   * such a frame decodes to the original bytes. Every flip in the frame header is refused.
   * Inside a .hoct file the section CRC catches those too (test_damage). */
  file_wbuf s = {0};
  REQUIRE_OK(file_zstd_compress(&s, src, 3000, 19, &err), err);
  unsigned char *d = malloc(2 * s.len + 64);
  int accepted = 0;
  for (size_t i = 0; i < s.len; i++)
    for (int bit = 0; bit < 8; bit++) {
      memcpy(d, s.data, s.len);
      d[i] ^= (unsigned char)(1u << bit);
      memset(dst, 0xa5, N + 16);
      hoct_status st = file_zstd_decompress(d, s.len, dst, 3000, "flip", &err);
      if (st == HOCT_OK) {
        accepted++;
        CHECKF(i >= 12, "bit %d of header byte %zu accepted", bit, i);
        CHECKF(memcmp(dst, src, 3000) == 0, "bit %d of byte %zu changed the output unnoticed", bit, i);
      } else {
        CHECKF(st == HOCT_ERR_CORRUPT, "bit %d of byte %zu: status %d", bit, i, (int)st);
      }
      int untouched = 1;
      for (size_t k = 3000; k < N + 16; k++) untouched &= dst[k] == 0xa5;
      CHECK(untouched);
    }
  CHECKF(accepted * 100 < (int)s.len * 8, "%d of %zu bit flips accepted", accepted, s.len * 8);
  printf("zstd: %d of %zu bit flips decode to the same bytes, all others refused\n", accepted,
         s.len * 8);
  for (size_t len = 0; len < s.len; len++)
    CHECKF(file_zstd_decompress(s.data, len, dst, 3000, "cut", &err) == HOCT_ERR_CORRUPT, "cut at %zu", len);
  memcpy(d, s.data, s.len);
  memcpy(d + s.len, s.data, s.len); /* two frames */
  CHECK(file_zstd_decompress(d, 2 * s.len, dst, 3000, "two", &err) == HOCT_ERR_CORRUPT);
  CHECK(file_zstd_decompress(d, 2 * s.len, dst, 6000, "two", &err) == HOCT_ERR_CORRUPT);
  d[s.len] = 0;
  CHECK(file_zstd_decompress(d, s.len + 1, dst, 3000, "trail", &err) == HOCT_ERR_CORRUPT);
  /* garbage */
  memset(d, 0x28, 64);
  CHECK(file_zstd_decompress(d, 64, dst, 3000, "junk", &err) == HOCT_ERR_CORRUPT);
  free(d);
  file_wbuf_free(&s);
  file_wbuf_free(&w);
  free(src);
  free(dst);
}

static void test_write_failures(void) {
  hoct_error err;
  const char *dir = hoct_test_tmpdir();
  unsigned char data[64] = {1, 2, 3};
  file_section s = {T_TREE, 0, data, sizeof data};

  /* the target's folder does not exist: fails, nothing appears */
  const char *nowhere = hoct_test_path("no/such/folder/x.hoct");
  CHECK(file_container_write(nowhere, FILE_CONTAINER_VERSION, &s, 1, &err) == HOCT_ERR_IO);
  CHECKF(strstr(err.msg, nowhere) == err.msg, "%s", err.msg);
  CHECK(!file_exists(hoct_test_path("no")));
  CHECK(hidden_entries(dir) == 0);

  /* an existing file, and a failure after the temporary was opened: the file stays as it was
   * and no temporary remains. RLIMIT_FSIZE makes the write itself fail, also for root. */
  const char *keep = hoct_test_path("keep.hoct");
  write_small(keep);
  size_t n0;
  unsigned char *before = slurp(keep, &n0);
  size_t bign = 4u << 20;
  unsigned char *big = calloc(1, bign);
  file_section bs = {T_CORN, 0, big, bign};
  struct rlimit old, lim;
  getrlimit(RLIMIT_FSIZE, &old);
  lim = old;
  lim.rlim_cur = 1u << 20;
  void (*oldsig)(int) = signal(SIGXFSZ, SIG_IGN);
  if (setrlimit(RLIMIT_FSIZE, &lim) == 0) {
    hoct_status st = file_container_write(keep, FILE_CONTAINER_VERSION, &bs, 1, &err);
    setrlimit(RLIMIT_FSIZE, &old);
    CHECKF(st == HOCT_ERR_IO, "status %d: %s", (int)st, err.msg);
    CHECKF(strstr(err.msg, keep) == err.msg, "%s", err.msg);
  } else {
    fprintf(stderr, "note: cannot lower RLIMIT_FSIZE, size-limit failure not tested\n");
  }
  signal(SIGXFSZ, oldsig);
  size_t n1;
  unsigned char *after = slurp(keep, &n1);
  CHECK(n1 == n0 && memcmp(before, after, n0) == 0);
  free(after);
  CHECK(hidden_entries(dir) == 0);

  /* the rename fails (the target is a folder): nothing left behind, the folder unchanged */
  const char *sub = hoct_test_path("afolder");
  CHECK(mkdir(sub, 0755) == 0);
  char inner[1100];
  snprintf(inner, sizeof inner, "%s/inside", sub);
  write_raw(inner, "x", 1);
  CHECK(file_container_write(sub, FILE_CONTAINER_VERSION, &s, 1, &err) == HOCT_ERR_IO);
  CHECKF(strstr(err.msg, sub) == err.msg, "%s", err.msg);
  CHECK(file_exists(inner));
  CHECK(hidden_entries(dir) == 0);

  /* a read-only folder (meaningless for root, who may write anyway) */
  if (geteuid() != 0) {
    const char *ro = hoct_test_path("ro");
    CHECK(mkdir(ro, 0755) == 0);
    char target[1100];
    snprintf(target, sizeof target, "%s/k.hoct", ro);
    write_small(target);
    CHECK(chmod(ro, 0555) == 0);
    CHECK(file_container_write(target, FILE_CONTAINER_VERSION, &bs, 1, &err) == HOCT_ERR_IO);
    size_t n2;
    unsigned char *kept = slurp(target, &n2);
    CHECK(n2 == n0 && memcmp(before, kept, n0) == 0);
    free(kept);
    CHECK(hidden_entries(ro) == 0);
    chmod(ro, 0755);
  }

  /* success over an existing file replaces it and leaves no temporary */
  REQUIRE_OK(file_container_write(keep, FILE_CONTAINER_VERSION, &bs, 1, &err), err);
  file_container c;
  REQUIRE_OK(file_container_read(keep, MAXB, &c, &err), err);
  CHECK(c.count == 1 && c.sec[0].size == bign);
  file_container_free(&c);
  CHECK(hidden_entries(dir) == 0);
  free(before);
  free(big);
}

static void test_put(void) {
  hoct_error err;
  const char *p = hoct_test_path("put.hoct");
  write_small(p);
  unsigned char s1[] = "isosurface at 500";
  unsigned char s2[] = "another surface";
  file_section add = {FILE_TAG('I', 'S', 'O', '1'), 3, s1, sizeof s1};
  REQUIRE_OK(file_container_put(p, MAXB, &add, &err), err); /* appends */
  file_container c;
  REQUIRE_OK(file_container_read(p, MAXB, &c, &err), err);
  CHECK(c.count == 5);
  CHECK(c.sec[4].tag == add.tag && c.sec[4].flags == 3 && c.sec[4].size == sizeof s1);
  CHECK(c.sec[0].size == sizeof small_a && memcmp(c.sec[0].data, small_a, sizeof small_a) == 0);
  CHECK(c.sec[1].size == 0 && c.sec[1].flags == 5);
  CHECK(c.sec[3].flags == 0xffffffffu);
  file_container_free(&c);
  file_section repl = {T_CORN, 9, s2, sizeof s2};
  REQUIRE_OK(file_container_put(p, MAXB, &repl, &err), err); /* replaces section 2 in place */
  REQUIRE_OK(file_container_read(p, MAXB, &c, &err), err);
  CHECK(c.count == 5);
  CHECK(c.sec[2].tag == T_CORN && c.sec[2].flags == 9 && c.sec[2].size == sizeof s2 &&
        memcmp(c.sec[2].data, s2, sizeof s2) == 0);
  CHECK(c.sec[3].tag == T_SURF && memcmp(c.sec[3].data, "surface", 7) == 0);
  /* replace by index from a container read from the same path */
  file_section rs = {T_SURF, 0, NULL, 0};
  REQUIRE_OK(file_container_replace(p, &c, 3, &rs, &err), err);
  CHECK(file_container_replace(p, &c, 7, &rs, &err) == HOCT_ERR_ARG);
  CHECK(file_container_replace(p, &c, -2, &rs, &err) == HOCT_ERR_ARG);
  file_container_free(&c);
  REQUIRE_OK(file_container_read(p, MAXB, &c, &err), err);
  CHECK(c.count == 5 && c.sec[3].size == 0 && c.sec[4].size == sizeof s1);
  REQUIRE_OK(file_container_replace(p, &c, -1, &add, &err), err);
  file_container_free(&c);
  REQUIRE_OK(file_container_read(p, MAXB, &c, &err), err);
  CHECK(c.count == 6 && file_container_index(&c, add.tag, 5) == 5);
  file_container_free(&c);
  CHECK(hidden_entries(hoct_test_tmpdir()) == 0);

  /* a damaged file is refused and left as it is */
  size_t n;
  unsigned char *b = slurp(p, &n);
  b[n - 1] ^= 0x40;
  write_raw(p, b, n);
  CHECK(file_container_put(p, MAXB, &add, &err) == HOCT_ERR_CORRUPT);
  CHECKF(strstr(err.msg, p) == err.msg, "%s", err.msg);
  size_t n2;
  unsigned char *b2 = slurp(p, &n2);
  CHECK(n2 == n && memcmp(b, b2, n) == 0);
  free(b);
  free(b2);

  /* a full container cannot grow */
  file_section many[FILE_CONTAINER_MAX_SECTIONS];
  for (int i = 0; i < FILE_CONTAINER_MAX_SECTIONS; i++) many[i] = (file_section){(uint32_t)i, 0, NULL, 0};
  REQUIRE_OK(file_container_write(p, FILE_CONTAINER_VERSION, many, FILE_CONTAINER_MAX_SECTIONS, &err), err);
  CHECK(file_container_put(p, MAXB, &add, &err) == HOCT_ERR_ARG);
  file_section same = {5, 1, s1, 3};
  REQUIRE_OK(file_container_put(p, MAXB, &same, &err), err); /* replacing still works */
}

static void test_buffers(void) {
  file_wbuf w = {0};
  file_wbuf_u8(&w, 0xab);
  file_wbuf_u16(&w, 0x1234);
  file_wbuf_u32(&w, 0xdeadbeefu);
  file_wbuf_u64(&w, 0x0102030405060708ull);
  file_wbuf_f32(&w, -1.5f);
  file_wbuf_f64(&w, 0.1);
  file_wbuf_bytes(&w, "xyz", 3);
  file_wbuf_bytes(&w, NULL, 0);
  for (int i = 0; i < 1000; i++) file_wbuf_u32(&w, (uint32_t)i); /* growth */
  CHECK(!w.failed && w.len == 1 + 2 + 4 + 8 + 4 + 8 + 3 + 4000);
  static const unsigned char head[] = {0xab, 0x34, 0x12, 0xef, 0xbe, 0xad, 0xde,
                                       8, 7, 6, 5, 4, 3, 2, 1, 0x00, 0x00, 0xc0, 0xbf};
  CHECK(memcmp(w.data, head, sizeof head) == 0);
  file_rbuf r;
  file_rbuf_init(&r, w.data, w.len);
  CHECK(file_rbuf_u8(&r) == 0xab);
  CHECK(file_rbuf_u16(&r) == 0x1234);
  CHECK(file_rbuf_u32(&r) == 0xdeadbeefu);
  CHECK(file_rbuf_u64(&r) == 0x0102030405060708ull);
  CHECK(file_rbuf_f32(&r) == -1.5f);
  CHECK(file_rbuf_f64(&r) == 0.1);
  const unsigned char *xyz = file_rbuf_bytes(&r, 3);
  CHECK(xyz && memcmp(xyz, "xyz", 3) == 0);
  int seq = 1;
  for (int i = 0; i < 1000; i++) seq &= file_rbuf_u32(&r) == (uint32_t)i;
  CHECK(seq && !r.failed && file_rbuf_left(&r) == 0);
  CHECK(file_rbuf_bytes(&r, 0) != NULL);
  CHECK(file_rbuf_u8(&r) == 0 && r.failed);
  CHECK(file_rbuf_bytes(&r, 0) == NULL); /* failure sticks */

  /* a short read fails without moving, and later reads fail too */
  file_rbuf_init(&r, w.data, 5);
  CHECK(file_rbuf_u32(&r) == 0xef1234abu); /* bytes 0..3 */
  CHECK(r.pos == 4);
  CHECK(file_rbuf_u32(&r) == 0 && r.failed && r.pos == 4);
  CHECK(file_rbuf_u8(&r) == 0); /* one byte is there, but the reader has failed */
  CHECK(file_rbuf_left(&r) == 0);
  file_rbuf_init(&r, w.data, 8);
  CHECK(file_rbuf_bytes(&r, SIZE_MAX) == NULL && r.failed);
  file_rbuf_init(&r, NULL, 100); /* no data: nothing to read */
  CHECK(file_rbuf_left(&r) == 0 && file_rbuf_bytes(&r, 0) != NULL && file_rbuf_u8(&r) == 0 && r.failed);

  /* an impossible size marks the buffer failed and later writes do nothing */
  size_t len = w.len;
  file_wbuf_bytes(&w, w.data, SIZE_MAX - 2);
  CHECK(w.failed && w.len == len);
  file_wbuf_u32(&w, 1);
  CHECK(w.len == len);
  hoct_error err;
  CHECK(file_zstd_compress(&w, "abc", 3, 1, &err) == HOCT_ERR_NOMEM);
  file_wbuf_free(&w);
  CHECK(w.data == NULL && w.len == 0 && w.cap == 0 && !w.failed);
  file_wbuf_free(&w);

  /* zlib's CRC-32 of the standard check string */
  CHECK(file_crc32("123456789", 9) == 0xcbf43926u);
  CHECK(file_crc32(NULL, 0) == 0);
}

int main(void) {
  test_buffers();
  test_roundtrip();
  test_damage();
  test_hostile();
  test_sealed_fuzz();
  test_zstd();
  test_write_failures();
  test_put();
  return hoct_test_done("test_container");
}
