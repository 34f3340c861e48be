/* stub: replaced by the phantoms */
#include "hoct/volume.h"
#define STUB return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "phantoms not built yet")
hoct_status hoct_phantom_shepp_logan(hoct_volume **out, const int64_t dims[3], hoct_type type, hoct_error *err) { (void)dims; (void)type; *out = NULL; STUB; }
hoct_status hoct_phantom_marschner_lobb(hoct_volume **out, const int64_t dims[3], hoct_type type, hoct_error *err) { (void)dims; (void)type; *out = NULL; STUB; }
hoct_status hoct_phantom_sphere(hoct_volume **out, const int64_t dims[3], hoct_type type, double r, hoct_error *err) { (void)dims; (void)type; (void)r; *out = NULL; STUB; }
hoct_status hoct_phantom_torus(hoct_volume **out, const int64_t dims[3], hoct_type type, double R, double r, hoct_error *err) { (void)dims; (void)type; (void)R; (void)r; *out = NULL; STUB; }
hoct_status hoct_phantom_random(hoct_volume **out, const int64_t dims[3], hoct_type type, uint64_t seed, double lo, double hi, int smooth, hoct_error *err) { (void)dims; (void)type; (void)seed; (void)lo; (void)hi; (void)smooth; *out = NULL; STUB; }
