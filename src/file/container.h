/* The .hoct container: a versioned, sectioned binary file (internal API).
 *
 * Layout (all integers little-endian):
 *   header   magic "HOCT\r\n\x1a\n" (8 bytes), u32 format version, u32 section count,
 *            u64 file size, u32 CRC-32 of the section table, u32 CRC-32 of the header's
 *            first 28 bytes
 *   table    per section: u32 tag, u32 flags, u64 offset, u64 size, u32 CRC-32 of the
 *            section's bytes, u32 reserved (0)
 *   sections the bytes, in table order, each starting where the table says
 * A reader checks magic, version, sizes against the file's real size and against each other
 * (no overlap, inside the file), and every checksum, before returning any section.
 */
#ifndef HOCT_CONTAINER_H
#define HOCT_CONTAINER_H

#include "hoct/common.h"

#define HOCT_CONTAINER_MAX_SECTIONS 64
#define HOCT_TAG(a, b, c, d) \
  ((uint32_t)(a) | ((uint32_t)(b) << 8) | ((uint32_t)(c) << 16) | ((uint32_t)(d) << 24))

typedef struct hoct_section {
  uint32_t tag;
  uint32_t flags;
  const unsigned char *data;
  uint64_t size;
} hoct_section;

typedef struct hoct_container {
  unsigned char *buf; /* the whole file, owned */
  size_t len;
  uint32_t version;
  int count;
  hoct_section sec[HOCT_CONTAINER_MAX_SECTIONS];
} hoct_container;

/* Writes the sections atomically to path (see util.h: temporary file, fsync, rename). */
hoct_status hoct_container_write(const char *path, uint32_t version, const hoct_section *secs,
                                 int count, hoct_error *err);
/* Reads and verifies a whole container; files larger than max_bytes are refused. Errors name
 * the path and say what is wrong ("section table checksum mismatch", "file cut short: 812 of
 * 4096 bytes", ...). */
hoct_status hoct_container_read(const char *path, uint64_t max_bytes, hoct_container *c,
                                hoct_error *err);
/* The first section with this tag, or NULL. */
const hoct_section *hoct_container_find(const hoct_container *c, uint32_t tag);
void hoct_container_free(hoct_container *c);

/* Growing little-endian byte buffer for building sections. On allocation failure `failed`
 * is set and later writes do nothing. */
typedef struct hoct_wbuf {
  unsigned char *data;
  size_t len, cap;
  int failed;
} hoct_wbuf;
void hoct_wbuf_bytes(hoct_wbuf *b, const void *p, size_t n);
void hoct_wbuf_u8(hoct_wbuf *b, uint8_t v);
void hoct_wbuf_u32(hoct_wbuf *b, uint32_t v);
void hoct_wbuf_u64(hoct_wbuf *b, uint64_t v);
void hoct_wbuf_f64(hoct_wbuf *b, double v);
void hoct_wbuf_free(hoct_wbuf *b);

/* Bounds-checked reader over a section. Reading past the end sets `failed` and yields 0. */
typedef struct hoct_rbuf {
  const unsigned char *data;
  size_t len, pos;
  int failed;
} hoct_rbuf;
void hoct_rbuf_init(hoct_rbuf *r, const unsigned char *data, size_t len);
const unsigned char *hoct_rbuf_bytes(hoct_rbuf *r, size_t n); /* NULL when short */
uint8_t hoct_rbuf_u8(hoct_rbuf *r);
uint32_t hoct_rbuf_u32(hoct_rbuf *r);
uint64_t hoct_rbuf_u64(hoct_rbuf *r);
double hoct_rbuf_f64(hoct_rbuf *r);

/* zstd wrappers. compress appends a compressed frame of src to out. decompress requires the
 * frame to hold exactly expected bytes (a bound the caller derived from the dimensions) and
 * fails with HOCT_ERR_CORRUPT otherwise, naming `what` ("corner samples of scan.hoct"). */
hoct_status hoct_zstd_compress(hoct_wbuf *out, const void *src, size_t n, int level,
                               hoct_error *err);
hoct_status hoct_zstd_decompress(const unsigned char *src, size_t n, void *dst, size_t expected,
                                 const char *what, hoct_error *err);

#endif
