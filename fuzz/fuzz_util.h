/* fuzz_util.h: what the fuzz targets share: one scratch folder per process for the files the
 * API needs a path to, and the .hoct checksum fixer. Never prints. */
#ifndef HOCT_FUZZ_UTIL_H
#define HOCT_FUZZ_UTIL_H

#include <stddef.h>
#include <stdint.h>

/* Every target defines this (libFuzzer's entry point; replay.c calls it too). */
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The path of file `name` ("in.nrrd") in this process's scratch folder, made on first use
 * under $TMPDIR (or /tmp) and removed with everything fuzz_path named at exit. The returned
 * string is static per name slot: at most 8 names per process, each under 64 bytes. NULL
 * when the folder cannot be made. */
const char *fuzz_path(const char *name);

/* Writes n bytes to path (truncating); 0 on success. */
int fuzz_write(const char *path, const void *data, size_t n);

/* Little-endian readers over a byte cursor that yield 0 past the end. */
typedef struct fuzz_in {
  const uint8_t *p;
  size_t n, pos;
} fuzz_in;
uint8_t fuzz_u8(fuzz_in *in);
uint16_t fuzz_u16(fuzz_in *in);
uint32_t fuzz_u32(fuzz_in *in);

/* The .hoct fixer (docs/file-format.md "Layout"), on a mutable copy of a file's bytes:
 *   mode 1: recompute every section CRC (where the entry lies inside the file), the table CRC
 *           and the header CRC, so that a mutation inside a section reaches the section's
 *           reader instead of the checksum test;
 *   mode 2: also lay the table out again: reserved = 0, each section starting where the
 *           previous one ends, sizes clipped to the file, the last section running to the end
 *           of the file, and the header's file size = n; then the checksums as in mode 1.
 * Does nothing to a file shorter than the header or with a table that does not fit. */
void fuzz_hoct_fix(uint8_t *buf, size_t n, int mode);

/* Walks the section table of a .hoct held in buf (no checks beyond bounds): calls fn for each
 * section whose bytes lie inside buf. */
void fuzz_hoct_sections(const uint8_t *buf, size_t n,
                        void (*fn)(void *ctx, uint32_t tag, const uint8_t *data, size_t size),
                        void *ctx);

#endif
