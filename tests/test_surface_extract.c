/* test_surface_extract.c: brute-force full-resolution DiscMC over whole volumes. A sphere-like
 * field gives a closed, consistently oriented, manifold surface of Euler characteristic 2 and
 * the right enclosed volume; a torus gives Euler characteristic 0 (genus 1); two spheres give
 * 4; noise gives a surface closed everywhere except at the volume's border, with every facet on
 * its stored plane; every crossed cell's facets equal the rebuild of its terminal node there. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hoct/surface.h"
#include "testutil.h"

typedef double (*field_fn)(double x, double y, double z, const double *prm);

static double f_sphere(double x, double y, double z, const double *p) {
  return p[3] - sqrt((x - p[0]) * (x - p[0]) + (y - p[1]) * (y - p[1]) + (z - p[2]) * (z - p[2]));
}
static double f_torus(double x, double y, double z, const double *p) {
  x -= p[0], y -= p[1], z -= p[2];
  double q = sqrt(x * x + y * y) - p[3];
  return p[4] - sqrt(q * q + z * z);
}
static double f_two(double x, double y, double z, const double *p) {
  double a = f_sphere(x, y, z, p), b = f_sphere(x, y, z, p + 4);
  return a > b ? a : b;
}

static hoct_volume *make_field(const int64_t dims[3], field_fn fn, const double *prm) {
  hoct_volume *v = NULL;
  hoct_error err;
  REQUIRE_OK(hoct_volume_create(dims, HOCT_FLOAT32, &v, &err), err);
  float *d = v->data;
  for (int64_t k = 0; k < dims[2]; k++)
    for (int64_t j = 0; j < dims[1]; j++)
      for (int64_t i = 0; i < dims[0]; i++)
        d[i + dims[0] * (j + dims[1] * k)] = (float)fn((double)i, (double)j, (double)k, prm);
  return v;
}

typedef struct mesh_stats {
  long V, E, F;
  long unbalanced;   /* edges (off the border) whose two directions do not occur equally often */
  long nonmanifold;  /* edges used more than once in one direction */
  long odd_nonmanifold; /* of those, any not used exactly twice each way in a cell face */
  long bad_plane;    /* facets not on their stored plane */
  double volume;     /* enclosed volume, index units */
} mesh_stats;

typedef struct dkey {
  int64_t a, b;
} dkey;
static int dkey_cmp(const void *pa, const void *pb) {
  const dkey *x = pa, *y = pb;
  if (x->a != y->a) return x->a < y->a ? -1 : 1;
  if (x->b != y->b) return x->b < y->b ? -1 : 1;
  return 0;
}
static int i64_cmp(const void *pa, const void *pb) {
  int64_t x = *(const int64_t *)pa, y = *(const int64_t *)pb;
  return x < y ? -1 : x > y;
}

static mesh_stats stats_of(const hoct_facets *fl, const int64_t dims[3]) {
  mesh_stats s;
  memset(&s, 0, sizeof s);
  const int64_t M = 2 * (dims[0] > dims[1] ? (dims[0] > dims[2] ? dims[0] : dims[2])
                                           : (dims[1] > dims[2] ? dims[1] : dims[2])) + 1;
  size_t nf = fl->count;
  int64_t *vk = malloc(3 * nf * sizeof *vk);
  dkey *ek = malloc(3 * nf * sizeof *ek), *uk = malloc(3 * nf * sizeof *uk);
  if (!vk || !ek || !uk) exit(1);
  double vol6 = 0;
  for (size_t t = 0; t < nf; t++) {
    const hoct_facet *f = &fl->f[t];
    int64_t key[3];
    for (int v = 0; v < 3; v++) {
      key[v] = f->v[v][0] + M * (f->v[v][1] + M * f->v[v][2]);
      vk[3 * t + v] = key[v];
    }
    for (int v = 0; v < 3; v++) {
      ek[3 * t + v].a = key[v], ek[3 * t + v].b = key[(v + 1) % 3];
      uk[3 * t + v].a = key[v] < key[(v + 1) % 3] ? key[v] : key[(v + 1) % 3];
      uk[3 * t + v].b = key[v] < key[(v + 1) % 3] ? key[(v + 1) % 3] : key[v];
    }
    int64_t u[3], w[3], n[3];
    for (int a = 0; a < 3; a++) u[a] = f->v[1][a] - f->v[0][a], w[a] = f->v[2][a] - f->v[0][a];
    n[0] = u[1] * w[2] - u[2] * w[1];
    n[1] = u[2] * w[0] - u[0] * w[2];
    n[2] = u[0] * w[1] - u[1] * w[0];
    int sign, dir = hoct_dir_of(n, &sign), du[3];
    hoct_dir_vector(f->plane.dir, du);
    if (dir != f->plane.dir || sign != f->plane.sign ||
        du[0] * f->v[0][0] + du[1] * f->v[0][1] + du[2] * f->v[0][2] != f->plane.d)
      s.bad_plane++;
    const int64_t *a = f->v[0], *b = f->v[1], *c = f->v[2];
    vol6 += (double)(a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                     a[2] * (b[0] * c[1] - b[1] * c[0]));
  }
  s.volume = vol6 / 6.0 / 8.0; /* doubled coordinates: volumes scale by 8 */
  s.F = (long)nf;
  qsort(vk, 3 * nf, sizeof *vk, i64_cmp);
  for (size_t i = 0; i < 3 * nf; i++) s.V += i == 0 || vk[i] != vk[i - 1];
  qsort(uk, 3 * nf, sizeof *uk, dkey_cmp);
  for (size_t i = 0; i < 3 * nf; i++) s.E += i == 0 || dkey_cmp(&uk[i], &uk[i - 1]) != 0;
  qsort(ek, 3 * nf, sizeof *ek, dkey_cmp);
  for (size_t i = 0; i < 3 * nf;) {
    size_t j = i;
    while (j < 3 * nf && dkey_cmp(&ek[j], &ek[i]) == 0) j++;
    long fwd = (long)(j - i);
    dkey r = {ek[i].b, ek[i].a};
    dkey *hit = bsearch(&r, ek, 3 * nf, sizeof *ek, dkey_cmp);
    long back = 0;
    if (hit) {
      dkey *lo = hit, *hi = hit;
      while (lo > ek && dkey_cmp(lo - 1, &r) == 0) lo--;
      while (hi + 1 < ek + 3 * nf && dkey_cmp(hi + 1, &r) == 0) hi++;
      back = (long)(hi - lo + 1);
    }
    int64_t p[2][3], ka = ek[i].a, kb = ek[i].b;
    for (int a = 0; a < 3; a++) {
      p[0][a] = ka % M, ka /= M;
      p[1][a] = kb % M, kb /= M;
    }
    if (fwd > 1) {
      s.nonmanifold++;
      int in_face = 0;
      for (int a = 0; a < 3; a++) in_face |= p[0][a] == p[1][a] && p[0][a] % 2 == 0;
      if (fwd != 2 || back != 2 || !in_face) s.odd_nonmanifold++;
    }
    if (fwd != back) {
      /* an edge in the volume's border faces may be open */
      int border = 0;
      for (int a = 0; a < 3; a++)
        border |= (p[0][a] == p[1][a]) && (p[0][a] == 0 || p[0][a] == 2 * (dims[a] - 1));
      if (!border) s.unbalanced++;
    }
    i = j;
  }
  free(vk);
  free(ek);
  free(uk);
  return s;
}

static mesh_stats run(const char *name, const int64_t dims[3], field_fn fn, const double *prm,
                      double iso) {
  hoct_volume *v = make_field(dims, fn, prm);
  hoct_facets fl = {0};
  hoct_error err;
  REQUIRE_OK(hoct_discmc_extract(v, iso, &fl, &err), err);
  mesh_stats s = stats_of(&fl, dims);
  printf("%-8s %lldx%lldx%lld: %ld facets, V %ld E %ld, Euler %ld, volume %.1f, unbalanced %ld,"
         " lines shared by four facets %ld\n", name, (long long)dims[0], (long long)dims[1],
         (long long)dims[2],
         s.F, s.V, s.E, s.V - s.E + s.F, s.volume, s.unbalanced, s.nonmanifold / 2);
  CHECKF(s.bad_plane == 0, "%s: %ld facets off their plane", name, s.bad_plane);
  hoct_facets_free(&fl);
  hoct_volume_free(v);
  return s;
}

static double f_noise(double x, double y, double z, const double *p) {
  /* a reproducible hash of the grid position: white noise in [0, 1) */
  uint64_t h = (uint64_t)(x + 1000 * y + 1000000 * z) * 0x9E3779B97F4A7C15ull + (uint64_t)p[0];
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 29;
  return (double)(h >> 11) / 9007199254740992.0;
}

/* Every crossed cell of vol: its extracted facets (in extraction order) equal the rebuild of
 * its terminal node (hoct_discmc_cell_node) in its own cell; and the per-configuration cell
 * counts add up. */
static void check_cells(const char *name, const int64_t dims[3], field_fn fn, const double *prm,
                        double iso) {
  hoct_volume *v = make_field(dims, fn, prm);
  hoct_facets fl = {0};
  hoct_error err;
  REQUIRE_OK(hoct_discmc_extract(v, iso, &fl, &err), err);
  int64_t counts[HOCT_CONFIG_COUNT], seen[HOCT_CONFIG_COUNT] = {0};
  REQUIRE_OK(hoct_discmc_count_configs(v, iso, counts, &err), err);
  size_t next = 0;
  long bad = 0, cells = 0;
  for (int64_t k = 0; k + 1 < dims[2]; k++) {
    for (int64_t j = 0; j + 1 < dims[1]; j++) {
      for (int64_t i = 0; i + 1 < dims[0]; i++) {
        double c8[8];
        for (int c = 0; c < 8; c++)
          c8[c] = hoct_volume_get(v, i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
        unsigned cs = hoct_discmc_case_index(c8, iso);
        const hoct_discmc_case *C = hoct_discmc_case_get(cs);
        seen[C->node.config]++;
        cells++;
        if (C->nfacets == 0) continue;
        int64_t cell[3] = {i, j, k}, lo[3] = {2 * i, 2 * j, 2 * k};
        hoct_surface_node node = hoct_discmc_cell_node(cs, cell);
        hoct_xpolygon rebuilt[HOCT_SURFACE_MAX_PLANES], tris[HOCT_DISCMC_MAX_FACETS];
        int nr;
        REQUIRE_OK(hoct_surface_rebuild(&node, lo, 1, rebuilt, &nr, &err), err);
        for (int t = 0; t < C->nfacets && next < fl.count; t++, next++) {
          const hoct_facet *f = &fl.f[next];
          tris[t].plane = f->plane;
          tris[t].n = 3;
          for (int q = 0; q < 3; q++)
            tris[t].v[q] = hoct_xpoint_int(f->v[q][0], f->v[q][1], f->v[q][2]);
        }
        int same = 0;
        REQUIRE_OK(hoct_xpolygons_same(rebuilt, (size_t)nr, tris, C->nfacets, &same, &err), err);
        bad += !same;
      }
    }
  }
  CHECKF(next == fl.count, "%s: %zu of %zu facets accounted for", name, next, fl.count);
  CHECKF(bad == 0, "%s: %ld cells whose rebuild differs from their facets", name, bad);
  int64_t sum = 0;
  for (int c = 0; c < HOCT_CONFIG_COUNT; c++) {
    CHECKF(counts[c] == seen[c], "%s: %s counted %lld, seen %lld", name, hoct_config_name(c),
           (long long)counts[c], (long long)seen[c]);
    sum += counts[c];
  }
  CHECK(sum == cells);
  printf("%-8s cells per configuration:", name);
  for (int c = 0; c < HOCT_CONFIG_COUNT; c++)
    printf(" %s %lld", hoct_config_name(c), (long long)counts[c]);
  printf("\n");
  hoct_facets_free(&fl);
  hoct_volume_free(v);
}

int main(void) {
  const double pi = 3.14159265358979323846;
  {
    int64_t dims[3] = {32, 31, 30};
    double prm[4] = {15.3, 14.9, 14.6, 10.2};
    mesh_stats s = run("sphere", dims, f_sphere, prm, 0.0);
    CHECK(s.unbalanced == 0 && s.nonmanifold == 0);
    CHECKF(s.V - s.E + s.F == 2, "sphere: Euler %ld", s.V - s.E + s.F);
    double expect = 4.0 / 3.0 * pi * prm[3] * prm[3] * prm[3];
    CHECKF(s.volume > 0.9 * expect && s.volume < 1.1 * expect, "sphere volume %.1f vs %.1f",
           s.volume, expect);
    CHECK(2 * s.E == 3 * s.F);
  }
  {
    int64_t dims[3] = {36, 35, 16};
    double prm[5] = {17.4, 17.1, 7.6, 11.0, 4.1};
    mesh_stats s = run("torus", dims, f_torus, prm, 0.0);
    CHECK(s.unbalanced == 0 && s.nonmanifold == 0);
    CHECKF(s.V - s.E + s.F == 0, "torus: Euler %ld (genus 1 needs 0)", s.V - s.E + s.F);
    double expect = 2 * pi * pi * prm[3] * prm[4] * prm[4];
    CHECKF(s.volume > 0.85 * expect && s.volume < 1.15 * expect, "torus volume %.1f vs %.1f",
           s.volume, expect);
  }
  {
    int64_t dims[3] = {30, 20, 20};
    double prm[8] = {8.2, 9.7, 9.6, 5.3, 21.1, 10.2, 9.4, 5.9};
    mesh_stats s = run("two", dims, f_two, prm, 0.0);
    CHECK(s.unbalanced == 0 && s.nonmanifold == 0);
    CHECKF(s.V - s.E + s.F == 4, "two spheres: Euler %ld", s.V - s.E + s.F);
  }
  {
    /* a sphere cut by the volume's border: open only there */
    int64_t dims[3] = {20, 20, 20};
    double prm[4] = {2.2, 9.5, 9.5, 8.7};
    mesh_stats s = run("cut", dims, f_sphere, prm, 0.0);
    CHECK(s.unbalanced == 0);
  }
  {
    /* white noise at 0.5: every case and ambiguity occurs; closed off the border. Where two
     * mirrored T cells share a face, four facets meet along a line (docs/surface.md): those
     * edges are counted as non-manifold but stay balanced */
    int64_t dims[3] = {40, 40, 40};
    double prm[1] = {7};
    mesh_stats s = run("noise", dims, f_noise, prm, 0.5);
    CHECK(s.unbalanced == 0 && s.odd_nonmanifold == 0 && s.nonmanifold > 0);
  }
  {
    int64_t dims[3] = {32, 31, 30};
    double prm[4] = {15.3, 14.9, 14.6, 10.2};
    check_cells("sphere", dims, f_sphere, prm, 0.0);
    int64_t nd[3] = {24, 24, 24};
    double np[1] = {3};
    check_cells("noise", nd, f_noise, np, 0.5);
  }
  hoct_facets fl = {0};
  hoct_error err;
  int64_t counts[HOCT_CONFIG_COUNT];
  CHECK(hoct_discmc_extract(NULL, 0.0, &fl, &err) == HOCT_ERR_ARG);
  CHECK(hoct_discmc_count_configs(NULL, 0.0, counts, &err) == HOCT_ERR_ARG);
  return hoct_test_done("test_surface_extract");
}
