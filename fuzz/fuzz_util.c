/* fuzz_util.c: scratch files and the .hoct checksum fixer for the fuzz targets. */
#include "fuzz_util.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#define MAX_NAMES 8

static char dir[512];
static char names[MAX_NAMES][64];
static char paths[MAX_NAMES][600];
static int nnames = -1; /* -1: the folder is not made yet */

static void cleanup(void) {
  for (int i = 0; i < nnames; i++) unlink(paths[i]);
  /* files a hostile header made the reader create do not exist: readers only read */
  if (dir[0]) rmdir(dir);
}

const char *fuzz_path(const char *name) {
  if (nnames < 0) {
    const char *tmp = getenv("TMPDIR");
    if (!tmp || !*tmp) tmp = "/tmp";
    snprintf(dir, sizeof dir, "%s/hoct-fuzz-XXXXXX", tmp);
    if (!mkdtemp(dir)) {
      dir[0] = 0;
      return NULL;
    }
    nnames = 0;
    atexit(cleanup);
  }
  for (int i = 0; i < nnames; i++)
    if (strcmp(names[i], name) == 0) return paths[i];
  if (nnames == MAX_NAMES || strlen(name) >= sizeof names[0]) return NULL;
  snprintf(names[nnames], sizeof names[0], "%s", name);
  snprintf(paths[nnames], sizeof paths[0], "%s/%s", dir, name);
  return paths[nnames++];
}

int fuzz_write(const char *path, const void *data, size_t n) {
  FILE *f = fopen(path, "wb");
  if (!f) return -1;
  size_t w = n ? fwrite(data, 1, n, f) : 0;
  int bad = fclose(f) != 0 || w != n;
  return bad ? -1 : 0;
}

uint8_t fuzz_u8(fuzz_in *in) { return in->pos < in->n ? in->p[in->pos++] : 0; }
uint16_t fuzz_u16(fuzz_in *in) {
  uint16_t lo = fuzz_u8(in);
  return (uint16_t)(lo | (uint16_t)fuzz_u8(in) << 8);
}
uint32_t fuzz_u32(fuzz_in *in) {
  uint32_t lo = fuzz_u16(in);
  return lo | (uint32_t)fuzz_u16(in) << 16;
}

static uint32_t get32(const uint8_t *p) {
  return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static uint64_t get64(const uint8_t *p) { return get32(p) | (uint64_t)get32(p + 4) << 32; }
static void put32(uint8_t *p, uint32_t v) {
  for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static void put64(uint8_t *p, uint64_t v) {
  for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}

/* zlib's CRC-32 over any length (crc32 takes a uInt length) */
static uint32_t crc(const uint8_t *p, size_t n) {
  uLong c = crc32(0L, Z_NULL, 0);
  while (n) {
    uInt k = n > 0x40000000u ? 0x40000000u : (uInt)n;
    c = crc32(c, p, k);
    p += k, n -= k;
  }
  return (uint32_t)c;
}

enum { HEADER = 32, ENTRY = 32, MAX_SECTIONS = 64 };

void fuzz_hoct_fix(uint8_t *buf, size_t n, int mode) {
  if (n < HEADER) return;
  uint32_t count = get32(buf + 12);
  if (count > MAX_SECTIONS || HEADER + (size_t)ENTRY * count > n) return;
  size_t pos = HEADER + (size_t)ENTRY * count;
  for (uint32_t i = 0; i < count; i++) {
    uint8_t *e = buf + HEADER + (size_t)ENTRY * i;
    uint64_t off = get64(e + 8), size = get64(e + 16);
    if (mode >= 2) {
      put32(e + 28, 0);
      off = pos;
      if (size > n - off || i + 1 == count) size = n - off;
      put64(e + 8, off);
      put64(e + 16, size);
      pos = (size_t)(off + size);
    }
    if (off <= n && size <= n - off) put32(e + 24, size ? crc(buf + off, (size_t)size) : 0);
  }
  if (mode >= 2) put64(buf + 16, (uint64_t)n);
  put32(buf + 24, crc(buf + HEADER, (size_t)ENTRY * count));
  put32(buf + 28, crc(buf, 28));
}

void fuzz_hoct_sections(const uint8_t *buf, size_t n,
                        void (*fn)(void *ctx, uint32_t tag, const uint8_t *data, size_t size),
                        void *ctx) {
  if (n < HEADER) return;
  uint32_t count = get32(buf + 12);
  if (count > MAX_SECTIONS || HEADER + (size_t)ENTRY * count > n) return;
  for (uint32_t i = 0; i < count; i++) {
    const uint8_t *e = buf + HEADER + (size_t)ENTRY * i;
    uint64_t off = get64(e + 8), size = get64(e + 16);
    if (off <= n && size <= n - off) fn(ctx, get32(e), buf + off, (size_t)size);
  }
}
