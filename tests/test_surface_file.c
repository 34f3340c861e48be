/* test_surface_file.c: surface encodings stored in the .hoct file. A full-resolution and an
 * adaptive encoding round-trip through save/load (same bytes, same polygons, same statistics);
 * a second isovalue adds a section, the same key replaces it; the volume part still loads;
 * hoct_hsurface_get reuses a stored one; a damaged file (flipped bytes in the surface section)
 * is refused naming the file; a section truncated at every length, flipped at every byte, or
 * with hostile fields (counts, indices, planes, patches) re-framed with a valid checksum is
 * refused by the decoder without crashing. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "file/container.h"
#include "test_surface_util.h"

static int same_encoding(const hoct_hsurface *a, const hoct_hsurface *b) {
  hoct_error err;
  unsigned char *x, *y;
  size_t nx, ny;
  REQUIRE_OK(hoct_hsurface_encode(a, &x, &nx, &err), err);
  REQUIRE_OK(hoct_hsurface_encode(b, &y, &ny, &err), err);
  int same = nx == ny && memcmp(x, y, nx) == 0;
  free(x);
  free(y);
  size_t na, nb;
  hoct_xpolygon *pa = tsu_all_polys(a, &na), *pb = tsu_all_polys(b, &nb);
  same = same && na == nb;
  for (size_t i = 0; same && i < na; i++) same = tsu_poly_eq(&pa[i], &pb[i]);
  free(pa);
  free(pb);
  hoct_surface_stats sa, sb;
  hoct_hsurface_get_stats(a, &sa);
  hoct_hsurface_get_stats(b, &sb);
  same = same && memcmp(sa.nodes_before, sb.nodes_before, sizeof sa.nodes_before) == 0 &&
         memcmp(sa.nodes_after, sb.nodes_after, sizeof sa.nodes_after) == 0 &&
         sa.polygons_before == sb.polygons_before && sa.polygons_after == sb.polygons_after &&
         sa.explicit_polygons == sb.explicit_polygons;
  return same;
}

static void put_uv(file_wbuf *b, uint64_t v) {
  while (v >= 0x80) file_wbuf_u8(b, (uint8_t)(v | 0x80)), v >>= 7;
  file_wbuf_u8(b, (uint8_t)v);
}

/* a section with the header of `good` and a hand-made body */
static int decode_body(const unsigned char *good, const file_wbuf *body) {
  hoct_error err;
  file_wbuf sec = {0};
  file_wbuf_bytes(&sec, good, 52);
  memcpy(sec.data + 52 - 8, &body->len, 8); /* little-endian hosts only (as CI) */
  REQUIRE_OK(file_zstd_compress(&sec, body->data, body->len, 1, &err), err);
  hoct_hsurface *s = NULL;
  hoct_status st = hoct_hsurface_decode(sec.data, sec.len, "hostile.hoct: surface", &s, &err);
  int refused = st != HOCT_OK && !s && strstr(err.msg, "hostile.hoct") != NULL;
  hoct_hsurface_free(s);
  file_wbuf_free(&sec);
  return refused;
}

int main(void) {
  hoct_error err;
  hoct_volume *v = NULL;
  const int64_t d[3] = {21, 19, 17};
  REQUIRE_OK(hoct_phantom_torus(d, HOCT_INT16, 6, 2.6, &v, &err), err);
  hoct_tree *t = NULL;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = 4;
  o.q = 0;
  REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
  const char *path = hoct_test_path("t.hoct");
  REQUIRE_OK(hoct_tree_save(t, path, &err), err);
  hoct_hsurface *full = NULL, *ad = NULL, *back = NULL;
  REQUIRE_OK(hoct_hsurface_build(t, 1000, NULL, &full, &err), err);
  REQUIRE_OK(hoct_hsurface_build(t, 1000, TSU_OPTS(HOCT_SURFACE_ADAPTIVE, 1), &ad, &err), err);
  size_t npatch;
  hoct_hsurface_explicit(ad, &npatch);
  CHECK(npatch > 0);
  CHECK(hoct_hsurface_load(path, t, 1000, HOCT_SURFACE_FULL, &back, &err) == HOCT_OK && !back);
  REQUIRE_OK(hoct_hsurface_save(full, path, &err), err);
  REQUIRE_OK(hoct_hsurface_save(ad, path, &err), err);
  REQUIRE_OK(hoct_hsurface_load(path, t, 1000, HOCT_SURFACE_FULL, &back, &err), err);
  CHECK(back && same_encoding(full, back));
  hoct_hsurface_free(back);
  REQUIRE_OK(hoct_hsurface_load(path, t, 1000, HOCT_SURFACE_ADAPTIVE, &back, &err), err);
  CHECK(back && same_encoding(ad, back));
  CHECK(back && tsu_open_edges(back, d) == 0);
  hoct_hsurface_free(back);
  /* the same key replaces; a new isovalue appends; the volume part still loads */
  REQUIRE_OK(hoct_hsurface_save(full, path, &err), err);
  file_container c;
  memset(&c, 0, sizeof c);
  REQUIRE_OK(file_container_read(path, 1 << 30, &c, &err), err);
  int nsurf = 0, first = -1;
  for (int i = -1; (i = file_container_index(&c, FILE_TAG('S', 'U', 'R', 'F'), i + 1)) >= 0;)
    nsurf++, first = first < 0 ? i : first;
  CHECK(nsurf == 2);
  file_container_free(&c);
  hoct_hsurface *other = NULL;
  int reused = -1;
  REQUIRE_OK(hoct_hsurface_get(t, path, 990, NULL, &other, &reused, &err), err);
  CHECK(reused == 0);
  hoct_hsurface_free(other);
  REQUIRE_OK(hoct_hsurface_get(t, path, 990, NULL, &other, &reused, &err), err);
  CHECK(reused == 1 && hoct_hsurface_iso(other) == 990);
  hoct_hsurface_free(other);
  hoct_tree *t2 = NULL;
  REQUIRE_OK(hoct_tree_load(path, &t2, &err), err);
  hoct_tree_free(t2);
  /* a stored surface is refused for another tree */
  {
    hoct_tree *t3 = NULL;
    hoct_build_opts o3;
    hoct_build_opts_init(&o3);
    REQUIRE_OK(hoct_tree_build(v, &o3, &t3, &err), err);
    CHECK(hoct_hsurface_load(path, t3, 1000, HOCT_SURFACE_FULL, &back, &err) == HOCT_ERR_CORRUPT && !back);
    hoct_tree_free(t3);
  }
  /* damaged file: flip bytes inside the first surface section */
  REQUIRE_OK(file_container_read(path, 1 << 30, &c, &err), err);
  size_t off = (size_t)(c.sec[first].data - c.buf), size = (size_t)c.sec[first].size;
  unsigned char *bytes = malloc(c.len);
  memcpy(bytes, c.buf, c.len);
  size_t flen = c.len;
  file_container_free(&c);
  const char *bad = hoct_test_path("bad.hoct");
  for (size_t k = 0; k < size; k += size / 7 + 1) {
    bytes[off + k] ^= 0x5a;
    FILE *fp = fopen(bad, "wb");
    CHECK(fp && fwrite(bytes, 1, flen, fp) == flen);
    fclose(fp);
    hoct_status st = hoct_hsurface_load(bad, t, 1000, HOCT_SURFACE_FULL, &back, &err);
    CHECKF(st != HOCT_OK && !back && strstr(err.msg, "bad.hoct"), "flip at %zu: %s", k, err.msg);
    bytes[off + k] ^= 0x5a;
  }
  free(bytes);
  /* the decoder alone: truncation at every length, every byte flipped */
  unsigned char *enc;
  size_t elen;
  REQUIRE_OK(hoct_hsurface_encode(ad, &enc, &elen, &err), err);
  for (size_t k = 0; k < elen; k++) {
    hoct_status st = hoct_hsurface_decode(enc, k, "cut.hoct", &back, &err);
    CHECKF(st != HOCT_OK && !back, "truncated at %zu accepted", k);
  }
  long accepted = 0; /* flips in the zstd frame (the header's values are checked, not hashed) */
  for (size_t k = 52; k < elen; k++) {
    enc[k] ^= 0x21;
    if (hoct_hsurface_decode(enc, elen, "flip.hoct", &back, &err) == HOCT_OK) {
      accepted++; /* possible only where zstd ignores the bits; the section CRC catches them */
      hoct_hsurface_free(back);
      back = NULL;
    }
    enc[k] ^= 0x21;
  }
  CHECKF(accepted <= 4, "%ld flipped sections decoded", accepted);
  /* hostile bodies with valid framing */
  int L = hoct_hsurface_depth(ad);
  {
    file_wbuf b = {0}; /* a level claiming more nodes than it has */
    put_uv(&b, 1000);
    CHECK(decode_body(enc, &b));
    file_wbuf_free(&b);
  }
  {
    file_wbuf b = {0}; /* one leaf node with index out of range */
    for (int l = 0; l < L; l++) put_uv(&b, 0);
    put_uv(&b, 1);
    put_uv(&b, 1u << 30);
    file_wbuf_u8(&b, 1), file_wbuf_u8(&b, 0), file_wbuf_u8(&b, 0), put_uv(&b, 2);
    CHECK(decode_body(enc, &b));
    file_wbuf_free(&b);
  }
  {
    file_wbuf b = {0}; /* a bad direction, then a bad configuration */
    for (int bad_kind = 0; bad_kind < 3; bad_kind++) {
      b.len = 0;
      for (int l = 0; l < L; l++) put_uv(&b, 0);
      put_uv(&b, 1);
      put_uv(&b, 1);
      file_wbuf_u8(&b, bad_kind == 1 ? 9 : 1);
      file_wbuf_u8(&b, bad_kind == 2 ? 1 : 0);
      file_wbuf_u8(&b, bad_kind == 0 ? 13 : 0);
      put_uv(&b, 2);
      put_uv(&b, 0);
      for (int q = 0; q < 15 + L; q++) put_uv(&b, 0);
      CHECK(decode_body(enc, &b));
    }
    file_wbuf_free(&b);
  }
  {
    file_wbuf b = {0}; /* a patch vertex outside the volume; a huge patch count */
    for (int bad_kind = 0; bad_kind < 2; bad_kind++) {
      b.len = 0;
      for (int l = 0; l <= L; l++) put_uv(&b, 0);
      put_uv(&b, bad_kind ? (uint64_t)1 << 40 : 1);
      file_wbuf_u8(&b, 3), file_wbuf_u8(&b, 0), put_uv(&b, 4);
      for (int q = 0; q < 3; q++) put_uv(&b, 8), put_uv(&b, 4000), put_uv(&b, 8), put_uv(&b, 1);
      for (int q = 0; q < 15 + L; q++) put_uv(&b, 0);
      CHECK(decode_body(enc, &b));
    }
    file_wbuf_free(&b);
  }
  free(enc);
  hoct_hsurface_free(full);
  hoct_hsurface_free(ad);
  hoct_tree_free(t);
  hoct_volume_free(v);
  return hoct_test_done("test_surface_file");
}
