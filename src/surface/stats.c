/* stats.c: the statistics of an encoding (the paper's Tables 1 and 2: nodes and rebuilt
 * patches per configuration before and after merging, per level) and their table layout. */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "surface/hsurface.h"
#include "util/alloc.h"
#include "util/par.h"

/* The statistics walk every record (tens of MiB): chunks of a level on the threads, summed
 * in order after. */
#define STATS_CHUNK 16384
typedef struct schunk {
  int l;
  size_t a, b;
  int64_t nodes[HOCT_CONFIG_COUNT], n, polys;
} schunk;
typedef struct sjob {
  const hoct_hsurface *s;
  int after;
  schunk *c;
} sjob;

static void stats_task(void *ctx, size_t t, int worker) {
  (void)worker;
  const sjob *J = ctx;
  const hoct_hsurface *s = J->s;
  schunk *c = &J->c[t];
  int64_t whole[3]; /* nodes of the level with a coordinate below this are cubes */
  for (int a = 0; a < 3; a++) whole[a] = (s->dims[a] - 1) >> (s->L - c->l);
  for (size_t i = c->a; i < c->b; i++) {
    const surf_rec *r = &s->lv[c->l].r[i];
    if ((r->flags & SURF_BLOCKED) || (!J->after && (r->flags & SURF_FUSED))) continue;
    c->nodes[r->node.config]++;
    c->n++;
    int64_t lo[3], hi[3];
    if ((r->c[0] < whole[0] && r->c[1] < whole[1] && r->c[2] < whole[2]) ||
        surf_box(s, c->l, r->c, lo, hi)) {
      c->polys += surf_nplanes(r->node.config);
    } else {
      hoct_xpolygon p[HOCT_SURFACE_MAX_PLANES];
      int n = 0;
      if (surf_node_polys(s, c->l, r->c, &r->node, p, &n, NULL) == HOCT_OK) c->polys += n;
    }
  }
}

void surf_count_stats(hoct_hsurface *s, int after, int threads) {
  int64_t *nodes = after ? s->st.nodes_after : s->st.nodes_before;
  int64_t total = 0, polys = 0;
  size_t nc = 0;
  for (int l = 0; l <= s->L; l++) nc += (s->lv[l].n + STATS_CHUNK - 1) / STATS_CHUNK;
  schunk whole[SURF_MAX_LEVELS], *c = util_calloc(nc ? nc : 1, sizeof *c);
  if (c) {
    nc = 0;
    for (int l = 0; l <= s->L; l++)
      for (size_t a = 0; a < s->lv[l].n; a += STATS_CHUNK, nc++) {
        c[nc].l = l, c[nc].a = a;
        c[nc].b = a + STATS_CHUNK < s->lv[l].n ? a + STATS_CHUNK : s->lv[l].n;
      }
  } else { /* out of memory: a chunk per level */
    c = whole, nc = 0;
    memset(whole, 0, sizeof whole);
    for (int l = 0; l <= s->L; l++, nc++) c[nc].l = l, c[nc].b = s->lv[l].n;
  }
  sjob J = {s, after, c};
  util_par_run(threads > 1 ? threads : 1, nc, stats_task, &J);
  for (int q = 0; q < HOCT_CONFIG_COUNT; q++) nodes[q] = 0;
  size_t k = 0;
  for (int l = 0; l <= s->L; l++) {
    int64_t nl = 0;
    if (!after && l == s->L) /* the cells merged away during extraction */
      for (int q = 0; q < HOCT_CONFIG_COUNT; q++) {
        nodes[q] += s->fused[q];
        nl += s->fused[q];
        polys += s->fused[q] * surf_nplanes(q);
      }
    for (; k < nc && c[k].l == l; k++) { /* chunks are in level order */
      for (int q = 0; q < HOCT_CONFIG_COUNT; q++) nodes[q] += c[k].nodes[q];
      nl += c[k].n;
      polys += c[k].polys;
    }
    if (after && l < 64) s->st.nodes_per_level[l] = nl;
    if (!after && l < 64) s->st.cells_per_level[l] = nl;
    total += nl;
  }
  if (c != whole) free(c);
  if (after) {
    s->st.total_after = total;
    s->st.polygons_after = polys;
    s->st.rate_nodes = s->st.total_before ? 1.0 - (double)total / (double)s->st.total_before : 0;
    s->st.rate_polygons =
        s->st.polygons_before ? 1.0 - (double)polys / (double)s->st.polygons_before : 0;
  } else {
    s->st.total_before = total;
    s->st.polygons_before = polys;
  }
}

/* ---- the paper's table layout ---------------------------------------------------------- */

typedef struct sbuf {
  char *p;
  size_t n, len;
} sbuf;

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static void sb_printf(sbuf *b, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  size_t room = b->len < b->n ? b->n - b->len : 0;
  int k = vsnprintf(room ? b->p + b->len : NULL, room, fmt, ap);
  va_end(ap);
  if (k > 0) b->len += (size_t)k;
}

size_t hoct_surface_stats_table(const hoct_surface_stats *full, const hoct_surface_stats *adaptive,
                                char *buf, size_t n) {
  sbuf b = {buf, n, 0};
  if (buf && n) buf[0] = 0;
  const hoct_surface_stats *col[2] = {full, adaptive};
  static const char *const name[2] = {"original volume (Table 1)", "compressed volume (Table 2)"};
  sb_printf(&b, "| configuration |");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, " %s, before | after merging |", name[c]);
  sb_printf(&b, "\n|---|");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, "---:|---:|");
  sb_printf(&b, "\n");
  for (int k = HOCT_CONFIG_F; k < HOCT_CONFIG_COUNT; k++) {
    sb_printf(&b, "| %s |", hoct_config_name(k));
    for (int c = 0; c < 2; c++)
      if (col[c]) sb_printf(&b, " %lld | %lld |", (long long)col[c]->nodes_before[k], (long long)col[c]->nodes_after[k]);
    sb_printf(&b, "\n");
  }
  sb_printf(&b, "| terminal surface nodes |");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, " %lld | %lld |", (long long)col[c]->total_before, (long long)col[c]->total_after);
  sb_printf(&b, "\n| polygons (rebuilt patches) |");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, " %lld | %lld |", (long long)col[c]->polygons_before, (long long)col[c]->polygons_after);
  sb_printf(&b, "\n| simplification rate, node count |");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, " | %.1f %% |", 100 * col[c]->rate_nodes);
  sb_printf(&b, "\n| simplification rate, weighted by polygons |");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, " | %.1f %% |", 100 * col[c]->rate_polygons);
  sb_printf(&b, "\n| explicit crack patches (faces) |");
  for (int c = 0; c < 2; c++)
    if (col[c]) sb_printf(&b, " %lld (%lld) | |", (long long)col[c]->explicit_polygons, (long long)col[c]->stitched_faces);
  sb_printf(&b, "\n");
  return b.len;
}
