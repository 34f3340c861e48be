/* build.c: building a surface encoding, start to end: the options, the extraction the mode
 * asks for (full.c or adaptive.c, merging the leaf level on the way when the build merges),
 * the statistics (stats.c) and the merge of the levels above (merge.c). */
#include <string.h>

#include "surface/hsurface.h"

void hoct_surface_opts_init(hoct_surface_opts *o) {
  memset(o, 0, sizeof *o);
  o->mode = HOCT_SURFACE_FULL;
  o->merge = 1;
  o->threads = 1;
}

/* the options, or the defaults for NULL */
static hoct_surface_opts opts_or_defaults(const hoct_surface_opts *o) {
  hoct_surface_opts d;
  if (o) return *o;
  hoct_surface_opts_init(&d);
  return d;
}

void surf_finish(hoct_hsurface *s, double t0, int threads) {
  /* every descent emits every level in Morton order: no sorting */
  s->st.seconds_extract = surf_now() - t0;
  surf_count_stats(s, 0, threads);
  if (!s->leaf_merged) surf_count_stats(s, 1, threads); /* (the merge that follows counts it) */
}

hoct_status surf_merge_timed(hoct_hsurface *s, int threads, hoct_error *err) {
  if (s->merged) return HOCT_OK;
  double t0 = surf_now();
  hoct_status st = surf_merge(s, threads, err);
  if (st != HOCT_OK) return st;
  s->merged = 1;
  s->st.merged = 1;
  s->st.seconds_merge = surf_now() - t0;
  surf_count_stats(s, 1, threads);
  return HOCT_OK;
}

hoct_status hoct_hsurface_build(const hoct_tree *t, double iso, const hoct_surface_opts *opts,
                                hoct_hsurface **out, hoct_error *err) {
  if (out) *out = NULL;
  const hoct_surface_opts o = opts_or_defaults(opts);
  if (o.mode != HOCT_SURFACE_FULL && o.mode != HOCT_SURFACE_ADAPTIVE)
    return hoct_fail(err, HOCT_ERR_ARG, "surface encoding: unknown mode %d", (int)o.mode);
  hoct_hsurface *s;
  hoct_status st = surf_create(t, iso, o.mode, &s, err);
  if (st != HOCT_OK) return st;
  double t0 = surf_now();
  if (o.mode == HOCT_SURFACE_FULL) st = surf_full_extract(s, t, o.threads, o.merge, err);
  else st = surf_adaptive_extract(s, t, NULL, NULL, o.threads, o.merge, err);
  if (st == HOCT_OK) surf_finish(s, t0, o.threads);
  if (st == HOCT_OK && o.merge) st = surf_merge_timed(s, o.threads, err);
  if (st != HOCT_OK) {
    hoct_hsurface_free(s);
    return st;
  }
  *out = s;
  return HOCT_OK;
}

hoct_status hoct_hsurface_merge(hoct_hsurface *s, const hoct_surface_opts *opts, hoct_error *err) {
  if (!s) return hoct_fail(err, HOCT_ERR_ARG, "surface merge: no encoding");
  return surf_merge_timed(s, opts_or_defaults(opts).threads, err);
}
