/* hoct/volume.h: a scalar volume in memory, its geometry, and reading and writing it.
 *
 * Samples sit at integer grid points (i, j, k), 0 <= i < dims[0] and so on, stored with i
 * fastest: the sample (i, j, k) is at index i + nx * (j + ny * k). A cell is the cube between
 * 8 neighbouring samples. Every dimension is at least 2.
 *
 * World coordinates:  world = origin + D * (index o spacing), with D the 3x3 direction matrix
 * (column a is the unit direction of index axis a) and o the element-wise product. The space
 * the world coordinates are in (LPS, RAS or unknown) is the one the file declared: hoct does
 * not flip axes behind the user's back, and says which space it is everywhere it writes.
 */
#ifndef HOCT_VOLUME_H
#define HOCT_VOLUME_H

#include "hoct/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum hoct_space {
  HOCT_SPACE_UNKNOWN = 0, /* no anatomical frame given (raw files, VTK, NRRD without space) */
  HOCT_SPACE_LPS = 1,     /* x to the patient's left, y posterior, z superior (DICOM, ITK) */
  HOCT_SPACE_RAS = 2      /* x to the right, y anterior, z superior (NIfTI, FreeSurfer) */
} hoct_space;

/* Largest number of samples hoct accepts in one volume (2^40): every size computed from
 * dimensions is checked against it before anything is allocated. */
#define HOCT_MAX_SAMPLES ((int64_t)1 << 40)

typedef struct hoct_volume {
  int64_t dims[3];        /* nx, ny, nz; each >= 2 */
  hoct_type type;         /* type of the samples in data */
  double spacing[3];      /* > 0, in the file's units (mm for medical scans) */
  double origin[3];       /* world position of sample (0, 0, 0) */
  double direction[3][3]; /* D[row][col]; column col = unit direction of index axis col */
  hoct_space space;
  void *data;             /* dims[0]*dims[1]*dims[2] samples of type; owned by the volume */
} hoct_volume;

/* Allocates a volume of the given size and type with zeroed samples, unit spacing, zero origin,
 * identity direction and unknown space. Fails on dims < 2 or too many samples. */
HOCT_API hoct_status hoct_volume_create(const int64_t dims[3], hoct_type type, hoct_volume **out,
                                        hoct_error *err);
/* Frees the volume and its samples; NULL is ignored. */
HOCT_API void hoct_volume_free(hoct_volume *vol);
/* Number of samples. */
HOCT_API int64_t hoct_volume_count(const hoct_volume *vol);
/* Sample (i, j, k) converted to double (no bounds check). */
HOCT_API double hoct_volume_get(const hoct_volume *vol, int64_t i, int64_t j, int64_t k);
/* Smallest and largest sample. */
HOCT_API void hoct_volume_range(const hoct_volume *vol, double *min, double *max);
/* World coordinates of a (possibly fractional) index position. */
HOCT_API void hoct_volume_world(const hoct_volume *vol, const double index[3], double world[3]);
/* Copies geometry (spacing, origin, direction, space) from src to dst. */
HOCT_API void hoct_volume_copy_geometry(hoct_volume *dst, const hoct_volume *src);
/* "LPS", "RAS" or "unknown". */
HOCT_API const char *hoct_space_name(hoct_space space);

/* ---- reading ------------------------------------------------------------------------- */

/* How to read a headerless raw file: all fields are required. */
typedef struct hoct_raw_desc {
  int64_t dims[3];
  hoct_type type;
  double spacing[3];   /* 0 means 1 */
  int big_endian;      /* 0 little, 1 big */
  int64_t offset;      /* bytes to skip at the start of the file */
} hoct_raw_desc;

/* Options for hoct_volume_read; NULL means the defaults (all zero). */
typedef struct hoct_read_opts {
  const hoct_raw_desc *raw; /* when set, the file is read as raw with this description */
  int nan_as_min;           /* float data: read NaN as the smallest finite value instead of
                               rejecting the file (Inf is always rejected) */
  const char *dicom_series; /* DICOM: the SeriesInstanceUID to read from a folder that holds
                               several series (NULL: the folder must hold one) */
} hoct_read_opts;

/* Reads a volume, choosing the reader from the file name:
 *   .nrrd, .nhdr        NRRD (Teem): raw and gzip encodings, both endians, detached data
 *   .nii, .nii.gz       NIfTI-1 (niftilib): sform, else qform, else pixdim; scl_slope and
 *                       scl_inter applied (the result is float32 unless the scaled values
 *                       are integers that fit the stored type)
 *   .mha, .mhd          MetaImage: raw and zlib-compressed (CompressedData) data
 *   .vtk                VTK legacy STRUCTURED_POINTS, binary or ASCII, one scalar component
 *   a folder, .dcm      a DICOM series (GDCM): the folder's slices of one series (a .dcm file:
 *                       the series of that file, in its folder), sorted by position along
 *                       the slice normal, rescale slope and intercept applied (integer
 *                       results keep an integer type that holds them, else float32), LPS;
 *                       MONOCHROME1 without a rescale inverted to MONOCHROME2;
 *                       gantry tilt, missing slices and uneven spacing are refused
 *   anything else       raw, only with opts->raw
 * Types: uint8, int8, uint16, int16, int32, float32. Float data with NaN or Inf is rejected
 * with the count and the first position. On failure *out is NULL. */
HOCT_API hoct_status hoct_volume_read(const char *path, const hoct_read_opts *opts,
                                      hoct_volume **out, hoct_error *err);

/* Writes a NRRD file (.nrrd attached, gzip encoded when gzip is non-zero; or a .nhdr with a
 * detached .raw beside it), with sizes, type, spacing, origin, direction and space. Writes
 * are atomic: the target either ends complete or keeps what it held before. path "-" writes
 * an attached NRRD to standard output. */
HOCT_API hoct_status hoct_volume_write_nrrd(const hoct_volume *vol, const char *path, int gzip,
                                            hoct_error *err);
/* Writes a NIfTI-1 file, gzip-compressed when path ends in .gz (.nii.gz), atomically. The
 * geometry goes into the sform and qform in RAS (an LPS volume's first two world rows are
 * negated: the same points; a sheared grid, whose direction columns are not orthogonal, gets
 * the sform only, since a qform cannot hold it); a volume of unknown space with the identity direction and zero
 * origin gets pixdim only (it reads back as unknown space), one of unknown space with another
 * geometry is written as RAS. Header fields are float32 (about 7 significant digits); at most
 * 32767 samples per axis. */
HOCT_API hoct_status hoct_volume_write_nifti(const hoct_volume *vol, const char *path,
                                             hoct_error *err);

/* ---- generated volumes (phantoms), for tests and the demo ----------------------------- */

/* The 3D Shepp-Logan head phantom (Kak and Slaney's ellipsoids, with the contrasts scaled to
 * CT-like numbers: 0 air, about 1000 soft tissue, 2000 bone), sampled on an n[0] x n[1] x n[2]
 * grid spanning [-1, 1]^3, as uint16 or int16 (int16: HU-like, air at -1000) or float32. */
HOCT_API hoct_status hoct_phantom_shepp_logan(const int64_t dims[3], hoct_type type,
                                              hoct_volume **out, hoct_error *err);
/* The Marschner-Lobb test signal (f_M = 6, alpha = 0.25) on [-1, 1]^3, scaled to [0, 255]
 * for integer types, [0, 1] for float32. */
HOCT_API hoct_status hoct_phantom_marschner_lobb(const int64_t dims[3], hoct_type type,
                                                 hoct_volume **out, hoct_error *err);
/* Signed-distance-like fields with analytic isosurfaces, in index units, value
 * 1000 - 10 * distance (so iso = 1000 is the surface; inside is >= iso):
 * a sphere of radius r around the volume's centre, and a torus of radii R (ring) and r (tube)
 * around the centre, in the x-y plane. */
HOCT_API hoct_status hoct_phantom_sphere(const int64_t dims[3], hoct_type type, double r,
                                         hoct_volume **out, hoct_error *err);
HOCT_API hoct_status hoct_phantom_torus(const int64_t dims[3], hoct_type type, double R, double r,
                                        hoct_volume **out, hoct_error *err);
/* Seeded random field: white noise in [lo, hi] blurred `smooth` times by a 3-tap box filter
 * (smooth = 0 gives pure noise), rounded for integer types. Same seed, same volume, on every
 * machine. */
HOCT_API hoct_status hoct_phantom_random(const int64_t dims[3], hoct_type type, uint64_t seed,
                                         double lo, double hi, int smooth, hoct_volume **out,
                                         hoct_error *err);

#ifdef __cplusplus
}
#endif
#endif
