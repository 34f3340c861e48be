/* hoct/slab.h: reading a volume file a slab of z-slices at a time, in memory bounded by the
 * slab: the input half of the bounded-memory build (issue 16).
 *
 * A slab is the slices z0 <= k < z1 of the volume: (z1 - z0) * nx * ny samples, stored as a
 * hoct_volume stores them (i fastest, then j, then k). Slabs may be read in any order and
 * any size; slabs [0, a), [a, b), ..., [c, nz) laid end to end are the bytes that
 * hoct_volume_read gives for the same file and options: the same byte order, the same type
 * (NIfTI's scl_slope and scl_inter applied, the result float32 unless every scaled value is
 * an integer that the stored type holds), the same NaN and Inf policy.
 *
 * Formats: raw (opts->raw), NRRD raw and gzip (.nrrd, .nhdr, attached or detached data),
 * NIfTI-1 (.nii, .nii.gz), MetaImage, raw or compressed (.mha, .mhd), and binary VTK legacy
 * (.vtk). ASCII VTK and DICOM are refused with HOCT_ERR_UNSUPPORTED (read them whole with
 * hoct_volume_read).
 *
 * Memory, besides the caller's buffer: under 5 MiB, whatever the volume's size (measured by
 * tests/test_io_slabs_rss.c).
 *  - Uncompressed data are read (pread) straight into the buffer: nothing else is resident.
 *    (A mapping of the file was measured slower and larger: the bytes are copied into the
 *    caller's buffer either way.)
 *  - Compressed data are inflated forward. A slab that starts before the end of the last one
 *    read restarts the stream from its beginning: reading in increasing z is the fast path,
 *    backwards costs inflating everything before each slab again.
 *  - Opening reads the header only, except when the result is float32 (float files, and NIfTI
 *    files with a scaling): the NaN/Inf policy and NIfTI's choice of type depend on every
 *    sample, so opening then reads all of them once, in 4 MiB pieces.
 *
 * Errors name the file and the reason, as hoct_volume_read's do; bad slab bounds and short
 * buffers are HOCT_ERR_ARG. A compressed stream's checksum is checked when its last slice is
 * read: damage that still inflates shows there, not before. After an error the reader stays
 * usable (a compressed stream starts again from its beginning).
 *
 * A reader keeps a file position: use it from one thread at a time (readers of the same
 * file opened apart are independent). */
#ifndef HOCT_SLAB_H
#define HOCT_SLAB_H

#include "hoct/volume.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hoct_slab_reader hoct_slab_reader;

/* Opens `path` as hoct_volume_read would (opts as there; NULL means the defaults) and checks
 * its header and sizes against the file. On failure *out is NULL. */
HOCT_API hoct_status hoct_slab_reader_open(const char *path, const hoct_read_opts *opts,
                                           hoct_slab_reader **out, hoct_error *err);

/* The volume without its samples: dims, the type of the slabs read, spacing, origin,
 * direction and space, as hoct_volume_read sets them; data is NULL. Owned by the reader. */
HOCT_API const hoct_volume *hoct_slab_reader_info(const hoct_slab_reader *r);

/* Bytes of one slice (nx * ny samples); a slab [z0, z1) needs (z1 - z0) times this. */
HOCT_API size_t hoct_slab_reader_slice_bytes(const hoct_slab_reader *r);

/* Reads slices [z0, z1), 0 <= z0 < z1 <= nz, into dst, which holds `cap` bytes. On failure
 * what dst holds is unspecified. */
HOCT_API hoct_status hoct_slab_reader_read(hoct_slab_reader *r, int64_t z0, int64_t z1,
                                           void *dst, size_t cap, hoct_error *err);

/* Reads rows [y0, y1) of slices [z0, z1) (0 <= y0 < y1 <= ny): slice z's rows, nx (y1 - y0)
 * samples, go to dst + (z - z0) * stride bytes (stride >= their bytes). For compressed data,
 * reading in increasing (z, y) is the fast path, as for slabs. */
HOCT_API hoct_status hoct_slab_reader_read_rows(hoct_slab_reader *r, int64_t z0, int64_t z1,
                                                int64_t y0, int64_t y1, void *dst,
                                                size_t stride, hoct_error *err);
/* 1 when the samples are compressed in the file (gzip): random reads inflate again from the
 * start, so a reader that goes back and forth copies them to a plain file first. */
HOCT_API int hoct_slab_reader_compressed(const hoct_slab_reader *r);

/* Closes the file and frees the reader; NULL is ignored. */
HOCT_API void hoct_slab_reader_close(hoct_slab_reader *r);

#ifdef __cplusplus
}
#endif

#endif
