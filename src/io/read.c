/* Reading volumes: the dispatch by file name (or to the raw reader when the caller describes
 * the file) to the one reader of each format. */
#include <sys/stat.h>
#include "io/io.h"

/* A folder is a DICOM series. */
static int is_folder(const char *path) {
  struct stat sb;
  return stat(path, &sb) == 0 && S_ISDIR(sb.st_mode);
}

io_format io_format_of(const char *path, const hoct_read_opts *opts) {
  if (opts->raw) return IO_FMT_RAW;
  if (io_ends_with(path, ".nrrd") || io_ends_with(path, ".nhdr")) return IO_FMT_NRRD;
  if (io_ends_with(path, ".nii") || io_ends_with(path, ".nii.gz")) return IO_FMT_NIFTI;
  if (io_ends_with(path, ".mha") || io_ends_with(path, ".mhd")) return IO_FMT_META;
  if (io_ends_with(path, ".vtk")) return IO_FMT_VTK;
  if (is_folder(path)) return IO_FMT_DICOM_DIR;
  if (io_ends_with(path, ".dcm") || io_ends_with(path, ".dicom") || io_dcm_preamble(path))
    return IO_FMT_DICOM_FILE;
  return IO_FMT_UNKNOWN;
}

hoct_status io_unknown_format(const char *path, hoct_error *err) {
  return hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                   "%s: unknown file type (expected .nrrd, .nhdr, .nii, .nii.gz, .mha, .mhd, "
                   ".vtk, or a DICOM folder or .dcm file; a raw file needs its dimensions and "
                   "type)", path);
}

hoct_status hoct_volume_read(const char *path, const hoct_read_opts *opts, hoct_volume **out,
                             hoct_error *err) {
  static const hoct_read_opts defaults;
  if (out) *out = NULL;
  if (!path || !out) return hoct_fail(err, HOCT_ERR_ARG, "hoct_volume_read: NULL argument");
  if (!opts) opts = &defaults;
  hoct_status st;
  hoct_volume *v = NULL;
  switch (io_format_of(path, opts)) {
  case IO_FMT_RAW: st = io_read_raw(path, opts, &v, err); break;
  case IO_FMT_NRRD: st = io_read_nrrd(path, opts, &v, err); break;
  case IO_FMT_NIFTI: st = io_read_nifti(path, opts, &v, err); break;
  case IO_FMT_META: st = io_read_meta(path, opts, &v, err); break;
  case IO_FMT_VTK: st = io_read_vtk(path, opts, &v, err); break;
  case IO_FMT_DICOM_DIR: st = io_read_dicom(path, 1, opts, &v, err); break;
  case IO_FMT_DICOM_FILE: st = io_read_dicom(path, 0, opts, &v, err); break;
  default: return io_unknown_format(path, err);
  }
  if (st != HOCT_OK) {
    hoct_volume_free(v);
    return st;
  }
  *out = v;
  return HOCT_OK;
}
