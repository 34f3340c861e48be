/* The .hoct container: writing, verifying reading, byte buffers and zstd wrappers.
 *
 * The reader trusts nothing in the file: it reads the whole file (bounded by the caller's
 * max_bytes) and then checks, in this order, the magic, the header checksum, the version, the
 * declared size against the real one, the section count, the table checksum, the place of
 * every section and every section's checksum. Nothing else is allocated, and every size is
 * compared against the bytes really there before it is used.
 */
#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>
#include <zstd.h>
#include "file/container.h"
#include "util/alloc.h"
#include "util/util.h"

static const unsigned char magic[8] = {'H', 'O', 'C', 'T', '\r', '\n', 0x1a, '\n'};

/* ---- little-endian helpers ---- */

static uint32_t get_u32(const unsigned char *p) {
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
         ((uint32_t)p[3] << 24);
}

static uint64_t get_u64(const unsigned char *p) {
  return (uint64_t)get_u32(p) | ((uint64_t)get_u32(p + 4) << 32);
}

static void put_u32(unsigned char *p, uint32_t v) {
  for (int i = 0; i < 4; i++) p[i] = (unsigned char)(v >> (8 * i));
}

static void put_u64(unsigned char *p, uint64_t v) {
  for (int i = 0; i < 8; i++) p[i] = (unsigned char)(v >> (8 * i));
}

uint32_t file_crc32(const void *p, size_t n) {
  const unsigned char *b = p;
  uLong crc = crc32(0L, Z_NULL, 0);
  /* zlib takes uInt lengths: feed large buffers in pieces */
  while (n > 0) {
    uInt chunk = n > (size_t)(1u << 30) ? (uInt)(1u << 30) : (uInt)n;
    crc = crc32(crc, b, chunk);
    b += chunk;
    n -= chunk;
  }
  return (uint32_t)crc;
}

/* A tag for messages: 'TREE' when printable, else 0x12345678. buf holds at least 16. */
static const char *tag_text(uint32_t tag, char *buf) {
  int printable = 1;
  for (int i = 0; i < 4; i++) {
    unsigned c = (tag >> (8 * i)) & 0xff;
    if (c < 0x20 || c > 0x7e || c == '\'') printable = 0;
  }
  if (printable) {
    buf[0] = '\'';
    for (int i = 0; i < 4; i++) buf[1 + i] = (char)((tag >> (8 * i)) & 0xff);
    buf[5] = '\'';
    buf[6] = 0;
  } else {
    snprintf(buf, 16, "0x%08x", (unsigned)tag);
  }
  return buf;
}

/* ---- writing ---- */

/* "version 1" or "versions 1 to 3", for messages */
static const char *known_versions(char *buf, size_t n) {
  if (FILE_CONTAINER_VERSION_MIN == FILE_CONTAINER_VERSION)
    snprintf(buf, n, "version %d", FILE_CONTAINER_VERSION);
  else
    snprintf(buf, n, "versions %d to %d", FILE_CONTAINER_VERSION_MIN, FILE_CONTAINER_VERSION);
  return buf;
}

static int version_known(uint32_t v) {
  return v >= FILE_CONTAINER_VERSION_MIN && v <= FILE_CONTAINER_VERSION;
}

hoct_status file_container_write(const char *path, uint32_t version, const file_section *secs,
                                 int count, hoct_error *err) {
  return file_container_write_tail(path, version, secs, count, NULL, err);
}

uint32_t file_crc32_combine(uint32_t a, uint32_t b, uint64_t len_b) {
  return (uint32_t)crc32_combine(a, b, (z_off_t)len_b);
}

/* Appends the tail's files to the write a; crc: the section's CRC so far, which with them
 * must come to the tail's (a scratch file that reads back otherwise is an error, not a
 * damaged output). */
static hoct_status copy_tail(util_atomic *a, const char *path, const file_tail *t, uLong crc,
                             hoct_error *err) {
  unsigned char *buf = util_malloc(1 << 20);
  if (!buf) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  hoct_status st = HOCT_OK;
  for (int i = 0; !st && i < t->n; i++)
    for (uint64_t done = 0; !st && done < t->len[i];) {
      size_t k = t->len[i] - done < (1u << 20) ? (size_t)(t->len[i] - done) : (1u << 20);
      ssize_t got = pread(t->fd[i], buf, k, (off_t)done);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) {
        st = hoct_fail(err, HOCT_ERR_IO, "%s: cannot read back the scratch file: %s", path,
                       got < 0 ? strerror(errno) : "it is shorter than written");
        break;
      }
      crc = crc32(crc, buf, (uInt)got);
      st = util_atomic_write(a, buf, (size_t)got, err);
      done += (uint64_t)got;
    }
  free(buf);
  if (!st && (uint32_t)crc != t->crc)
    st = hoct_fail(err, HOCT_ERR_IO, "%s: the scratch files read back differ from what was "
                   "written (checksum)", path);
  return st;
}

hoct_status file_container_write_tail(const char *path, uint32_t version,
                                      const file_section *secs, int count,
                                      const file_tail *tail, hoct_error *err) {
  if (!path) return hoct_fail(err, HOCT_ERR_ARG, "container write: no path");
  char vb[48];
  if (!version_known(version))
    return hoct_fail(err, HOCT_ERR_ARG, "%s: cannot write format version %u (this hoct writes %s)",
                     path, (unsigned)version, known_versions(vb, sizeof vb));
  if (count < 0 || count > FILE_CONTAINER_MAX_SECTIONS)
    return hoct_fail(err, HOCT_ERR_ARG, "%s: %d sections, a container holds 0 to %d", path, count,
                     FILE_CONTAINER_MAX_SECTIONS);
  if (count > 0 && !secs) return hoct_fail(err, HOCT_ERR_ARG, "%s: no sections given", path);

  unsigned char header[FILE_CONTAINER_HEADER_SIZE];
  unsigned char table[FILE_CONTAINER_MAX_SECTIONS * FILE_CONTAINER_ENTRY_SIZE];
  uint64_t pos = FILE_CONTAINER_HEADER_SIZE + (uint64_t)count * FILE_CONTAINER_ENTRY_SIZE;
  char tb[16];
  for (int i = 0; i < count; i++) {
    const file_section *s = &secs[i];
    if (s->size > 0 && !s->data)
      return hoct_fail(err, HOCT_ERR_ARG, "%s: section %d (tag %s) has %llu bytes but no data", path,
                       i, tag_text(s->tag, tb), (unsigned long long)s->size);
    if (s->size > (uint64_t)SIZE_MAX || s->size > UINT64_MAX - pos)
      return hoct_fail(err, HOCT_ERR_ARG, "%s: section %d (tag %s) is too large", path, i,
                       tag_text(s->tag, tb));
    const int tl = tail && i == count - 1;
    uint64_t size = s->size;
    for (int f = 0; tl && f < tail->n; f++) size += tail->len[f];
    unsigned char *e = table + (size_t)i * FILE_CONTAINER_ENTRY_SIZE;
    put_u32(e, s->tag);
    put_u32(e + 4, s->flags);
    put_u64(e + 8, pos);
    put_u64(e + 16, size);
    put_u32(e + 24, tl ? tail->crc : s->size ? file_crc32(s->data, (size_t)s->size) : file_crc32(NULL, 0));
    put_u32(e + 28, 0);
    pos += size;
  }
  size_t table_len = (size_t)count * FILE_CONTAINER_ENTRY_SIZE;
  memcpy(header, magic, 8);
  put_u32(header + 8, version);
  put_u32(header + 12, (uint32_t)count);
  put_u64(header + 16, pos);
  put_u32(header + 24, file_crc32(table, table_len));
  put_u32(header + 28, file_crc32(header, 28));

  util_atomic a;
  hoct_status st = util_atomic_open(&a, path, err);
  if (st != HOCT_OK) return st;
  st = util_atomic_write(&a, header, sizeof header, err);
  if (st == HOCT_OK) st = util_atomic_write(&a, table, table_len, err);
  for (int i = 0; st == HOCT_OK && i < count; i++)
    if (secs[i].size) st = util_atomic_write(&a, secs[i].data, (size_t)secs[i].size, err);
  if (st == HOCT_OK && tail && count > 0) {
    const file_section *ls = &secs[count - 1];
    st = copy_tail(&a, path, tail, ls->size ? file_crc32(ls->data, (size_t)ls->size) : file_crc32(NULL, 0), err);
  }
  if (st != HOCT_OK) {
    util_atomic_abort(&a);
    return st;
  }
  return util_atomic_commit(&a, err); /* aborts by itself on failure */
}

/* ---- reading ---- */

/* Checks the bytes of a whole file; c->buf and c->len are set, fills the rest. */
static hoct_status verify(const char *path, file_container *c, hoct_error *err) {
  const unsigned char *b = c->buf;
  size_t len = c->len;
  char tb[16];

  if (len == 0) return hoct_fail(err, HOCT_ERR_FORMAT, "%s: empty file, not a .hoct file", path);
  size_t m = len < 8 ? len : 8;
  if (memcmp(b, magic, m) != 0) {
    /* "HOCT\n\x1a\n": the \r\n of the signature was turned into \n by a text-mode copy */
    if (len >= 7 && memcmp(b, "HOCT\n\x1a\n", 7) == 0)
      return hoct_fail(err, HOCT_ERR_FORMAT,
                       "%s: not a usable .hoct file: line endings were changed (copied as text?)",
                       path);
    if (len >= 4 && memcmp(b, "HOCT", 4) == 0)
      return hoct_fail(err, HOCT_ERR_FORMAT, "%s: damaged .hoct signature", path);
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: not a .hoct file (no HOCT signature)", path);
  }
  if (len < FILE_CONTAINER_HEADER_SIZE) {
    if (len >= 24) {
      uint64_t declared = get_u64(b + 16);
      if (declared > len)
        return hoct_fail(err, HOCT_ERR_FORMAT, "%s: file cut short: %zu of %llu bytes", path, len,
                         (unsigned long long)declared);
    }
    return hoct_fail(err, HOCT_ERR_FORMAT,
                     "%s: file cut short: %zu bytes, the header alone needs %d", path, len,
                     FILE_CONTAINER_HEADER_SIZE);
  }
  uint32_t version = get_u32(b + 8);
  uint32_t count = get_u32(b + 12);
  uint64_t declared = get_u64(b + 16);
  uint32_t table_crc = get_u32(b + 24);
  if (get_u32(b + 28) != file_crc32(b, 28))
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: header checksum mismatch: the file is damaged",
                     path);
  char vb[48];
  if (version > FILE_CONTAINER_VERSION)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                     "%s: made by a newer hoct, format version %u (this one reads %s)", path,
                     (unsigned)version, known_versions(vb, sizeof vb));
  if (version < FILE_CONTAINER_VERSION_MIN)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: unknown format version %u (this hoct reads %s)",
                     path, (unsigned)version, known_versions(vb, sizeof vb));
  if (declared > len)
    return hoct_fail(err, HOCT_ERR_FORMAT, "%s: file cut short: %zu of %llu bytes", path, len,
                     (unsigned long long)declared);
  if (declared < len)
    return hoct_fail(err, HOCT_ERR_FORMAT,
                     "%s: %llu trailing bytes after the declared end of the file at byte %llu",
                     path, (unsigned long long)(len - declared), (unsigned long long)declared);
  if (count > FILE_CONTAINER_MAX_SECTIONS)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: declares %u sections, at most %d are allowed",
                     path, (unsigned)count, FILE_CONTAINER_MAX_SECTIONS);
  size_t table_len = (size_t)count * FILE_CONTAINER_ENTRY_SIZE;
  if (table_len > len - FILE_CONTAINER_HEADER_SIZE)
    return hoct_fail(err, HOCT_ERR_CORRUPT,
                     "%s: section table of %u entries does not fit in the file's %zu bytes", path,
                     (unsigned)count, len);
  const unsigned char *table = b + FILE_CONTAINER_HEADER_SIZE;
  if (file_crc32(table, table_len) != table_crc)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: section table checksum mismatch: the file is damaged",
                     path);

  uint64_t pos = FILE_CONTAINER_HEADER_SIZE + (uint64_t)table_len;
  for (uint32_t i = 0; i < count; i++) {
    const unsigned char *e = table + (size_t)i * FILE_CONTAINER_ENTRY_SIZE;
    uint32_t tag = get_u32(e), flags = get_u32(e + 4);
    uint64_t off = get_u64(e + 8), size = get_u64(e + 16);
    uint32_t crc = get_u32(e + 24), reserved = get_u32(e + 28);
    if (reserved != 0)
      return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: section %u (tag %s): reserved field is %u, not 0",
                       path, (unsigned)i, tag_text(tag, tb), (unsigned)reserved);
    if (off < pos)
      return hoct_fail(err, HOCT_ERR_CORRUPT,
                       "%s: section %u (tag %s) starts at byte %llu, inside %s (it must start at %llu)",
                       path, (unsigned)i, tag_text(tag, tb), (unsigned long long)off,
                       i == 0 ? "the header or section table" : "the previous section",
                       (unsigned long long)pos);
    if (off > pos)
      return hoct_fail(err, HOCT_ERR_CORRUPT,
                       "%s: section %u (tag %s) starts at byte %llu, leaving a gap after byte %llu",
                       path, (unsigned)i, tag_text(tag, tb), (unsigned long long)off,
                       (unsigned long long)pos);
    if (size > (uint64_t)len - off)
      return hoct_fail(err, HOCT_ERR_CORRUPT,
                       "%s: section %u (tag %s) of %llu bytes at byte %llu runs past the end of the file (%zu bytes)",
                       path, (unsigned)i, tag_text(tag, tb), (unsigned long long)size,
                       (unsigned long long)off, len);
    if (file_crc32(b + off, (size_t)size) != crc)
      return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: section %u (tag %s) checksum mismatch: the file is damaged",
                       path, (unsigned)i, tag_text(tag, tb));
    c->sec[i].tag = tag;
    c->sec[i].flags = flags;
    c->sec[i].data = b + off;
    c->sec[i].size = size;
    pos = off + size;
  }
  if (pos != len)
    return hoct_fail(err, HOCT_ERR_CORRUPT,
                     "%s: %llu bytes after the last section belong to no section", path,
                     (unsigned long long)(len - pos));
  c->version = version;
  c->count = (int)count;
  return HOCT_OK;
}

hoct_status file_container_read(const char *path, uint64_t max_bytes, file_container *c,
                                hoct_error *err) {
  memset(c, 0, sizeof *c);
  if (!path) return hoct_fail(err, HOCT_ERR_ARG, "container read: no path");
  size_t limit = max_bytes > (uint64_t)SIZE_MAX ? SIZE_MAX : (size_t)max_bytes;
  hoct_status st = util_read_file(path, limit, &c->buf, &c->len, err);
  if (st != HOCT_OK) {
    memset(c, 0, sizeof *c);
    return st;
  }
  st = verify(path, c, err);
  if (st != HOCT_OK) file_container_free(c);
  return st;
}

int file_container_index(const file_container *c, uint32_t tag, int from) {
  if (!c) return -1;
  for (int i = from < 0 ? 0 : from; i < c->count; i++)
    if (c->sec[i].tag == tag) return i;
  return -1;
}

const file_section *file_container_find(const file_container *c, uint32_t tag) {
  int i = file_container_index(c, tag, 0);
  return i < 0 ? NULL : &c->sec[i];
}

void file_container_free(file_container *c) {
  if (!c) return;
  free(c->buf);
  memset(c, 0, sizeof *c);
}

hoct_status file_container_replace(const char *path, const file_container *c, int index,
                                   const file_section *sec, hoct_error *err) {
  if (!path || !c || !sec) return hoct_fail(err, HOCT_ERR_ARG, "container rewrite: missing argument");
  if (c->count < 0 || c->count > FILE_CONTAINER_MAX_SECTIONS || index < -1 || index > c->count)
    return hoct_fail(err, HOCT_ERR_ARG, "%s: no section %d to replace (the container has %d)",
                     path, index, c->count);
  if (index == -1) index = c->count;
  if (index == c->count && c->count == FILE_CONTAINER_MAX_SECTIONS)
    return hoct_fail(err, HOCT_ERR_ARG, "%s: cannot add a section, the container already has %d",
                     path, FILE_CONTAINER_MAX_SECTIONS);
  file_section secs[FILE_CONTAINER_MAX_SECTIONS];
  int n = c->count;
  memcpy(secs, c->sec, (size_t)n * sizeof secs[0]);
  secs[index] = *sec;
  if (index == n) n++;
  return file_container_write(path, c->version, secs, n, err);
}

hoct_status file_container_put(const char *path, uint64_t max_bytes, const file_section *sec,
                               hoct_error *err) {
  if (!path || !sec) return hoct_fail(err, HOCT_ERR_ARG, "container rewrite: missing argument");
  file_container c;
  hoct_status st = file_container_read(path, max_bytes, &c, err);
  if (st != HOCT_OK) return st;
  st = file_container_replace(path, &c, file_container_index(&c, sec->tag, 0), sec, err);
  file_container_free(&c);
  return st;
}

/* ---- growing write buffer ---- */

/* Room for n more bytes; returns 0 (and marks the buffer failed) when there is none. */
static int wbuf_reserve(file_wbuf *b, size_t n) {
  if (b->failed) return 0;
  if (n > SIZE_MAX - b->len) {
    b->failed = 1;
    return 0;
  }
  size_t need = b->len + n;
  if (need <= b->cap) return 1;
  size_t cap = b->cap ? b->cap : 256;
  while (cap < need) cap = cap > SIZE_MAX / 2 ? need : cap * 2;
  unsigned char *d = util_realloc(b->data, cap);
  if (!d) {
    b->failed = 1;
    return 0;
  }
  b->data = d;
  b->cap = cap;
  return 1;
}

void file_wbuf_bytes(file_wbuf *b, const void *p, size_t n) {
  if (n == 0 || !wbuf_reserve(b, n)) return;
  memcpy(b->data + b->len, p, n);
  b->len += n;
}

void file_wbuf_u8(file_wbuf *b, uint8_t v) { file_wbuf_bytes(b, &v, 1); }

void file_wbuf_u16(file_wbuf *b, uint16_t v) {
  unsigned char p[2] = {(unsigned char)v, (unsigned char)(v >> 8)};
  file_wbuf_bytes(b, p, 2);
}

void file_wbuf_u32(file_wbuf *b, uint32_t v) {
  unsigned char p[4];
  put_u32(p, v);
  file_wbuf_bytes(b, p, 4);
}

void file_wbuf_u64(file_wbuf *b, uint64_t v) {
  unsigned char p[8];
  put_u64(p, v);
  file_wbuf_bytes(b, p, 8);
}

void file_wbuf_f32(file_wbuf *b, float v) {
  uint32_t u;
  memcpy(&u, &v, 4);
  file_wbuf_u32(b, u);
}

void file_wbuf_f64(file_wbuf *b, double v) {
  uint64_t u;
  memcpy(&u, &v, 8);
  file_wbuf_u64(b, u);
}

void file_wbuf_free(file_wbuf *b) {
  if (!b) return;
  free(b->data);
  memset(b, 0, sizeof *b);
}

/* ---- bounds-checked reader ---- */

static const unsigned char empty_bytes[1];

void file_rbuf_init(file_rbuf *r, const unsigned char *data, size_t len) {
  r->data = data ? data : empty_bytes;
  r->len = data ? len : 0;
  r->pos = 0;
  r->failed = 0;
}

const unsigned char *file_rbuf_bytes(file_rbuf *r, size_t n) {
  if (r->failed || r->pos > r->len || n > r->len - r->pos) {
    r->failed = 1;
    return NULL;
  }
  const unsigned char *p = r->data + r->pos;
  r->pos += n;
  return p;
}

uint8_t file_rbuf_u8(file_rbuf *r) {
  const unsigned char *p = file_rbuf_bytes(r, 1);
  return p ? p[0] : 0;
}

uint16_t file_rbuf_u16(file_rbuf *r) {
  const unsigned char *p = file_rbuf_bytes(r, 2);
  return p ? (uint16_t)(p[0] | (p[1] << 8)) : 0;
}

uint32_t file_rbuf_u32(file_rbuf *r) {
  const unsigned char *p = file_rbuf_bytes(r, 4);
  return p ? get_u32(p) : 0;
}

uint64_t file_rbuf_u64(file_rbuf *r) {
  const unsigned char *p = file_rbuf_bytes(r, 8);
  return p ? get_u64(p) : 0;
}

float file_rbuf_f32(file_rbuf *r) {
  uint32_t u = file_rbuf_u32(r);
  float v;
  memcpy(&v, &u, 4);
  return v;
}

double file_rbuf_f64(file_rbuf *r) {
  uint64_t u = file_rbuf_u64(r);
  double v;
  memcpy(&v, &u, 8);
  return v;
}

size_t file_rbuf_left(const file_rbuf *r) {
  return r->failed || r->pos > r->len ? 0 : r->len - r->pos;
}

/* ---- zstd ---- */

hoct_status file_zstd_compress(file_wbuf *out, const void *src, size_t n, int level,
                               hoct_error *err) {
  static const unsigned char nothing[1];
  if (!out || (n > 0 && !src)) return hoct_fail(err, HOCT_ERR_ARG, "zstd: missing argument");
  if (!src) src = nothing;
  if (out->failed) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory while building a section");
  size_t bound = ZSTD_compressBound(n);
  if (ZSTD_isError(bound)) return hoct_fail(err, HOCT_ERR_ARG, "zstd: %zu bytes are too many to compress", n);
  if (!wbuf_reserve(out, bound))
    return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory compressing %zu bytes", n);
  ZSTD_CCtx *cc = ZSTD_createCCtx();
  if (!cc) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory compressing %zu bytes", n);
  size_t r = ZSTD_CCtx_setParameter(cc, ZSTD_c_compressionLevel, level);
  if (!ZSTD_isError(r)) r = ZSTD_CCtx_setParameter(cc, ZSTD_c_contentSizeFlag, 1);
  if (!ZSTD_isError(r)) r = ZSTD_CCtx_setParameter(cc, ZSTD_c_checksumFlag, 1);
  if (!ZSTD_isError(r)) r = ZSTD_compress2(cc, out->data + out->len, out->cap - out->len, src, n);
  ZSTD_freeCCtx(cc);
  if (ZSTD_isError(r))
    return hoct_fail(err, HOCT_ERR_ARG, "zstd compression failed: %s", ZSTD_getErrorName(r));
  out->len += r;
  return HOCT_OK;
}

hoct_status file_zstd_check(const unsigned char *src, size_t n, uint64_t expected,
                            const char *what, hoct_error *err) {
  if (!what) what = "compressed data";
  if (!src || n == 0) return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: compressed data is empty", what);
  if (n < 5 || get_u32(src) != ZSTD_MAGICNUMBER)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: not a zstd frame (damaged)", what);
  unsigned long long size = ZSTD_getFrameContentSize(src, n);
  if (size == ZSTD_CONTENTSIZE_ERROR)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: not a zstd frame (damaged)", what);
  if (size == ZSTD_CONTENTSIZE_UNKNOWN)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: zstd frame does not record its size", what);
  if (size != (unsigned long long)expected)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: zstd frame holds %llu bytes, expected %llu",
                     what, size, (unsigned long long)expected);
  /* A frame descriptor byte follows the 4-byte magic (getFrameContentSize succeeded, so it is
   * there): our frames always carry a checksum, and the unused bit must be clear, so that no
   * change to the descriptor goes unnoticed. */
  unsigned fhd = src[4];
  if (!(fhd & 0x04))
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: zstd frame has no checksum (damaged)", what);
  if (fhd & 0x10)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: zstd frame descriptor is damaged", what);
  size_t fsize = ZSTD_findFrameCompressedSize(src, n);
  if (ZSTD_isError(fsize))
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: damaged zstd frame: %s", what, ZSTD_getErrorName(fsize));
  if (fsize != n)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: %zu bytes after the zstd frame", what, n - fsize);
  /* zstd's format: a block holds at most 128 KiB and has a 3-byte header, so n bytes cannot
   * hold more than n / 3 blocks' worth (a frame that claims more is not a real frame) */
  if (expected / ZSTD_BLOCKSIZE_MAX > n / 3)
    return hoct_fail(err, HOCT_ERR_CORRUPT,
                     "%s: a zstd frame of %zu bytes cannot hold %llu bytes", what, n,
                     (unsigned long long)expected);
  return HOCT_OK;
}

hoct_status file_zstd_decompress(const unsigned char *src, size_t n, void *dst, size_t expected,
                                 const char *what, hoct_error *err) {
  if (!what) what = "compressed data";
  if (src && n && !dst && expected > 0)
    return hoct_fail(err, HOCT_ERR_ARG, "%s: no room to decompress into", what);
  hoct_status st = file_zstd_check(src, n, expected, what, err);
  if (st) return st;
  unsigned char dummy[1];
  size_t r = ZSTD_decompress(dst ? dst : dummy, expected, src, n);
  if (ZSTD_isError(r))
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: damaged zstd data: %s", what, ZSTD_getErrorName(r));
  if (r != expected)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: zstd frame gave %zu bytes, expected %zu", what, r,
                     expected);
  return HOCT_OK;
}
