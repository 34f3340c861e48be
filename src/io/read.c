/* stub: replaced by the readers */
#include "hoct/volume.h"
hoct_status hoct_volume_read(const char *path, const hoct_read_opts *opts, hoct_volume **out,
                             hoct_error *err) {
  (void)opts; *out = NULL;
  return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: readers not built yet", path);
}
hoct_status hoct_volume_write_nrrd(const hoct_volume *vol, const char *path, int gzip,
                                   hoct_error *err) {
  (void)vol; (void)gzip;
  return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: writer not built yet", path);
}
