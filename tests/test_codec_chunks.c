/* The corner chunks (docs/codec.md, "Chunks"): on phantoms of every type and on crops of the
 * shared scans that span several chunks, at u from 0 to 16,
 *  - a build on 1 and on 3 threads writes the same bytes;
 *  - every decoded sample is within u of the original (bit-exact at u = 0);
 *  - an opened file reports what a loaded one does, before decoding anything;
 *  - a box decoded alone from a freshly opened file, and boxes decoded one after another
 *    from one opened file, equal the same boxes of a whole decode, as does the rest decoded
 *    after them (hoct_tree_decode_all);
 * and damaged chunks with valid section checksums (a flipped byte, a truncated record, a
 * record claiming more samples than its part of the box holds, or samples moved between
 * parts) are refused naming the chunk. */
#include <string.h>
#include "file/container.h"
#include "testutil.h"

static uint64_t rng = 0x243f6a8885a308d3ull;

static unsigned char *slurp(const char *path, size_t *n) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  *n = (size_t)ftell(f);
  fseek(f, 0, SEEK_SET);
  unsigned char *b = malloc(*n ? *n : 1);
  if (fread(b, 1, *n, f) != *n) {
    free(b);
    b = NULL;
  }
  fclose(f);
  return b;
}

static hoct_volume *box_of(const hoct_volume *v, const int64_t lo[3], const int64_t hi[3]) {
  hoct_error err = {0};
  int64_t d[3] = {hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1};
  hoct_volume *b;
  REQUIRE_OK(hoct_volume_create(d, v->type, &b, &err), err);
  size_t s = hoct_type_size(v->type);
  for (int64_t z = 0; z < d[2]; z++)
    for (int64_t y = 0; y < d[1]; y++)
      memcpy((char *)b->data + s * (size_t)(d[0] * (y + d[1] * z)),
             (const char *)v->data +
                 s * (size_t)(lo[0] + v->dims[0] * (lo[1] + y + v->dims[1] * (lo[2] + z))),
             s * (size_t)d[0]);
  return b;
}

static void random_box(const int64_t dims[3], int64_t lo[3], int64_t hi[3]) {
  for (int a = 0; a < 3; a++) {
    int64_t len = 2 + (int64_t)(hoct_test_rand(&rng) % (uint64_t)(dims[a] < 40 ? dims[a] - 1 : 40));
    if (len > dims[a]) len = dims[a];
    lo[a] = (int64_t)(hoct_test_rand(&rng) % (uint64_t)(dims[a] - len + 1));
    hi[a] = lo[a] + len - 1;
  }
}

static void check(const hoct_volume *v, double u, const char *what) {
  hoct_error err = {0};
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = u;
  const char *p1 = hoct_test_path("c1.hoct"), *p3 = hoct_test_path("c3.hoct");
  hoct_tree *t;
  REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
  REQUIRE_OK(hoct_tree_save(t, p1, &err), err);
  hoct_tree_free(t);
  o.threads = 3;
  REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
  REQUIRE_OK(hoct_tree_save(t, p3, &err), err);
  hoct_tree_free(t);
  size_t n1, n3;
  unsigned char *b1 = slurp(p1, &n1), *b3 = slurp(p3, &n3);
  CHECKF(b1 && b3 && n1 == n3 && memcmp(b1, b3, n1) == 0,
         "%s u=%g: 1 and 3 threads wrote different files (%zu, %zu bytes)", what, u, n1, n3);
  free(b1);
  free(b3);

  hoct_tree *l, *op;
  REQUIRE_OK(hoct_tree_load(p1, &l, &err), err);
  const hoct_volume *full = hoct_tree_volume(l);
  double e = hoct_test_max_diff(full, v);
  CHECKF(u > 0 ? e <= u : hoct_test_same_bits(full, v), "%s u=%g: max error %g", what, u, e);
  REQUIRE_OK(hoct_tree_open(p1, &op, &err), err);
  hoct_tree_set_threads(op, 2); /* the boxes below decode their chunks on 2 threads */
  CHECK(!hoct_tree_decoded(op) && hoct_tree_volume(op) == NULL);
  hoct_tree_info a, b;
  hoct_tree_get_info(l, &a);
  hoct_tree_get_info(op, &b);
  CHECKF(a.stored_samples == b.stored_samples && a.samples_from_nonleaf == b.samples_from_nonleaf &&
             a.compressed_bytes == b.compressed_bytes && a.terminal[a.depth - 1] == b.terminal[b.depth - 1],
         "%s u=%g: opened and loaded info differ (%lld/%lld stored, %lld/%lld filled)", what, u,
         (long long)a.stored_samples, (long long)b.stored_samples,
         (long long)a.samples_from_nonleaf, (long long)b.samples_from_nonleaf);

  /* boxes: the corners of the volume, across chunk faces, random ones */
  const int64_t *d = v->dims;
  int64_t boxes[12][6] = {
    {0, 0, 0, 1, 1, 1},
    {d[0] - 2, d[1] - 2, d[2] - 2, d[0] - 1, d[1] - 1, d[2] - 1},
    {60, 60, 60, 70, 70, 70},
    {0, 0, 0, 63, 63, 63},
    {64, 0, 0, 127, 63, 63},
  };
  int nb = 5;
  for (; nb < 12; nb++) random_box(d, boxes[nb], boxes[nb] + 3);
  for (int k = 0; k < nb; k++) {
    int64_t *lo = boxes[k], *hi = boxes[k] + 3;
    int ok = 1;
    for (int a = 0; a < 3; a++) {
      if (hi[a] > d[a] - 1) hi[a] = d[a] - 1;
      if (lo[a] > hi[a] - 1) lo[a] = hi[a] - 1;
      ok = ok && lo[a] >= 0;
    }
    if (!ok) continue;
    hoct_volume *want = box_of(full, lo, hi), *got = NULL, *alone = NULL;
    REQUIRE_OK(hoct_tree_decode_box(op, lo, hi, &got, &err), err);
    CHECKF(hoct_test_same_bits(got, want), "%s u=%g: box %d (%lld..%lld, %lld..%lld, %lld..%lld) "
           "differs from the whole decode", what, u, k, (long long)lo[0], (long long)hi[0],
           (long long)lo[1], (long long)hi[1], (long long)lo[2], (long long)hi[2]);
    if (k < 5) { /* alone, from a fresh open */
      hoct_tree *f;
      REQUIRE_OK(hoct_tree_open(p1, &f, &err), err);
      REQUIRE_OK(hoct_tree_decode_box(f, lo, hi, &alone, &err), err);
      CHECKF(hoct_test_same_bits(alone, want), "%s u=%g: box %d alone differs", what, u, k);
      hoct_volume_free(alone);
      hoct_tree_free(f);
    }
    hoct_volume_free(want);
    hoct_volume_free(got);
  }
  REQUIRE_OK(hoct_tree_decode_all(op, &err), err);
  CHECKF(hoct_test_same_bits(hoct_tree_volume(op), full),
         "%s u=%g: decode_all after boxes differs from a load", what, u);
  hoct_tree_free(op);
  hoct_tree_free(l);
}

/* ---- damaged chunks ---------------------------------------------------------------- */

static uint64_t get_varint(const unsigned char *p, size_t *at) {
  uint64_t v = 0;
  for (int s = 0; s < 64; s += 7) {
    unsigned char b = p[(*at)++];
    v |= (uint64_t)(b & 0x7f) << s;
    if (!(b & 0x80)) break;
  }
  return v;
}
static void put_varint(unsigned char *p, size_t *at, uint64_t v) {
  while (v >= 0x80) {
    p[(*at)++] = (unsigned char)(v | 0x80);
    v >>= 7;
  }
  p[(*at)++] = (unsigned char)v;
}
static uint64_t le(const unsigned char *p, int n) {
  uint64_t v = 0;
  for (int i = 0; i < n; i++) v |= (uint64_t)p[i] << (8 * i);
  return v;
}

typedef struct corn {
  size_t head;                 /* bytes before the chunk table */
  uint64_t n;                  /* records */
  size_t off[512];             /* each record's offset in the section */
  uint64_t size[512];
} corn;

static void parse_corn(const unsigned char *s, corn *c) {
  size_t at = 8;
  uint64_t mode = le(s + at, 8);
  at += 8;
  if (mode == 1) {
    uint64_t nv = le(s + at, 8);
    at += 8;
    for (uint64_t i = 0; i < nv; i++) get_varint(s, &at);
  }
  at += 16;
  at += 8 + (size_t)le(s + at, 8);
  at += 4;
  c->n = le(s + at, 8);
  at += 8;
  c->head = at;
  for (uint64_t x = 0; x < c->n && x < 512; x++) {
    c->size[x] = get_varint(s, &at);
    at += 4;
  }
  for (uint64_t x = 0; x < c->n && x < 512; x++) {
    c->off[x] = at;
    at += c->size[x];
  }
}

/* The section with record x replaced by rec (its table entry and CRC remade). */
static unsigned char *with_record(const unsigned char *s, const corn *c, uint64_t x,
                                  const unsigned char *rec, size_t rlen, size_t *out_n) {
  size_t cap = c->off[c->n - 1] + c->size[c->n - 1] + rlen + 64;
  unsigned char *o = malloc(cap);
  memcpy(o, s, c->head);
  size_t at = c->head;
  for (uint64_t k = 0; k < c->n; k++) {
    const unsigned char *r = k == x ? rec : s + c->off[k];
    size_t n = k == x ? rlen : (size_t)c->size[k];
    put_varint(o, &at, n);
    uint32_t crc = file_crc32(r, n);
    for (int i = 0; i < 4; i++) o[at++] = (unsigned char)(crc >> (8 * i));
  }
  for (uint64_t k = 0; k < c->n; k++) {
    const unsigned char *r = k == x ? rec : s + c->off[k];
    size_t n = k == x ? rlen : (size_t)c->size[k];
    memcpy(o + at, r, n);
    at += n;
  }
  *out_n = at;
  return o;
}

/* Writes the file with CORN replaced; then opens it and decodes the box of chunk x - 1:
 * the message of the first step that fails (or "" when none does). */
static void damaged(const file_container *fc, int corn_i, const unsigned char *sec, size_t n,
                    const int64_t lo[3], const int64_t hi[3], const char *want, uint64_t x,
                    const char *what) {
  hoct_error err = {0};
  file_section secs[8];
  memcpy(secs, fc->sec, sizeof(file_section) * (size_t)fc->count);
  secs[corn_i].data = sec;
  secs[corn_i].size = n;
  const char *bad = hoct_test_path("damaged.hoct");
  REQUIRE_OK(file_container_write(bad, fc->version, secs, fc->count, &err), err);
  hoct_tree *t = NULL;
  hoct_volume *v = NULL;
  hoct_error e2 = {0};
  hoct_status st = hoct_tree_open(bad, &t, &e2);
  if (!st) st = hoct_tree_decode_box(t, lo, hi, &v, &e2);
  char chunk[64];
  snprintf(chunk, sizeof chunk, "corner chunk %llu ", (unsigned long long)x);
  CHECKF(st && !v && strstr(e2.msg, bad) && strstr(e2.msg, chunk) && strstr(e2.msg, want),
         "%s: want \"%s%s\", got %d \"%s\"", what, chunk, want, (int)st, e2.msg);
  hoct_volume_free(v);
  hoct_tree_free(t);
  /* and a whole load fails too */
  CHECKF(hoct_tree_load(bad, &t, &e2) != HOCT_OK && !t, "%s: the whole file loaded", what);
}

static void damage(const hoct_volume *v) {
  hoct_error err = {0};
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = 1;
  hoct_tree *t;
  REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
  const char *good = hoct_test_path("good.hoct");
  REQUIRE_OK(hoct_tree_save(t, good, &err), err);
  hoct_tree_free(t);
  file_container fc;
  REQUIRE_OK(file_container_read(good, (uint64_t)1 << 30, &fc, &err), err);
  int ci = -1;
  for (int s = 0; s < fc.count; s++)
    if (fc.sec[s].tag == FILE_TAG('C', 'O', 'R', 'N')) ci = s;
  if (ci < 0) { fprintf(stderr, "no CORN section\n"); exit(1); }
  const unsigned char *s = fc.sec[ci].data;
  corn c;
  parse_corn(s, &c);
  if (c.n <= 2 || c.n >= 512) { fprintf(stderr, "%llu chunks\n", (unsigned long long)c.n); exit(1); }
  /* record x = chunk x - 1: the box inside it */
  const uint64_t x = 2;
  const int64_t lo[3] = {64 + 10, 10, 10}, hi[3] = {64 + 20, 20, 20};
  const unsigned char *r = s + c.off[x];
  size_t rn = (size_t)c.size[x], sn;
  unsigned char *rec = malloc(rn + 64), *sec;

  /* a flipped byte with the record's checksum left as it was */
  sec = malloc(fc.sec[ci].size);
  memcpy(sec, s, fc.sec[ci].size);
  sec[c.off[x] + rn / 2] ^= 0x40;
  damaged(&fc, ci, sec, fc.sec[ci].size, lo, hi, "fails its checksum", x, "flipped byte");
  free(sec);

  /* a truncated record */
  memcpy(rec, r, rn - 1);
  sec = with_record(s, &c, x, rec, rn - 1, &sn);
  damaged(&fc, ci, sec, sn, lo, hi, "is malformed", x, "truncated record");
  free(sec);

  /* more samples than its inside holds, and samples moved from the inside to the faces */
  size_t at = 0;
  uint64_t np[3];
  for (int p = 0; p < 3; p++) np[p] = get_varint(r, &at);
  size_t rest = at;
  for (int k = 0; k < 2; k++) {
    size_t w = 0;
    /* one point moved into the inside from a part that has one */
    uint64_t m[3] = {np[0], np[1], k == 0 ? (uint64_t)1 << 40 : np[2] + 1};
    if (k == 1 && np[1] > 0) m[1]--;
    else if (k == 1) m[0]--;
    for (int p = 0; p < 3; p++) put_varint(rec, &w, m[p]);
    memcpy(rec + w, r + rest, rn - rest);
    sec = with_record(s, &c, x, rec, w + rn - rest, &sn);
    damaged(&fc, ci, sec, sn, lo, hi, k == 0 ? "is malformed" : "the structure needs", x,
            k == 0 ? "huge count" : "moved count");
    free(sec);
  }
  free(rec);
  file_container_free(&fc);
}

static hoct_volume *crop(const hoct_volume *v, const int64_t d[3]) {
  int64_t lo[3], hi[3];
  for (int a = 0; a < 3; a++) {
    int64_t n = d[a] < v->dims[a] ? d[a] : v->dims[a];
    lo[a] = (v->dims[a] - n) / 2;
    hi[a] = lo[a] + n - 1;
  }
  return box_of(v, lo, hi);
}

int main(void) {
  hoct_error err = {0};
  const int64_t pd[3] = {150, 131, 97};
  static const hoct_type types[] = {HOCT_UINT8, HOCT_INT8, HOCT_UINT16, HOCT_INT16, HOCT_INT32,
                                    HOCT_FLOAT32};
  for (int k = 0; k < 6; k++) {
    hoct_volume *v;
    char what[64];
    snprintf(what, sizeof what, "random %s", hoct_type_name(types[k]));
    double lo = types[k] == HOCT_INT8 ? -120 : 0, hi = types[k] == HOCT_UINT8 ? 250 : types[k] == HOCT_INT8 ? 120 : 3000;
    REQUIRE_OK(hoct_phantom_random(pd, types[k], 3 + (uint64_t)k, lo, hi, 2, &v, &err), err);
    check(v, 0, what);
    check(v, types[k] == HOCT_FLOAT32 ? 0.5 : 4, what);
    hoct_volume_free(v);
  }
  {
    hoct_volume *v;
    REQUIRE_OK(hoct_phantom_shepp_logan(pd, HOCT_INT16, &v, &err), err);
    for (int u = 0; u <= 16; u = u ? 4 * u : 1) check(v, u, "shepp-logan int16");
    damage(v);
    hoct_volume_free(v);
    /* few values: coded as their indices */
    REQUIRE_OK(hoct_phantom_random(pd, HOCT_INT16, 11, 0, 2000, 3, &v, &err), err);
    int16_t *s = v->data;
    for (int64_t i = 0; i < hoct_volume_count(v); i++) s[i] = (int16_t)(62 * (s[i] / 62));
    check(v, 4, "few values int16");
    hoct_volume_free(v);
    /* not deeper than one chunk */
    const int64_t sd[3] = {40, 33, 9};
    REQUIRE_OK(hoct_phantom_marschner_lobb(sd, HOCT_UINT8, &v, &err), err);
    check(v, 1, "marschner-lobb uint8, one chunk");
    hoct_volume_free(v);
  }
  const int64_t cd[3] = {200, 170, 100};
  for (int i = 0; hoct_test_scans[i]; i++) {
    char rel[256];
    snprintf(rel, sizeof rel, "%s/%s.nhdr", hoct_test_scans[i], hoct_test_scans[i]);
    const char *p = hoct_test_data(rel);
    if (!p) {
      printf("%s: not found, skipped\n", rel);
      continue;
    }
    hoct_volume *v;
    REQUIRE_OK(hoct_volume_read(p, NULL, &v, &err), err);
    hoct_volume *c = crop(v, cd);
    hoct_volume_free(v);
    for (int u = 0; u <= 4; u += 4) check(c, u, hoct_test_scans[i]);
    hoct_volume_free(c);
  }
  return hoct_test_done("test_codec_chunks");
}
