/* discmc_gen.c: writes the 256-case DiscMC table (a C source file) by rule. Run at build time.
 *
 * Based on: Montani, Scateni, Scopigno, "Discretized Marching Cubes" (1994) for the midpoint
 * vertices; research.md 1-2 for the rule. Steps (labels reappear below):
 *   1. marching squares on each of the 6 faces, "sep_in": a run of consecutive inside corners
 *      is cut off by one segment, so on an ambiguous face the two inside corners are
 *      separated; each segment is oriented so that the inside is on its left seen from outside;
 *   2. segments chained at the shared edge midpoints into closed loops (one loop per piece);
 *   3. each loop triangulated by exhaustive search over all its triangulations, rejecting a
 *      degenerate triangle, a triangle with its three vertices on one cell face and a normal
 *      outside the 13 families (the 7-vertex loop of T has no triangulation without a diagonal
 *      in a cell face: docs/surface.md, "T touches a face"); minimising (distinct planes,
 *      regions), ties broken by the smallest sorted plane list, then the first triangulation
 *      found;
 *   4. regions (connected coplanar facets) and creases (edges shared by two regions), with the
 *      intersection/union bit of each crease;
 *   5. the terminal configuration, its plane order and crease order (hoct/surface.h).
 * Usage: discmc_gen OUT.c    (exit 1 on a failed rule check, so the build stops). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hoct/surface.h"

static void edge_point(int e, int p[3]) {
  int a = e / 4, lo = (a + 1) % 3, hi = (a + 2) % 3;
  if (lo > hi) {
    int t = lo;
    lo = hi;
    hi = t;
  }
  p[a] = 1;
  p[lo] = 2 * (e & 1);
  p[hi] = 2 * ((e >> 1) & 1);
}

static int edge_of(int c1, int c2) {
  int diff = c1 ^ c2, a = diff == 1 ? 0 : diff == 2 ? 1 : 2;
  int lo = (a + 1) % 3, hi = (a + 2) % 3;
  if (lo > hi) {
    int t = lo;
    lo = hi;
    hi = t;
  }
  return 4 * a + ((c1 >> lo) & 1) + 2 * ((c1 >> hi) & 1);
}

static void corner_point(int c, int p[3]) {
  for (int a = 0; a < 3; a++) p[a] = 2 * ((c >> a) & 1);
}

/* ---- triangulations of an n-gon (n <= 12), all of them, as index triples ------------- */
typedef struct tri_list {
  int n, count;
  unsigned char (*t)[10][3];
} tri_list;
static tri_list tris[13];

/* all triangulations of the sub-polygon i..j (chord i-j) appended into buf */
typedef struct tbuf {
  int count, cap, ntri;
  unsigned char (*t)[10][3];
} tbuf;

static void tri_rec(int i, int j, tbuf *out) {
  out->count = 0;
  out->ntri = j - i - 1;
  if (j - i < 2) {
    out->cap = 1;
    out->t = calloc(1, sizeof *out->t);
    out->count = 1;
    return;
  }
  out->cap = 0;
  out->t = NULL;
  for (int k = i + 1; k < j; k++) {
    tbuf l, r;
    tri_rec(i, k, &l);
    tri_rec(k, j, &r);
    for (int x = 0; x < l.count; x++) {
      for (int y = 0; y < r.count; y++) {
        if (out->count == out->cap) {
          out->cap = out->cap ? 2 * out->cap : 16;
          out->t = realloc(out->t, (size_t)out->cap * sizeof *out->t);
          if (!out->t) exit(2);
        }
        unsigned char(*dst)[3] = out->t[out->count++];
        int m = 0;
        dst[m][0] = (unsigned char)i, dst[m][1] = (unsigned char)k, dst[m][2] = (unsigned char)j;
        m++;
        for (int q = 0; q < l.ntri; q++, m++) memcpy(dst[m], l.t[x][q], 3);
        for (int q = 0; q < r.ntri; q++, m++) memcpy(dst[m], r.t[y][q], 3);
      }
    }
    free(l.t);
    free(r.t);
  }
}

/* ---- one triangle: validity and plane ------------------------------------------------ */
static int tri_plane(const int a[3], const int b[3], const int c[3], hoct_plane *pl) {
  int64_t n[3], u1[3], u2[3];
  for (int k = 0; k < 3; k++) u1[k] = b[k] - a[k], u2[k] = c[k] - a[k];
  n[0] = u1[1] * u2[2] - u1[2] * u2[1];
  n[1] = u1[2] * u2[0] - u1[0] * u2[2];
  n[2] = u1[0] * u2[1] - u1[1] * u2[0];
  for (int k = 0; k < 3; k++) /* all three on one cell face */
    if (a[k] == b[k] && b[k] == c[k] && (a[k] == 0 || a[k] == 2)) return 0;
  int sign;
  int dir = hoct_dir_of(n, &sign); /* -1 for degenerate or outside the 13 families */
  if (dir < 0) return 0;
  int u[3];
  hoct_dir_vector(dir, u);
  pl->dir = (uint8_t)dir;
  pl->sign = (int8_t)sign;
  pl->d = u[0] * a[0] + u[1] * a[1] + u[2] * a[2];
  return 1;
}

/* ---- union-find ---------------------------------------------------------------------- */
static int uf_find(int *p, int x) {
  while (p[x] != x) x = p[x] = p[p[x]];
  return x;
}

static int shares_edge(const int *t1, const int *t2) {
  int common = 0;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) common += t1[i] == t2[j];
  return common == 2;
}

/* regions of a triangle set: returns count, fills reg[t] */
static int regions_of(int nt, int tv[][3], const hoct_plane *pl, int *reg) {
  int p[16];
  for (int i = 0; i < nt; i++) p[i] = i;
  for (int i = 0; i < nt; i++)
    for (int j = i + 1; j < nt; j++)
      if (hoct_plane_cmp(&pl[i], &pl[j]) == 0 && shares_edge(tv[i], tv[j]))
        p[uf_find(p, i)] = uf_find(p, j);
  int nr = 0, id[16];
  for (int i = 0; i < nt; i++) id[i] = -1;
  for (int i = 0; i < nt; i++) {
    int r = uf_find(p, i);
    if (id[r] < 0) id[r] = nr++;
    reg[i] = id[r];
  }
  return nr;
}

static int plane_qcmp(const void *a, const void *b) { return hoct_plane_cmp(a, b); }

/* sorted distinct planes of a triangle set; returns count */
static int distinct_planes(int nt, const hoct_plane *pl, hoct_plane *out) {
  hoct_plane tmp[16];
  memcpy(tmp, pl, (size_t)nt * sizeof *pl);
  qsort(tmp, (size_t)nt, sizeof *tmp, plane_qcmp);
  int m = 0;
  for (int i = 0; i < nt; i++)
    if (m == 0 || hoct_plane_cmp(&out[m - 1], &tmp[i]) != 0) out[m++] = tmp[i];
  return m;
}

/* ---- per case ------------------------------------------------------------------------ */
typedef struct gen_case {
  int nloops, loop_len[4], loops[4][12];
  int nt, tv[16][3], tloop[16]; /* triangles as edge ids */
  hoct_plane tpl[16];
  int nreg, treg[16];
  hoct_plane rplane[8];
  int rloop[8];
  int ncr, cr_a[8], cr_b[8], cr_e0[8], cr_e1[8], cr_union[8];
  int config;
  hoct_surface_node node;
  int n_ties; /* loops whose optimum was not unique in plane set */
} gen_case;

static int fail_count = 0;
#define GEN_FAIL(...)                                                                    \
  do {                                                                                   \
    fprintf(stderr, "discmc_gen: " __VA_ARGS__);                                         \
    fputc('\n', stderr);                                                                 \
    fail_count++;                                                                        \
  } while (0)

static void build_loops(int cs, gen_case *g) {
  int next[12];
  for (int e = 0; e < 12; e++) next[e] = -1;
  for (int f = 0; f < 6; f++) { /* step 1 */
    int a = f / 2, side = f % 2, b = (a + 1) % 3, c = (a + 2) % 3;
    int q[4];
    static const int cyc[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int i = 0; i < 4; i++) q[i] = (side << a) | (cyc[i][0] << b) | (cyc[i][1] << c);
    int in[4];
    for (int i = 0; i < 4; i++) in[i] = (cs >> q[i]) & 1;
    for (int i = 0; i < 4; i++) {
      if (!in[i] || in[(i + 3) % 4]) continue; /* i starts a run of inside corners */
      int j = i;
      while (in[(j + 1) % 4]) j = (j + 1) % 4;
      if (j == (i + 3) % 4) break; /* all four inside: no segment */
      int ep = edge_of(q[(i + 3) % 4], q[i]), eq = edge_of(q[j], q[(j + 1) % 4]);
      int P[3], Q[3], C[3], N[3] = {0, 0, 0};
      edge_point(ep, P);
      edge_point(eq, Q);
      corner_point(q[i], C);
      N[a] = side ? 1 : -1;
      int t[3] = {Q[0] - P[0], Q[1] - P[1], Q[2] - P[2]};
      int r[3] = {C[0] - P[0], C[1] - P[1], C[2] - P[2]};
      int x[3] = {N[1] * r[2] - N[2] * r[1], N[2] * r[0] - N[0] * r[2], N[0] * r[1] - N[1] * r[0]};
      int dot = t[0] * x[0] + t[1] * x[1] + t[2] * x[2];
      if (dot < 0) {
        int tmp = ep;
        ep = eq;
        eq = tmp;
      } else if (dot == 0) {
        GEN_FAIL("case %d face %d: degenerate segment", cs, f);
      }
      if (next[ep] != -1) GEN_FAIL("case %d: edge %d starts two segments", cs, ep);
      next[ep] = eq;
    }
  }
  int seen[12] = {0};
  g->nloops = 0;
  for (int e = 0; e < 12; e++) { /* step 2 */
    if (next[e] < 0 || seen[e]) continue;
    if (g->nloops == 4) {
      GEN_FAIL("case %d: more than 4 loops", cs);
      return;
    }
    int L = g->nloops++, n = 0, x = e;
    do {
      if (x < 0 || seen[x]) {
        GEN_FAIL("case %d: loop does not close", cs);
        return;
      }
      seen[x] = 1;
      g->loops[L][n++] = x;
      x = next[x];
    } while (x != e);
    g->loop_len[L] = n;
  }
}

static void triangulate(int cs, gen_case *g) {
  g->nt = 0;
  for (int L = 0; L < g->nloops; L++) { /* step 3 */
    int n = g->loop_len[L];
    int pts[12][3];
    for (int i = 0; i < n; i++) edge_point(g->loops[L][i], pts[i]);
    const tri_list *tl = &tris[n];
    int best = -1, best_np = 99, best_nr = 99, ties = 0;
    hoct_plane best_planes[16];
    for (int k = 0; k < tl->count; k++) {
      hoct_plane pl[10];
      int ok = 1, tv[10][3];
      for (int t = 0; t < n - 2 && ok; t++) {
        const unsigned char *ix = tl->t[k][t];
        ok = tri_plane(pts[ix[0]], pts[ix[1]], pts[ix[2]], &pl[t]);
        for (int v = 0; v < 3; v++) tv[t][v] = g->loops[L][ix[v]];
      }
      if (!ok) continue;
      hoct_plane dp[16];
      int reg[16];
      int np = distinct_planes(n - 2, pl, dp);
      int nr = regions_of(n - 2, tv, pl, reg);
      int better = 0;
      if (best < 0 || np < best_np || (np == best_np && nr < best_nr)) {
        better = 1;
        ties = 0;
      } else if (np == best_np && nr == best_nr) {
        int c = 0;
        for (int i = 0; i < np && c == 0; i++) c = hoct_plane_cmp(&dp[i], &best_planes[i]);
        if (c != 0) ties = 1;
        if (c < 0) better = 1;
      }
      if (better) {
        best = k;
        best_np = np;
        best_nr = nr;
        memcpy(best_planes, dp, (size_t)np * sizeof *dp);
      }
    }
    if (best < 0) {
      GEN_FAIL("case %d: loop %d (%d vertices) has no valid triangulation", cs, L, n);
      continue;
    }
    g->n_ties += ties;
    for (int t = 0; t < n - 2; t++) {
      const unsigned char *ix = tl->t[best][t];
      for (int v = 0; v < 3; v++) g->tv[g->nt][v] = g->loops[L][ix[v]];
      tri_plane(pts[ix[0]], pts[ix[1]], pts[ix[2]], &g->tpl[g->nt]);
      g->tloop[g->nt] = L;
      g->nt++;
    }
  }
}

static int on_line(const int p[3], const int a[3], const int b[3]) {
  int u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  int w[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  return u[1] * w[2] - u[2] * w[1] == 0 && u[2] * w[0] - u[0] * w[2] == 0 &&
         u[0] * w[1] - u[1] * w[0] == 0;
}

static void regions_creases(int cs, gen_case *g) {
  g->nreg = regions_of(g->nt, g->tv, g->tpl, g->treg); /* step 4 */
  if (g->nreg > 8) {
    GEN_FAIL("case %d: %d regions", cs, g->nreg);
    g->nreg = 0;
    return;
  }
  for (int t = 0; t < g->nt; t++) g->rplane[g->treg[t]] = g->tpl[t], g->rloop[g->treg[t]] = g->tloop[t];
  g->ncr = 0;
  for (int ra = 0; ra < g->nreg; ra++) {
    for (int rb = ra + 1; rb < g->nreg; rb++) {
      if (hoct_plane_cmp(&g->rplane[ra], &g->rplane[rb]) == 0)
        GEN_FAIL("case %d: two regions on one plane", cs);
      /* shared triangle edges between the regions; count endpoint parity */
      int cnt[12] = {0}, shared = 0, side = 0, q_b = -1, t_b = -1;
      for (int t1 = 0; t1 < g->nt; t1++) {
        if (g->treg[t1] != ra) continue;
        for (int t2 = 0; t2 < g->nt; t2++) {
          if (g->treg[t2] != rb || !shares_edge(g->tv[t1], g->tv[t2])) continue;
          shared++;
          for (int i = 0; i < 3; i++) {
            int in1 = 0;
            for (int j = 0; j < 3; j++) in1 |= g->tv[t1][j] == g->tv[t2][i];
            if (in1) cnt[g->tv[t2][i]]++;
            else q_b = g->tv[t2][i], t_b = t2;
          }
        }
      }
      if (!shared) continue;
      (void)t_b;
      int ends[2], ne = 0;
      for (int e = 0; e < 12; e++)
        if (cnt[e] & 1) {
          if (ne < 2) ends[ne] = e;
          ne++;
        }
      if (ne != 2) {
        GEN_FAIL("case %d: regions %d-%d share %d crease ends", cs, ra, rb, ne);
        continue;
      }
      int A[3], B[3];
      edge_point(ends[0], A);
      edge_point(ends[1], B);
      for (int e = 0; e < 12; e++) {
        int P[3];
        edge_point(e, P);
        if (cnt[e] && !on_line(P, A, B)) GEN_FAIL("case %d: crease %d-%d is bent", cs, ra, rb);
      }
      /* union bit: where does a vertex of rb off the crease lie with respect to ra's plane */
      int Q[3], u[3];
      edge_point(q_b, Q);
      hoct_dir_vector(g->rplane[ra].dir, u);
      int64_t f = g->rplane[ra].sign * (u[0] * Q[0] + u[1] * Q[1] + u[2] * Q[2] - g->rplane[ra].d);
      if (f == 0) GEN_FAIL("case %d: crease test on the plane", cs);
      side = f > 0; /* outside ra's inside half-space: union */
      if (g->ncr == 8) {
        GEN_FAIL("case %d: too many creases", cs);
        continue;
      }
      g->cr_a[g->ncr] = ra, g->cr_b[g->ncr] = rb;
      g->cr_e0[g->ncr] = ends[0] < ends[1] ? ends[0] : ends[1];
      g->cr_e1[g->ncr] = ends[0] < ends[1] ? ends[1] : ends[0];
      g->cr_union[g->ncr] = side;
      g->ncr++;
    }
  }
}

static void classify(int cs, gen_case *g) {
  int rmap[8]; /* region -> node plane index */
  int order[4], np = 0;
  g->config = HOCT_CONFIG_NONE;
  memset(&g->node, 0, sizeof g->node);
  if (g->nloops == 0) return;
  int deg[8] = {0}, loop_regs[4] = {0};
  for (int c = 0; c < g->ncr; c++) deg[g->cr_a[c]]++, deg[g->cr_b[c]]++;
  for (int r = 0; r < g->nreg; r++) loop_regs[g->rloop[r]]++;
  /* sorts regions idx[0..n) by plane */
#define SORT_REGS(idx, n)                                                                \
  for (int i_ = 0; i_ < (n); i_++)                                                       \
    for (int j_ = i_ + 1; j_ < (n); j_++)                                                \
      if (hoct_plane_cmp(&g->rplane[(idx)[j_]], &g->rplane[(idx)[i_]]) < 0) {            \
        int t_ = (idx)[i_];                                                              \
        (idx)[i_] = (idx)[j_];                                                           \
        (idx)[j_] = t_;                                                                  \
      }
  if (g->nloops == 1) {
    if (g->nreg == 1 && g->ncr == 0) {
      g->config = HOCT_CONFIG_F;
      order[0] = 0, np = 1;
    } else if (g->nreg == 2 && g->ncr == 1) {
      g->config = HOCT_CONFIG_E;
      order[0] = 0, order[1] = 1, np = 2;
      SORT_REGS(order, 2);
    } else if ((g->nreg == 3 && g->ncr == 2) || (g->nreg == 4 && g->ncr == 3)) {
      int centre = -1;
      for (int r = 0; r < g->nreg; r++)
        if (deg[r] == g->ncr) centre = r;
      if (centre >= 0) {
        g->config = g->nreg == 3 ? HOCT_CONFIG_DE : HOCT_CONFIG_T;
        order[0] = centre, np = 1;
        for (int r = 0; r < g->nreg; r++)
          if (r != centre) order[np++] = r;
        SORT_REGS(order + 1, np - 1);
      }
    }
  } else {
    int all_flat = g->ncr == 0 && g->nreg == g->nloops;
    if (all_flat && g->nloops <= 4) {
      g->config = HOCT_CONFIG_B2 + (g->nloops - 2);
      for (int r = 0; r < g->nreg; r++) order[np++] = r;
      SORT_REGS(order, np);
    } else if (g->nloops == 2 && g->nreg == 3 && g->ncr == 1) {
      int fl = loop_regs[0] == 1 ? 0 : 1;
      if (loop_regs[fl] == 1 && loop_regs[1 - fl] == 2) {
        g->config = HOCT_CONFIG_BSTAR;
        for (int r = 0; r < g->nreg; r++)
          if (g->rloop[r] == fl) order[np++] = r;
        for (int r = 0; r < g->nreg; r++)
          if (g->rloop[r] != fl) order[np++] = r;
        SORT_REGS(order + 1, 2);
      }
    }
  }
#undef SORT_REGS
  if (g->config == HOCT_CONFIG_NONE) {
    GEN_FAIL("case %d: no terminal configuration (%d loops, %d regions, %d creases)", cs,
             g->nloops, g->nreg, g->ncr);
    return;
  }
  for (int i = 0; i < np; i++) rmap[order[i]] = i, g->node.planes[i] = g->rplane[order[i]];
  g->node.config = (uint8_t)g->config;
  for (int t = 0; t < g->nt; t++) g->treg[t] = rmap[g->treg[t]];
  /* creases into configuration order */
  int pairs[HOCT_SURFACE_MAX_CREASES][2];
  int nc = hoct_config_creases(g->config, pairs);
  int ca[8], cb[8], c0[8], c1[8], cu[8];
  for (int k = 0; k < nc; k++) {
    int found = 0;
    for (int c = 0; c < g->ncr; c++) {
      int a = rmap[g->cr_a[c]], b = rmap[g->cr_b[c]];
      if ((a == pairs[k][0] && b == pairs[k][1]) || (b == pairs[k][0] && a == pairs[k][1])) {
        ca[k] = pairs[k][0], cb[k] = pairs[k][1], c0[k] = g->cr_e0[c], c1[k] = g->cr_e1[c];
        cu[k] = g->cr_union[c];
        found = 1;
      }
    }
    if (!found) GEN_FAIL("case %d: crease %d missing", cs, k);
    if (cu[k]) g->node.unions |= (uint8_t)(1u << k);
  }
  for (int k = 0; k < nc; k++)
    g->cr_a[k] = ca[k], g->cr_b[k] = cb[k], g->cr_e0[k] = c0[k], g->cr_e1[k] = c1[k], g->cr_union[k] = cu[k];
}

int main(int argc, char **argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: discmc_gen OUT.c\n");
    return 2;
  }
  for (int n = 3; n <= 12; n++) {
    tbuf b;
    tri_rec(0, n - 1, &b);
    tris[n].n = n;
    tris[n].count = b.count;
    tris[n].t = b.t;
  }
  static gen_case G[256];
  int counts[HOCT_CONFIG_COUNT] = {0}, ties = 0;
  for (int cs = 0; cs < 256; cs++) {
    gen_case *g = &G[cs];
    memset(g, 0, sizeof *g);
    build_loops(cs, g);
    triangulate(cs, g);
    regions_creases(cs, g);
    classify(cs, g);
    if (g->nt > HOCT_DISCMC_MAX_FACETS) GEN_FAIL("case %d: %d facets", cs, g->nt);
    counts[g->config]++;
    ties += g->n_ties;
  }
  char tmp[4096];
  snprintf(tmp, sizeof tmp, "%s.tmp", argv[1]);
  FILE *f = fopen(tmp, "w");
  if (!f) {
    perror(tmp);
    return 2;
  }
  fprintf(f, "/* Generated by src/surface/gen/discmc_gen.c: do not edit.\n"
             " * Counts over the 256 cases:");
  for (int k = 0; k < HOCT_CONFIG_COUNT; k++) fprintf(f, " [%d]=%d", k, counts[k]);
  fprintf(f, "; loops with a non-unique optimal plane set: %d. */\n", ties);
  fprintf(f, "#include \"hoct/surface.h\"\n#include \"surface/surface_internal.h\"\n\n");
  fprintf(f, "const hoct_discmc_case surf_discmc_table[256] = {\n");
  for (int cs = 0; cs < 256; cs++) {
    gen_case *g = &G[cs];
    fprintf(f, "  /* case %3d */ {%d, %d, %d, %d, {", cs, g->nt, g->nloops, g->nreg,
            hoct_config_creases(g->config, NULL));
    for (int L = 0; L < 4; L++) fprintf(f, "%s%d", L ? ", " : "", L < g->nloops ? g->loop_len[L] : 0);
    fprintf(f, "},\n    {");
    for (int L = 0; L < g->nloops; L++) {
      fprintf(f, "%s{", L ? ", " : "");
      for (int i = 0; i < g->loop_len[L]; i++) fprintf(f, "%s%d", i ? ", " : "", g->loops[L][i]);
      fprintf(f, "}");
    }
    if (!g->nloops) fprintf(f, "{0}");
    fprintf(f, "},\n    {");
    for (int t = 0; t < g->nt; t++)
      fprintf(f, "%s{{%d, %d, %d}, %d, %d}", t ? ", " : "", g->tv[t][0], g->tv[t][1], g->tv[t][2],
              g->treg[t], g->tloop[t]);
    if (!g->nt) fprintf(f, "{{0, 0, 0}, 0, 0}");
    fprintf(f, "},\n    {");
    int nc = hoct_config_creases(g->config, NULL);
    for (int c = 0; c < nc; c++)
      fprintf(f, "%s{%d, %d, %d, %d, %d}", c ? ", " : "", g->cr_a[c], g->cr_b[c], g->cr_e0[c],
              g->cr_e1[c], g->cr_union[c]);
    if (!nc) fprintf(f, "{0, 0, 0, 0, 0}");
    fprintf(f, "},\n    {%d, %d, {", g->node.config, g->node.unions);
    int np = g->config ? (g->config == HOCT_CONFIG_F ? 1 : g->nreg) : 0;
    for (int i = 0; i < np; i++)
      fprintf(f, "%s{%lld, %d, %d}", i ? ", " : "", (long long)g->node.planes[i].d,
              g->node.planes[i].dir, g->node.planes[i].sign);
    if (!np) fprintf(f, "{0, 0, 0}");
    fprintf(f, "}}},\n");
  }
  fprintf(f, "};\n");
  if (fclose(f) != 0 || rename(tmp, argv[1]) != 0) {
    perror(argv[1]);
    return 2;
  }
  fprintf(stderr, "discmc_gen: counts");
  for (int k = 0; k < HOCT_CONFIG_COUNT; k++) fprintf(stderr, " %s=%d", hoct_config_name(k), counts[k]);
  fprintf(stderr, " ties=%d\n", ties);
  for (int n = 3; n <= 12; n++) free(tris[n].t);
  return fail_count ? 1 : 0;
}
