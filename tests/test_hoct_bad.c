/* Damaged and hostile .hoct files: every byte flipped, every length cut, sections rewritten
 * with valid checksums but wrong contents. Each load must fail with a message naming the
 * file (or, for a rewrite that happens to stay consistent, succeed with a sane tree), and
 * never crash (this test also runs under ASan + UBSan). */
#include <string.h>
#include "file/container.h"
#include "testutil.h"

static unsigned char *slurp(const char *path, size_t *n) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  *n = (size_t)ftell(f);
  fseek(f, 0, SEEK_SET);
  unsigned char *b = malloc(*n);
  if (fread(b, 1, *n, f) != *n) { free(b); b = NULL; }
  fclose(f);
  return b;
}

static void spit(const char *path, const unsigned char *b, size_t n) {
  FILE *f = fopen(path, "wb");
  if (!f || fwrite(b, 1, n, f) != n) { perror(path); exit(1); }
  fclose(f);
}

static int expect_fail(const char *path, const char *what, long at) {
  hoct_tree *t = NULL;
  hoct_error err = {0};
  hoct_status st = hoct_tree_load(path, &t, &err);
  if (st == HOCT_OK) {
    fprintf(stderr, "%s at %ld: damaged file loaded\n", what, at);
    hoct_tree_free(t);
    return 1;
  }
  if (t || !strstr(err.msg, path)) {
    fprintf(stderr, "%s at %ld: message does not name the file: %s\n", what, at, err.msg);
    return 1;
  }
  return 0;
}

static uint64_t rng = 0x9e3779b97f4a7c15ull;
static uint64_t next(void) { return hoct_test_rand(&rng); }

int main(void) {
  hoct_error err;
  int64_t d[3] = {9, 7, 5};
  hoct_volume *v;
  REQUIRE_OK(hoct_volume_create(d, HOCT_UINT16, &v, &err), err);
  for (int64_t i = 0; i < hoct_volume_count(v); i++)
    ((uint16_t *)v->data)[i] = (uint16_t)(i < 100 ? 500 : 500 + (next() % 300));
  for (int u = 0; u <= 4; u += 4) {
    hoct_tree *t;
    hoct_build_opts o;
    hoct_build_opts_init(&o);
    o.u = u;
    REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
    const char *good = hoct_test_path("good.hoct"), *bad = hoct_test_path("bad.hoct");
    REQUIRE_OK(hoct_tree_save(t, good, &err), err);
    hoct_tree_free(t);
    size_t n = 0;
    unsigned char *b = slurp(good, &n);
    CHECK(b != NULL);
    printf("u=%d: small .hoct of %zu bytes\n", u, n);
    int fails = 0;
    for (size_t i = 0; i < n; i++) {
      b[i] ^= 0xff;
      spit(bad, b, n);
      fails += expect_fail(bad, "byte flip", (long)i);
      b[i] ^= 0xff;
      unsigned char bit = (unsigned char)(1u << (i % 8));
      b[i] ^= bit;
      spit(bad, b, n);
      fails += expect_fail(bad, "bit flip", (long)i);
      b[i] ^= bit;
    }
    for (size_t len = 0; len < n; len++) {
      spit(bad, b, len);
      fails += expect_fail(bad, "cut", (long)len);
    }
    CHECKF(fails == 0, "%d damaged files were not refused properly", fails);

    /* hostile: a section changed and sealed again with correct checksums */
    file_container c;
    REQUIRE_OK(file_container_read(good, 1 << 20, &c, &err), err);
    int loaded = 0, refused = 0;
    for (int trial = 0; trial < 3000; trial++) {
      int s = trial % c.count;
      size_t sz = (size_t)c.sec[s].size;
      unsigned char *copy = malloc(sz + 8);
      memcpy(copy, c.sec[s].data, sz);
      int mode = (int)(next() % 3);
      size_t nsz = sz;
      if (mode == 0 && sz) copy[next() % sz] ^= (unsigned char)(1 + next() % 255);
      else if (mode == 1 && sz) nsz = next() % sz;
      else { nsz = sz + 1 + next() % 7; for (size_t q = sz; q < nsz; q++) copy[q] = (unsigned char)next(); }
      file_section secs[FILE_CONTAINER_MAX_SECTIONS];
      memcpy(secs, c.sec, sizeof(file_section) * (size_t)c.count);
      secs[s].data = copy;
      secs[s].size = nsz;
      REQUIRE_OK(file_container_write(bad, c.version, secs, c.count, &err), err);
      hoct_tree *h = NULL;
      hoct_error e2 = {0};
      if (hoct_tree_load(bad, &h, &e2) == HOCT_OK) {
        /* consistent by chance (e.g. a changed residual): it must still decode */
        hoct_volume *dv;
        REQUIRE_OK(hoct_tree_decode(h, &dv, &e2), e2);
        hoct_volume_free(dv);
        hoct_tree_free(h);
        loaded++;
      } else {
        CHECKF(strstr(e2.msg, bad) != NULL, "hostile section: message lacks the path: %s", e2.msg);
        refused++;
      }
      free(copy);
    }
    printf("u=%d: hostile sections: %d refused, %d consistent and decoded\n", u, refused, loaded);

    /* the corner section (tables, rANS bytes, raw bits): every byte changed and the section
     * cut, sealed again; each is refused, or consistent by chance and decodes */
    int corn = -1;
    for (int s = 0; s < c.count; s++)
      if (c.sec[s].tag == FILE_TAG('C', 'O', 'R', 'N')) corn = s;
    CHECK(corn >= 0);
    size_t csz = (size_t)c.sec[corn].size;
    unsigned char *cc = malloc(csz + 1);
    int crefused = 0, cloaded = 0, ccut = 0;
    /* (each write is an atomic, synced one: the cuts step by 5 bytes to keep this fast) */
    for (size_t i = 0; i < 2 * csz; i += i < csz ? 1 : 5) {
      memcpy(cc, c.sec[corn].data, csz);
      size_t nsz = csz;
      if (i < csz) cc[i] ^= (unsigned char)(1u << (i % 8));
      else nsz = i - csz;
      file_section secs[FILE_CONTAINER_MAX_SECTIONS];
      memcpy(secs, c.sec, sizeof(file_section) * (size_t)c.count);
      secs[corn].data = cc;
      secs[corn].size = nsz;
      REQUIRE_OK(file_container_write(bad, c.version, secs, c.count, &err), err);
      hoct_tree *h = NULL;
      hoct_error e2 = {0};
      if (hoct_tree_load(bad, &h, &e2) == HOCT_OK) {
        hoct_volume *dv;
        REQUIRE_OK(hoct_tree_decode(h, &dv, &e2), e2);
        hoct_volume_free(dv);
        hoct_tree_free(h);
        cloaded++;
        ccut += i >= csz;
      } else {
        CHECKF(strstr(e2.msg, bad) != NULL, "hostile corners: message lacks the path: %s", e2.msg);
        crefused++;
      }
    }
    free(cc);
    /* every cut of the corner section is refused */
    CHECKF(ccut == 0, "%d cut corner sections loaded", ccut);
    printf("u=%d: corner section of %zu bytes: %d refused, %d consistent\n", u, csz, crefused,
           cloaded);

    /* a file of an older format version names both versions */
    for (uint32_t old = 1; old <= 2; old++) {
      REQUIRE_OK(file_container_write(bad, old, c.sec, c.count, &err), err);
      hoct_tree *h = NULL;
      hoct_error e2 = {0};
      char want[64];
      snprintf(want, sizeof want, "older hoct, format version %u", (unsigned)old);
      CHECK(hoct_tree_load(bad, &h, &e2) == HOCT_ERR_UNSUPPORTED && !h);
      CHECKF(strstr(e2.msg, bad) && strstr(e2.msg, want) && strstr(e2.msg, "reads version 3"),
             "older version: %s", e2.msg);
    }
    file_container_free(&c);
    free(b);
  }
  hoct_volume_free(v);

  /* the committed bad files */
  const char *src = getenv("HOCT_TEST_SRC");
  static const char *files[] = {"bad/empty.hoct", "bad/not-hoct.hoct", "bad/truncated.hoct",
                                "bad/flipped.hoct", "bad/newer-version.hoct", NULL};
  for (int i = 0; src && files[i]; i++) {
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", src, files[i]);
    CHECKF(expect_fail(p, files[i], 0) == 0, "%s", files[i]);
  }
  hoct_tree *t;
  CHECK(hoct_tree_load("/nonexistent/x.hoct", &t, &err) == HOCT_ERR_IO &&
        strstr(err.msg, "/nonexistent/x.hoct"));
  return hoct_test_done("test_hoct_bad");
}
