/* Reading volumes: the dispatch by file name (or to the raw reader when the caller describes
 * the file) to the one reader of each format. */
#include <sys/stat.h>
#include "io/io.h"

/* A folder is a DICOM series. */
static int is_folder(const char *path) {
  struct stat sb;
  return stat(path, &sb) == 0 && S_ISDIR(sb.st_mode);
}

hoct_status hoct_volume_read(const char *path, const hoct_read_opts *opts, hoct_volume **out,
                             hoct_error *err) {
  static const hoct_read_opts defaults;
  if (out) *out = NULL;
  if (!path || !out) return hoct_fail(err, HOCT_ERR_ARG, "hoct_volume_read: NULL argument");
  if (!opts) opts = &defaults;
  hoct_status st;
  hoct_volume *v = NULL;
  if (opts->raw)
    st = io_read_raw(path, opts, &v, err);
  else if (io_ends_with(path, ".nrrd") || io_ends_with(path, ".nhdr"))
    st = io_read_nrrd(path, opts, &v, err);
  else if (io_ends_with(path, ".nii") || io_ends_with(path, ".nii.gz"))
    st = io_read_nifti(path, opts, &v, err);
  else if (io_ends_with(path, ".mha") || io_ends_with(path, ".mhd"))
    st = io_read_meta(path, opts, &v, err);
  else if (io_ends_with(path, ".vtk"))
    st = io_read_vtk(path, opts, &v, err);
  else if (is_folder(path))
    st = io_read_dicom(path, 1, opts, &v, err);
  else if (io_ends_with(path, ".dcm") || io_ends_with(path, ".dicom") || io_dcm_preamble(path))
    st = io_read_dicom(path, 0, opts, &v, err);
  else
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                     "%s: unknown file type (expected .nrrd, .nhdr, .nii, .nii.gz, .mha, .mhd, "
                     ".vtk, or a DICOM folder or .dcm file; a raw file needs its dimensions and "
                     "type)", path);
  if (st != HOCT_OK) {
    hoct_volume_free(v);
    return st;
  }
  *out = v;
  return HOCT_OK;
}
