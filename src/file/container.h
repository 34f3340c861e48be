/* The .hoct container: a versioned, sectioned binary file (internal API).
 * docs/file-format.md describes the bytes; this is the summary.
 *
 * Layout (all integers little-endian):
 *   header   32 bytes: magic "HOCT\r\n\x1a\n" (8 bytes), u32 format version, u32 section
 *            count, u64 file size, u32 CRC-32 of the section table, u32 CRC-32 of the
 *            header's first 28 bytes
 *   table    32 bytes per section: u32 tag, u32 flags, u64 offset, u64 size, u32 CRC-32 of
 *            the section's bytes, u32 reserved (0)
 *   sections the bytes, in table order, each starting where the table says. The first one
 *            starts right after the table, each next one right after the previous one, and
 *            the last one ends at the end of the file: no gaps, no padding, so that every
 *            byte of the file is covered by the magic or by a checksum.
 * The 32-byte header keeps this layout in every format version (a later version may change
 * the table and the sections), so that a reader can always tell a damaged header from a file
 * made by a newer hoct.
 * A reader checks magic, header checksum, version, the declared size against the file's
 * real size, the section count, the table checksum, the sections' places (inside the file,
 * in order, no overlap) and every section checksum, before returning any section.
 * CRC-32 is zlib's (the ISO-HDLC / PNG / gzip one).
 */
#ifndef HOCT_CONTAINER_H
#define HOCT_CONTAINER_H

#include "hoct/common.h"

/* The format versions this build reads; it writes any of them (the caller picks, normally the
 * newest). A file with a larger version is refused with HOCT_ERR_UNSUPPORTED ("made by a newer
 * hoct, format version N"). */
#define FILE_CONTAINER_VERSION_MIN 1
#define FILE_CONTAINER_VERSION 3

#define FILE_CONTAINER_MAX_SECTIONS 64
#define FILE_CONTAINER_HEADER_SIZE 32
#define FILE_CONTAINER_ENTRY_SIZE 32
/* A tag is four characters, stored so that the file shows them in order: FILE_TAG('T','R','E','E'). */
#define FILE_TAG(a, b, c, d) \
  ((uint32_t)(a) | ((uint32_t)(b) << 8) | ((uint32_t)(c) << 16) | ((uint32_t)(d) << 24))
/* The surface stage's tag (surface/surface_file.c), here because the tree stage, which reads
 * the file first, reports the bytes of those sections apart (hoct info). */
#define FILE_TAG_SURF FILE_TAG('S', 'U', 'R', 'F')

/* One section. flags belong to whoever defines the tag; the container stores them verbatim.
 * data may be NULL when size is 0. A tag may occur several times (e.g. one surface section per
 * isovalue). */
typedef struct file_section {
  uint32_t tag;
  uint32_t flags;
  const unsigned char *data;
  uint64_t size;
} file_section;

/* A container read into memory. sec[i].data points into buf (never NULL, also for empty
 * sections), so it lives until file_container_free. */
typedef struct file_container {
  unsigned char *buf; /* the whole file, owned */
  size_t len;
  uint32_t version;
  int count;
  file_section sec[FILE_CONTAINER_MAX_SECTIONS];
} file_container;

/* Writes the sections atomically to path (see util.h: temporary file, fsync, rename; "-" is
 * standard output). Fails with HOCT_ERR_ARG for an unknown version, count outside
 * 0..FILE_CONTAINER_MAX_SECTIONS or a non-empty section without data; on any failure a file
 * that existed under path is unchanged and no temporary file remains. The sections may point
 * into a container read from the same path (the old file stays in place until the rename). */
hoct_status file_container_write(const char *path, uint32_t version, const file_section *secs,
                                 int count, hoct_error *err);
/* The same where the last section goes on past its data with len[i] bytes of each open
 * file fd[i] in turn, from their offset 0 (a bounded build's corner records, kept on disk;
 * one file per process of an MPI build): crc is the CRC-32 of that whole section (data,
 * then the files' bytes; file_crc32_combine). */
typedef struct file_tail {
  int n;
  const int *fd;
  const uint64_t *len;
  uint32_t crc;
} file_tail;
hoct_status file_container_write_tail(const char *path, uint32_t version,
                                      const file_section *secs, int count,
                                      const file_tail *tail, hoct_error *err);
/* CRC-32 of a then b, from their CRCs and b's length (zlib's crc32_combine). */
uint32_t file_crc32_combine(uint32_t crc_a, uint32_t crc_b, uint64_t len_b);
/* Reads and verifies a whole container; files larger than max_bytes are refused. Allocates
 * only the file's bytes. Errors name the path and say what is wrong ("section table checksum
 * mismatch", "file cut short: 812 of 4096 bytes", ...): HOCT_ERR_IO when the file cannot be
 * read, HOCT_ERR_FORMAT when it is not a .hoct file, is cut short, has trailing bytes, an
 * unknown version or is larger than max_bytes, HOCT_ERR_UNSUPPORTED when it was made by a
 * newer hoct, HOCT_ERR_CORRUPT when a checksum or the table's structure does not hold.
 * On failure *c is left empty (safe to free). */
hoct_status file_container_read(const char *path, uint64_t max_bytes, file_container *c,
                                hoct_error *err);
/* The first section with this tag, or NULL. */
const file_section *file_container_find(const file_container *c, uint32_t tag);
/* Index of the first section with this tag at index >= from, or -1 (to walk repeated tags:
 * for (int i = -1; (i = file_container_index(c, tag, i + 1)) >= 0;) ...). */
int file_container_index(const file_container *c, uint32_t tag, int from);
/* Frees the buffer and empties *c; safe on an empty or already freed container. */
void file_container_free(file_container *c);

/* Rewrites c (normally read from path) to path atomically with sec put at index: 0..count-1
 * replaces that section, -1 or count appends one (HOCT_ERR_ARG when that would exceed
 * FILE_CONTAINER_MAX_SECTIONS). The other sections keep their order, tags, flags and bytes;
 * the version stays c->version. c itself is not changed. */
hoct_status file_container_replace(const char *path, const file_container *c, int index,
                                   const file_section *sec, hoct_error *err);
/* Reads and verifies path (at most max_bytes), then replaces the first section with sec's tag
 * or, when there is none, appends sec; atomic. A damaged file is refused and left as it is. */
hoct_status file_container_put(const char *path, uint64_t max_bytes, const file_section *sec,
                               hoct_error *err);

/* CRC-32 (zlib's) of n bytes, any n. */
uint32_t file_crc32(const void *p, size_t n);

/* Growing little-endian byte buffer for building sections; start from {0} (all zero). On
 * allocation failure (or a size that would overflow) `failed` is set and later writes do
 * nothing; check it once at the end. */
typedef struct file_wbuf {
  unsigned char *data;
  size_t len, cap;
  int failed;
} file_wbuf;
void file_wbuf_bytes(file_wbuf *b, const void *p, size_t n);
void file_wbuf_u8(file_wbuf *b, uint8_t v);
void file_wbuf_u16(file_wbuf *b, uint16_t v);
void file_wbuf_u32(file_wbuf *b, uint32_t v);
void file_wbuf_u64(file_wbuf *b, uint64_t v);
void file_wbuf_f32(file_wbuf *b, float v);  /* IEEE 754 bits, little-endian */
void file_wbuf_f64(file_wbuf *b, double v); /* IEEE 754 bits, little-endian */
/* Frees the bytes and resets *b to all zero (ready for reuse). */
void file_wbuf_free(file_wbuf *b);

/* Bounds-checked reader over a section. Reading past the end sets `failed` and yields 0 (NULL
 * for bytes); once failed, every later read fails too and pos stays where it was, so a parser
 * may read a whole record and check `failed` once. */
typedef struct file_rbuf {
  const unsigned char *data;
  size_t len, pos;
  int failed;
} file_rbuf;
void file_rbuf_init(file_rbuf *r, const unsigned char *data, size_t len);
const unsigned char *file_rbuf_bytes(file_rbuf *r, size_t n); /* NULL when short */
uint8_t file_rbuf_u8(file_rbuf *r);
uint16_t file_rbuf_u16(file_rbuf *r);
uint32_t file_rbuf_u32(file_rbuf *r);
uint64_t file_rbuf_u64(file_rbuf *r);
float file_rbuf_f32(file_rbuf *r);
double file_rbuf_f64(file_rbuf *r);
/* Bytes left to read (0 once failed). */
size_t file_rbuf_left(const file_rbuf *r);

/* zstd wrappers. compress appends one compressed frame of src to out; the frame records its
 * content size and carries zstd's content checksum. decompress requires src to be exactly one
 * such frame holding exactly expected bytes (a bound the caller derived from the dimensions)
 * and fails with HOCT_ERR_CORRUPT otherwise (no content size, a different one, no checksum,
 * damaged, trailing bytes), naming `what` ("corner samples of scan.hoct"). It writes at most
 * expected bytes to dst and allocates nothing in proportion to what the frame claims.
 * "Damaged" means: any change to the frame header, and any change to the body that changes
 * the decoded bytes (zstd's content checksum, 32 bits). A few body bits (unused bits of the
 * entropy tables) can change without changing the output; such a frame yields the original
 * bytes. Stored in a .hoct section, every changed bit is caught by the section's CRC first. */
hoct_status file_zstd_compress(file_wbuf *out, const void *src, size_t n, int level,
                               hoct_error *err);
hoct_status file_zstd_decompress(const unsigned char *src, size_t n, void *dst, size_t expected,
                                 const char *what, hoct_error *err);
/* The checks of file_zstd_decompress that need no output: src is exactly one such frame
 * recording exactly expected bytes, with a checksum, and small enough for zstd's format to
 * hold expected bytes (at most 128 KiB per 3 bytes). For a caller that checks what the
 * sections claim before it allocates anything (same errors as decompress). */
hoct_status file_zstd_check(const unsigned char *src, size_t n, uint64_t expected,
                            const char *what, hoct_error *err);

#endif
