/* Internal interface of the volume readers and the NRRD writer (src/io).
 *
 * Every reader follows the same steps: parse and bound the header, check every size against
 * HOCT_MAX_SAMPLES and the size of the file before allocating (the header half,
 * io_FORMAT_layout, which the slab reader shares), read the samples into a hoct_volume,
 * then hand it to io_finish, which sets the geometry from the axis vectors and checks float
 * data for NaN and Inf. Every message starts with the path as given.
 *
 * The shared helpers below are in io/common.c, each reader in its own file (io/raw.c,
 * io/nrrd.c, ...), the dispatch by file name in io/read.c, the slab reader (hoct/slab.h)
 * in io/slab.c. DICOM has no header half: it is read whole only. */
#ifndef HOCT_IO_H
#define HOCT_IO_H

#include <stdio.h>
#include <zlib.h>
#include "hoct/volume.h"
#include "util/util.h"

/* Largest header (text or binary) any reader accepts, in bytes. */
#define IO_MAX_HEADER ((int64_t)1 << 20)
/* deflate expands at most about 1032:1, so a compressed stream of c bytes cannot hold more
 * than this many bytes: used to refuse absurd sizes before allocating. */
#define IO_MAX_INFLATE(c) ((c) * 1040 + 4096)

/* What every reader collects before io_finish. axes[a] is the world vector of one index
 * step along axis a (direction times spacing); origin is the world position of (0, 0, 0). */
typedef struct io_geom {
  double axes[3][3];
  double origin[3];
  hoct_space space;
} io_geom;

/* The largest spacing accepted: world coordinates of up to 2^40 samples stay within float32,
 * as meshes store them. */
#define IO_MAX_SPACING 1e20

/* Identity axes with the given spacings, zero origin, unknown space. */
void io_geom_default(io_geom *g, const double spacing[3]);

/* Checks dims (>= 2, product <= HOCT_MAX_SAMPLES) and returns the data size in bytes. */
hoct_status io_check_dims(const char *path, const int64_t dims[3], hoct_type type,
                               int64_t *bytes, hoct_error *err);

/* Sets spacing (column norms), direction (normalised columns), origin and space of vol from
 * g, rejecting zero, non-finite or degenerate axes; then checks float samples for NaN/Inf
 * (NaN replaced by the smallest finite value when opts->nan_as_min). */
hoct_status io_finish(hoct_volume *vol, const char *path, const io_geom *g,
                           const hoct_read_opts *opts, hoct_error *err);

/* io_finish in its two halves, for the slab reader (io/slab.c), which sets the geometry
 * when it opens a file and scans float samples as they stream past. */
hoct_status io_geom_apply(hoct_volume *vol, const char *path, const io_geom *g,
                          hoct_error *err);
/* What io_finish learns of float samples: NaN and Inf counts, the first refused sample (an
 * index into the whole volume, -1 when none) and the smallest finite value. */
typedef struct io_fscan {
  int64_t nnan, ninf, first;
  int first_nan; /* the first refused sample is NaN (else Inf) */
  float lo;
} io_fscan;
void io_fscan_init(io_fscan *s);
/* Adds samples p[0, n), which are samples base.. of the volume. */
void io_fscan_add(io_fscan *s, const float *p, int64_t n, int64_t base, int nan_as_min);
/* The error io_finish gives for what s saw (HOCT_OK when the samples are accepted; NaN,
 * when nan_as_min and s->nnan, must then be replaced by s->lo). */
hoct_status io_fscan_check(const io_fscan *s, const char *path, const int64_t dims[3],
                           int nan_as_min, hoct_error *err);
void io_nan_fill(float *p, int64_t n, float lo);

/* Where and how a file's samples lie, as a reader's header half finds them: what reading
 * them needs, whole (io_read_FORMAT) or by slabs (io/slab.c). Every size is already checked
 * against the file; the geometry is not yet (io_geom_apply does that). */
typedef struct io_layout {
  int64_t dims[3];
  hoct_type type;      /* the stored type */
  int64_t bytes;       /* of the samples, stored */
  char *datapath;      /* the file that holds them (malloc'd: the path itself when attached) */
  int64_t offset;      /* where in datapath the samples, or their compressed stream, start */
  int zlib;            /* 1: from offset on, a zlib or gzip stream (as io_read_block reads) */
  int64_t skip;        /* bytes of the inflated stream before the samples (NIfTI .gz) */
  int64_t need;        /* the inflated stream's length: skip + bytes */
  int big;             /* the samples are big-endian */
  double slope, inter; /* NIfTI scl_slope and scl_inter, to be applied (slope 0: none) */
  int ascii, color;    /* VTK: samples written as text (colour scalars: numbers in [0, 1]) */
  io_geom g;
} io_layout;
void io_layout_free(io_layout *l);
/* The samples a binary layout describes (a raw, NRRD or MetaImage file), read whole, put in
 * host byte order and finished (io_finish); frees *l either way. */
hoct_status io_read_layout(const char *path, io_layout *l, const hoct_read_opts *opts,
                           hoct_volume **out, hoct_error *err);

/* The header halves: parse and bound the header, fill *l (free it with io_layout_free). */
hoct_status io_raw_layout(const char *path, const hoct_raw_desc *d, io_layout *l,
                          hoct_error *err);
hoct_status io_nrrd_layout(const char *path, io_layout *l, hoct_error *err);
hoct_status io_nifti_layout(const char *path, io_layout *l, hoct_error *err);
hoct_status io_meta_layout(const char *path, io_layout *l, hoct_error *err);
hoct_status io_vtk_layout(const char *path, io_layout *l, hoct_error *err);

/* NIfTI scaling (io/nifti.c): 1 when every scaled value of the n samples of type t is an
 * integer that t holds; and the scaling itself, from type `from` into type `to` (the same,
 * or float32), as dst[i] = (to)(src[i] * slope + inter). dst may be src (it is filled from
 * the end, so a wider `to` may overlap from the start). */
int io_scale_fits(hoct_type t, const void *src, int64_t n, double slope, double inter);
void io_scale(hoct_type from, const void *src, hoct_type to, void *dst, int64_t n,
              double slope, double inter);

/* Size of a regular file (fails on a missing file, a folder, a FIFO, ...). */
hoct_status io_file_size(const char *path, const char *what, int64_t *size,
                              hoct_error *err);

/* Reads bytes [offset, offset + n) of the file `datapath` into dst; a short file is a format
 * error ("truncated"). When zlib is non-zero the bytes from offset on are a zlib or gzip
 * stream that must inflate to at least n bytes. `path` names the file for messages. */
hoct_status io_read_block(const char *path, const char *datapath, int64_t offset,
                               int zlib, void *dst, int64_t n, hoct_error *err);

/* A zlib or gzip stream read forward in pieces (the whole-file reads and the slab reader
 * share it): started on fp at the stream's first byte, it reads n bytes at a time; `need` is
 * the stream's whole length, for messages. Several gzip members are read as one stream. */
typedef struct io_zin {
  const char *path;
  FILE *fp;
  z_stream zs;
  int live;            /* zs is initialised */
  int64_t out;         /* bytes inflated so far */
  unsigned char in[1 << 16];
} io_zin;
hoct_status io_zin_start(io_zin *z, const char *path, FILE *fp, hoct_error *err);
hoct_status io_zin_read(io_zin *z, void *dst, int64_t n, int64_t need, hoct_error *err);
/* All `need` bytes are out: the stream must end here, with its checksum. */
hoct_status io_zin_finish(io_zin *z, int64_t need, hoct_error *err);
void io_zin_end(io_zin *z);

/* In-place byte swap of n elements of size 2 or 4. */
void io_swap(void *data, int64_t n, size_t size);
/* 1 when this machine is big-endian. */
int io_host_big(void);

/* Case-insensitive "path ends with ext". */
int io_ends_with(const char *path, const char *ext);
/* Joins the folder of `header` with `rel` (unless rel is absolute); malloc'd, NULL on OOM. */
char *io_sibling(const char *header, const char *rel);

/* NRRD headers pass through Teem, whose error messages are formatted into a fixed buffer of
 * 1025 bytes (AIR_STRLEN_HUGE) and quote the line or the path: a header line Teem may quote
 * (any but comments and key/value pairs) breaks it from 955 bytes, a path from about 1000.
 * hoct refuses longer ones first, with margin. */
#define IO_NRRD_MAX_LINE 512
#define IO_NRRD_MAX_PATH 768

/* Checks the NRRD header in b[0, n) (the start of the file) before Teem reads it: the path
 * and every line Teem may quote within the limits above, no NUL byte (io/nrrd_prescan.c). */
hoct_status io_nrrd_check_header(const char *path, const char *b, size_t n, hoct_error *err);

/* The format a path names (io/read.c): by opts->raw, else the file name, else a folder
 * (DICOM), else DICOM's preamble. */
typedef enum io_format {
  IO_FMT_UNKNOWN, IO_FMT_RAW, IO_FMT_NRRD, IO_FMT_NIFTI, IO_FMT_META, IO_FMT_VTK,
  IO_FMT_DICOM_DIR, IO_FMT_DICOM_FILE
} io_format;
io_format io_format_of(const char *path, const hoct_read_opts *opts);
/* The error for IO_FMT_UNKNOWN. */
hoct_status io_unknown_format(const char *path, hoct_error *err);

/* The readers, one file each (opts is never NULL here). */
hoct_status io_read_nrrd(const char *path, const hoct_read_opts *opts, hoct_volume **out,
                              hoct_error *err);
hoct_status io_read_nifti(const char *path, const hoct_read_opts *opts,
                               hoct_volume **out, hoct_error *err);
hoct_status io_read_meta(const char *path, const hoct_read_opts *opts, hoct_volume **out,
                              hoct_error *err);
hoct_status io_read_vtk(const char *path, const hoct_read_opts *opts, hoct_volume **out,
                             hoct_error *err);
hoct_status io_read_raw(const char *path, const hoct_read_opts *opts, hoct_volume **out,
                             hoct_error *err);

/* ---- DICOM (io/dicom.c; GDCM's side in io/dicom.cc, built only with GDCM) ---- */

/* What the reader needs of one DICOM file's header. Counts: how many numbers the element
 * held (0 absent, -1 not numbers or too many); US fields are -1 when absent. */
typedef struct io_dcm_info {
  char series[68];      /* SeriesInstanceUID (0020,000E) */
  char modality[20];    /* (0008,0060) */
  char description[68]; /* SeriesDescription (0008,103E) */
  char syntax[68];      /* transfer syntax UID */
  char sop_class[68];   /* MediaStorageSOPClassUID (0002,0002) */
  char photometric[20]; /* PhotometricInterpretation (0028,0004); "" when absent */
  int syntax_known;     /* GDCM knows the transfer syntax */
  double series_number; /* -1 when absent */
  double frames;        /* NumberOfFrames (1 when absent, -1 when not a number) */
  int rows, cols, samples, bits_alloc, bits_stored, high_bit, pixel_rep;
  int npos, norient, nspacing, nslope, ninter;
  double pos[3];        /* ImagePositionPatient (0020,0032) */
  double orient[6];     /* ImageOrientationPatient (0020,0037): row, then column direction */
  double spacing[2];    /* PixelSpacing (0028,0030): between rows, between columns */
  double slope, inter;  /* RescaleSlope (0028,1053), RescaleIntercept (0028,1052) */
  int has_pixels;       /* PixelData (7FE0,0010) present */
  int64_t pixel_len;    /* its declared length (-1: undefined, encapsulated) */
  int64_t pixel_end;    /* the file offset where its value ends (-1 when unknown) */
} io_dcm_info;

/* Reads the header of the file at `path` (everything before the pixel data); messages start
 * "dir: file: ". */
hoct_status io_dcm_header(const char *path, const char *dir, const char *file,
                          io_dcm_info *info, hoct_error *err);
/* Decodes the pixels of `file` (any transfer syntax this GDCM decodes) into dst, which holds
 * exactly `bytes` (rows x columns x bytes per sample), in the machine's byte order. */
hoct_status io_dcm_pixels(const char *path, const char *dir, const char *file, void *dst,
                          size_t bytes, hoct_error *err);

/* 1 when the file starts with DICOM's Part 10 preamble ("DICM" at byte 128). */
int io_dcm_preamble(const char *path);
/* A DICOM series: `path` is a folder, or one file of the series (is_dir 0). */
hoct_status io_read_dicom(const char *path, int is_dir, const hoct_read_opts *opts,
                          hoct_volume **out, hoct_error *err);

#endif
