/* stub: replaced by the volume encoding */
#include <string.h>
#include "hoct/tree.h"
hoct_build_opts hoct_build_defaults(double u) { hoct_build_opts o; memset(&o, 0, sizeof o); o.u = u; o.q = -1; return o; }
hoct_status hoct_tree_build(const hoct_volume *vol, const hoct_build_opts *opts, hoct_tree **out, hoct_error *err) { (void)vol; (void)opts; *out = NULL; return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "encoder not built yet"); }
void hoct_tree_free(hoct_tree *t) { (void)t; }
hoct_status hoct_tree_decode(const hoct_tree *t, hoct_volume **out, hoct_error *err) { (void)t; *out = NULL; return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "decoder not built yet"); }
hoct_status hoct_tree_save(const hoct_tree *t, const char *path, hoct_error *err) { (void)t; return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: not built yet", path); }
hoct_status hoct_tree_load(const char *path, hoct_tree **out, hoct_error *err) { *out = NULL; return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: not built yet", path); }
void hoct_tree_get_info(const hoct_tree *t, hoct_tree_info *info) { (void)t; memset(info, 0, sizeof *info); }
void hoct_tree_level_dims(const hoct_tree *t, int level, int64_t n[3]) { (void)t; (void)level; n[0] = n[1] = n[2] = 0; }
double hoct_tree_node_min(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k) { (void)t; (void)level; (void)i; (void)j; (void)k; return 0; }
double hoct_tree_node_max(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k) { (void)t; (void)level; (void)i; (void)j; (void)k; return 0; }
double hoct_tree_node_error(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k, int p) { (void)t; (void)level; (void)i; (void)j; (void)k; (void)p; return -1; }
int hoct_tree_node_terminal(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k) { (void)t; (void)level; (void)i; (void)j; (void)k; return 0; }
