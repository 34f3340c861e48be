/* test_mesh_files.c: PLY (triangles and polygons), OBJ and STL files of a sphere with an
 * anisotropic, mirrored geometry, read back by small readers here (same counts, same world
 * coordinates, outward winding in world space, outward normals) and, when Debian's python3
 * with VTK is there, by vtkPLYReader / vtkOBJReader / vtkSTLReader. A write into a missing
 * folder fails, names the path and leaves nothing. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "hoct/mesh.h"
#include "mesh/mesh_internal.h"
#include "testutil.h"

static unsigned char *slurp(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  unsigned char *b = malloc((size_t)n + 1);
  if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
    free(b);
    b = NULL;
  }
  fclose(f);
  if (b) b[n] = 0;
  *len = (size_t)n;
  return b;
}

static float rd_f32(const unsigned char *p) {
  uint32_t u = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
  float f;
  memcpy(&f, &u, 4);
  return f;
}
static uint32_t rd_u32(const unsigned char *p) {
  return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* a mesh read back: float positions, faces as index lists */
typedef struct rmesh {
  size_t nv, nf;
  float *xyz, *nrm;
  size_t *foff;
  uint32_t *fidx;
} rmesh;

static void rfree(rmesh *r) {
  free(r->xyz), free(r->nrm), free(r->foff), free(r->fidx);
  memset(r, 0, sizeof *r);
}

static int read_ply(const char *path, rmesh *r) {
  size_t len;
  unsigned char *b = slurp(path, &len);
  if (!b) return 0;
  char *end = strstr((char *)b, "end_header\n");
  if (!end || strncmp((char *)b, "ply\nformat binary_little_endian 1.0\n", 36) != 0) {
    free(b);
    return 0;
  }
  unsigned long long nv = 0, nf = 0;
  char *p = strstr((char *)b, "element vertex ");
  if (p) nv = strtoull(p + 15, NULL, 10);
  p = strstr((char *)b, "element face ");
  if (p) nf = strtoull(p + 13, NULL, 10);
  int has_n = strstr((char *)b, "property float nx") != NULL;
  int big = strstr((char *)b, "property list uint int") != NULL;
  const unsigned char *d = (unsigned char *)end + 11, *e = b + len;
  memset(r, 0, sizeof *r);
  r->nv = nv, r->nf = nf;
  r->xyz = malloc(3 * nv * sizeof(float) + 4);
  r->nrm = malloc(3 * nv * sizeof(float) + 4);
  r->foff = malloc((nf + 1) * sizeof(size_t));
  r->fidx = malloc(((size_t)(e - d) / 4 + 1) * sizeof(uint32_t));
  int stride = has_n ? 24 : 12;
  if ((size_t)(e - d) < nv * (size_t)stride) goto bad;
  for (size_t v = 0; v < nv; v++, d += stride)
    for (int k = 0; k < 3; k++) {
      r->xyz[3 * v + k] = rd_f32(d + 4 * k);
      r->nrm[3 * v + k] = has_n ? rd_f32(d + 12 + 4 * k) : 0;
    }
  size_t q = 0;
  for (size_t f = 0; f < nf; f++) {
    r->foff[f] = q;
    if (d + (big ? 4 : 1) > e) goto bad;
    uint32_t n = big ? rd_u32(d) : d[0];
    d += big ? 4 : 1;
    if (d + 4 * (size_t)n > e) goto bad;
    for (uint32_t i = 0; i < n; i++, d += 4) r->fidx[q++] = rd_u32(d);
  }
  r->foff[nf] = q;
  free(b);
  return d == e;
bad:
  free(b);
  rfree(r);
  return 0;
}

static int read_obj(const char *path, rmesh *r) {
  size_t len;
  unsigned char *b = slurp(path, &len);
  if (!b) return 0;
  memset(r, 0, sizeof *r);
  size_t lines = 1;
  for (size_t i = 0; i < len; i++) lines += b[i] == '\n';
  r->xyz = malloc(3 * lines * sizeof(float));
  r->nrm = malloc(3 * lines * sizeof(float));
  r->foff = malloc((lines + 1) * sizeof(size_t));
  r->fidx = malloc(len * sizeof(uint32_t));
  size_t nn = 0, q = 0;
  for (char *s = (char *)b; s && *s;) {
    char *nl = strchr(s, '\n');
    if (nl) *nl = 0;
    if (s[0] == 'v' && s[1] == ' ') {
      float x, y, z;
      if (sscanf(s + 2, "%f %f %f", &x, &y, &z) == 3)
        r->xyz[3 * r->nv] = x, r->xyz[3 * r->nv + 1] = y, r->xyz[3 * r->nv + 2] = z, r->nv++;
    } else if (s[0] == 'v' && s[1] == 'n') {
      sscanf(s + 3, "%f %f %f", &r->nrm[3 * nn], &r->nrm[3 * nn + 1], &r->nrm[3 * nn + 2]);
      nn++;
    } else if (s[0] == 'f' && s[1] == ' ') {
      r->foff[r->nf++] = q;
      for (char *t = s + 1; *t;) {
        while (*t == ' ') t++;
        if (!*t) break;
        r->fidx[q++] = (uint32_t)strtoul(t, &t, 10) - 1;
        while (*t && *t != ' ') t++;
      }
    }
    s = nl ? nl + 1 : NULL;
  }
  r->foff[r->nf] = q;
  free(b);
  return 1;
}

/* enclosed volume of a triangle soup, world units */
static double soup_volume(const float *P, size_t nt) {
  double v = 0;
  for (size_t t = 0; t < nt; t++) {
    const float *a = P + 9 * t, *b = a + 3, *c = a + 6;
    v += ((double)a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) -
          (double)a[1] * ((double)b[0] * c[2] - (double)b[2] * c[0]) +
          (double)a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0])) / 6.0;
  }
  return v;
}

static void compare(const char *what, const hoct_mesh *m, const rmesh *r, int polys,
                    double world_volume) {
  CHECKF(r->nv == m->nverts, "%s: %zu vertices, mesh has %zu", what, r->nv, m->nverts);
  size_t nf = polys ? m->npolys : m->ntris;
  CHECKF(r->nf == nf, "%s: %zu faces, mesh has %zu", what, r->nf, nf);
  if (r->nv != m->nverts || r->nf != nf) return;
  double maxd = 0;
  for (size_t v = 0; v < m->nverts; v++) {
    double w[3];
    hoct_mesh_vertex_world(m, v, w);
    for (int k = 0; k < 3; k++) {
      double d = fabs(w[k] - r->xyz[3 * v + k]) / (1 + fabs(w[k]));
      if (d > maxd) maxd = d;
    }
  }
  CHECKF(maxd < 1e-6, "%s: coordinates differ by %g", what, maxd);
  /* same faces as the mesh, reversed when the world matrix mirrors */
  size_t bad = 0, ntri = 0;
  float *soup = malloc(9 * (m->ntris + 1) * sizeof(float) * 4);
  for (size_t f = 0; f < nf; f++) {
    size_t n = r->foff[f + 1] - r->foff[f];
    const uint32_t *a = r->fidx + r->foff[f];
    const uint32_t *b = polys ? m->poly_verts + m->poly_off[f] : m->tris[f];
    size_t mn = polys ? m->poly_off[f + 1] - m->poly_off[f] : 3;
    if (n != mn) {
      bad++;
      continue;
    }
    for (size_t i = 0; i < n; i++)
      if (a[i] != b[n - 1 - i]) bad++; /* the test geometry has a negative determinant */
    for (size_t i = 1; i + 1 < n; i++, ntri++) /* fan: the polygons are simple, the volume
                                                 of a fan of a planar loop is exact */
      for (int k = 0; k < 3; k++) {
        uint32_t id = k == 0 ? a[0] : k == 1 ? a[i] : a[i + 1];
        memcpy(soup + 9 * ntri + 3 * k, r->xyz + 3 * id, 3 * sizeof(float));
      }
  }
  CHECKF(bad == 0, "%s: %zu face indices differ", what, bad);
  double v = soup_volume(soup, ntri);
  CHECKF(fabs(v - world_volume) < 1e-4 * world_volume, "%s: world volume %g, expected %g", what,
         v, world_volume);
  free(soup);
}

static int vtk_counts(const char *cls, const char *path, long *np, long *nc) {
  const char *py = getenv("HOCT_PYTHON");
  if (!py || !*py) py = "/usr/bin/python3";
  char cmd[2048], out[1024];
  snprintf(out, sizeof out, "%s.vtkcount", path);
  snprintf(cmd, sizeof cmd,
           "%s -c \"import vtk; r = vtk.%s(); r.SetFileName('%s'); r.Update(); "
           "o = r.GetOutput(); open('%s', 'w').write('%%d %%d' %% (o.GetNumberOfPoints(), "
           "o.GetNumberOfCells()))\" >/dev/null 2>&1",
           py, cls, path, out);
  if (hoct_test_system(cmd) != 0) return 0;
  FILE *f = fopen(out, "r");
  if (!f) return 0;
  int ok = fscanf(f, "%ld %ld", np, nc) == 2;
  fclose(f);
  return ok;
}

/* 1 when the n bytes at b hold the string s (binary data between). */
static int has(const char *b, size_t n, const char *s) {
  size_t k = strlen(s);
  for (size_t i = 0; i + k <= n; i++)
    if (memcmp(b + i, s, k) == 0) return 1;
  return 0;
}

/* The VTK cell arrays: 32-bit up to the last count that fits, 64-bit from the next; and a
   mesh written with 64-bit arrays (forced) reads back in VTK as the same points, faces and
   normals as its 32-bit file. */
static void vtk_wide(const hoct_mesh *m) {
  const uint64_t big = INT32_MAX;
  CHECK(!mesh_vtk_wide(HOCT_MESH_VTP, 715827882, 3 * 715827882ull)); /* last offset 2^31 - 2 */
  CHECK(mesh_vtk_wide(HOCT_MESH_VTP, 715827883, 3 * 715827883ull));
  CHECK(!mesh_vtk_wide(HOCT_MESH_VTP, 1, big) && mesh_vtk_wide(HOCT_MESH_VTP, 1, big + 1));
  CHECK(!mesh_vtk_wide(HOCT_MESH_VTK, 536870911, 3 * 536870911ull)); /* size 2^31 - 4 */
  CHECK(mesh_vtk_wide(HOCT_MESH_VTK, 536870912, 3 * 536870912ull));
  CHECK(!mesh_vtk_wide(HOCT_MESH_VTK, 1, big - 1) && mesh_vtk_wide(HOCT_MESH_VTK, 1, big));
  CHECK(!mesh_vtk_wide(HOCT_MESH_VTP, 0, 0) && !mesh_vtk_wide(HOCT_MESH_VTK, 0, 0));
  hoct_error err;
  char list[1100], script[1100];
  snprintf(list, sizeof list, "%s", hoct_test_path("wide.list"));
  FILE *lf = fopen(list, "w");
  CHECK(lf != NULL);
  if (!lf) return;
  for (int polys = 0; polys < 2; polys++)
    for (int f = 0; f < 2; f++) {
      const char *ext = f ? "vtp" : "vtk";
      char narrow[1100], wide[1100];
      snprintf(narrow, sizeof narrow, "%s", hoct_test_path(polys ? "p32.x" : "t32.x"));
      snprintf(wide, sizeof wide, "%s", hoct_test_path(polys ? "p64.x" : "t64.x"));
      memcpy(narrow + strlen(narrow) - 1, ext, 4);
      memcpy(wide + strlen(wide) - 1, ext, 4);
      hoct_mesh_write_opts wo = {HOCT_MESH_AUTO, polys, 0};
      REQUIRE_OK(hoct_mesh_write(m, narrow, &wo, &err), err);
      REQUIRE_OK(mesh_write(m, wide, &wo, 1, &err), err);
      size_t ln, lw;
      char *a = (char *)slurp(narrow, &ln), *b = (char *)slurp(wide, &lw);
      size_t nf = polys ? m->npolys : m->ntris, nc = polys ? m->poly_off[m->npolys] : 3 * nf;
      if (f) {
        CHECK(a && strstr(a, "<DataArray type=\"Int32\" Name=\"connectivity\""));
        CHECK(a && strstr(a, "<DataArray type=\"Int32\" Name=\"offsets\""));
        CHECK(b && strstr(b, "<DataArray type=\"Int64\" Name=\"connectivity\""));
        CHECK(b && strstr(b, "<DataArray type=\"Int64\" Name=\"offsets\""));
        CHECKF(lw == ln + 4 * (nc + nf), "%s: %zu bytes, the 32-bit file %zu", wide, lw, ln);
      } else {
        CHECK(a && strncmp(a, "# vtk DataFile Version 4.2\n", 27) == 0);
        CHECK(b && strncmp(b, "# vtk DataFile Version 5.1\n", 27) == 0);
        CHECK(b && has(b, lw, "\nOFFSETS vtktypeint64\n") &&
              has(b, lw, "\nCONNECTIVITY vtktypeint64\n"));
      }
      free(a);
      free(b);
      fprintf(lf, "%s %s %zu %zu %zu\n", narrow, wide, m->nverts, nf, nc);
    }
  fclose(lf);
  const char *py = getenv("HOCT_PYTHON");
  if (!py || !*py) py = "/usr/bin/python3";
  char cmd[3000];
  snprintf(cmd, sizeof cmd, "'%s' -c 'import vtk' >/dev/null 2>&1", py);
  if (hoct_test_system(cmd) != 0) {
    const char *req = getenv("HOCT_REQUIRE_DATA");
    CHECKF(!(req && strcmp(req, "1") == 0), "python3 with vtk is required (HOCT_REQUIRE_DATA=1)");
    printf("skipping the 64-bit VTK read-back: no python3 with vtk\n");
    return;
  }
  snprintf(script, sizeof script, "%s", hoct_test_path("wide.py"));
  FILE *sf = fopen(script, "w");
  CHECK(sf != NULL);
  if (!sf) return;
  fputs("import sys, vtk\n"
        "from vtk.util.numpy_support import vtk_to_numpy as n\n"
        "def read(p):\n"
        "    r = vtk.vtkXMLPolyDataReader() if p.endswith('.vtp') else vtk.vtkPolyDataReader()\n"
        "    r.SetFileName(p); r.Update(); o = r.GetOutput(); c = o.GetPolys()\n"
        "    return (n(o.GetPoints().GetData()), n(c.GetOffsetsArray()),\n"
        "            n(c.GetConnectivityArray()), o.GetNumberOfPolys())\n"
        "bad = 0\n"
        "for line in open(sys.argv[1]):\n"
        "    a, b, nv, nf, nc = line.split(); nv, nf, nc = int(nv), int(nf), int(nc)\n"
        "    x, y = read(a), read(b)\n"
        "    ok = len(x[0]) == nv and x[3] == nf and len(x[2]) == nc and x[1][-1] == nc\n"
        "    ok = ok and all((p == q).all() for p, q in zip(x[:3], y[:3])) and x[3] == y[3]\n"
        "    if not ok:\n"
        "        bad += 1; print('FAIL', b, len(y[0]), y[3], len(y[2]), 'want', nv, nf, nc)\n"
        "sys.exit(1 if bad else 0)\n",
        sf);
  fclose(sf);
  snprintf(cmd, sizeof cmd, "'%s' '%s' '%s'", py, script, list);
  CHECKF(hoct_test_system(cmd) == 0, "VTK reads the 64-bit files otherwise than the 32-bit "
         "ones (%s)", cmd);
  printf("VTK 64-bit cell arrays: .vtk 5.1 and .vtp Int64 read back as the 32-bit files\n");
}

/* an axis-plane rectangle on axis a at c, u on axis a+1 in [u0,u1], v on axis a+2 in
   [v0,v1], counter-clockwise around the outward normal sg * e_a */
static hoct_xpolygon rect(int a, int64_t c, int sg, int64_t u0, int64_t u1, int64_t v0,
                          int64_t v1) {
  hoct_xpolygon p;
  memset(&p, 0, sizeof p);
  p.plane.dir = (uint8_t)a;
  p.plane.d = c;
  p.plane.sign = (int8_t)sg;
  int b = (a + 1) % 3, cc = (a + 2) % 3;
  int64_t uv[4][2] = {{u0, v0}, {u1, v0}, {u1, v1}, {u0, v1}};
  if (sg < 0) { /* (u, v) is counter-clockwise around +a; reverse for -a */
    int64_t t0 = uv[1][0], t1 = uv[1][1];
    uv[1][0] = uv[3][0], uv[1][1] = uv[3][1];
    uv[3][0] = t0, uv[3][1] = t1;
  }
  p.n = 4;
  for (int i = 0; i < 4; i++) {
    int64_t x[3];
    x[a] = c;
    x[b] = uv[i][0];
    x[cc] = uv[i][1];
    p.v[i] = hoct_xpoint_int(x[0], x[1], x[2]);
  }
  return p;
}

/* a cube whose y = 0 face is cut into 300 strips: unmerged, its x = 0 face carries their 301
   points on one edge, a polygon of more than 255 vertices (PLY "list uint int") */
static void big_polygon_file(void) {
  hoct_error err;
  const int64_t L = 600;
  hoct_xpolygon *c = calloc(320, sizeof *c);
  int n = 0;
  c[n++] = rect(0, 0, -1, 0, L, 0, L);
  c[n++] = rect(0, L, 1, 0, L, 0, L);
  for (int64_t z = 0; z < L; z += 2) c[n++] = rect(1, 0, -1, z, z + 2, 0, L);
  c[n++] = rect(1, L, 1, 0, L, 0, L);
  c[n++] = rect(2, 0, -1, 0, L, 0, L);
  c[n++] = rect(2, L, 1, 0, L, 0, L);
  hoct_mesh_opts o;
  hoct_mesh_opts_init(&o);
  o.merge = 0;
  hoct_mesh *m = NULL;
  REQUIRE_OK(hoct_mesh_build(c, (size_t)n, NULL, 0, &o, &m, &err), err);
  hoct_mesh_stats st;
  REQUIRE_OK(hoct_mesh_check(m, &st, &err), err);
  CHECK(st.boundary_edges == 0 && st.nonmanifold_edges == 0 && st.orientation_ok);
  CHECK(st.euler == 2 && fabs(st.volume - 300.0 * 300 * 300) < 1e-6);
  size_t maxn = 0;
  for (size_t p = 0; p < m->npolys; p++)
    if (m->poly_off[p + 1] - m->poly_off[p] > maxn) maxn = m->poly_off[p + 1] - m->poly_off[p];
  CHECKF(maxn > 255, "largest polygon %zu", maxn);
  char path[1024];
  snprintf(path, sizeof path, "%s", hoct_test_path("big.ply"));
  hoct_mesh_write_opts wo = {HOCT_MESH_PLY, 1, 0};
  REQUIRE_OK(hoct_mesh_write(m, path, &wo, &err), err);
  rmesh r;
  CHECK(read_ply(path, &r));
  CHECK(r.nv == m->nverts && r.nf == m->npolys);
  for (size_t f = 0; f < r.nf && r.nf == m->npolys; f++) {
    size_t k = r.foff[f + 1] - r.foff[f];
    CHECK(k == m->poly_off[f + 1] - m->poly_off[f]);
    for (size_t i = 0; i < k; i++) CHECK(r.fidx[r.foff[f] + i] == m->poly_verts[m->poly_off[f] + i]);
  }
  rfree(&r);
  long np = 0, nc = 0;
  if (vtk_counts("vtkPLYReader", path, &np, &nc))
    CHECKF(np == (long)m->nverts && nc == (long)m->npolys, "vtkPLYReader: %ld %ld", np, nc);
  printf("a %zu-vertex polygon: written and read back\n", maxn);
  hoct_mesh_free(m);
  free(c);
}

int main(void) {
  hoct_error err;
  hoct_volume *vol = NULL;
  int64_t dims[3] = {30, 28, 26};
  REQUIRE_OK(hoct_phantom_sphere(dims, HOCT_INT16, 10.0, &vol, &err), err);
  /* anisotropic spacing, an origin, and D = diag(-1, 1, 1): determinant -1, so the writers
     must reverse the winding */
  double sp[3] = {0.5, 0.75, 2.0}, org[3] = {10, -20, 5};
  memcpy(vol->spacing, sp, sizeof sp);
  memcpy(vol->origin, org, sizeof org);
  memset(vol->direction, 0, sizeof vol->direction);
  vol->direction[0][0] = -1, vol->direction[1][1] = 1, vol->direction[2][2] = 1;
  vol->space = HOCT_SPACE_LPS;
  hoct_facets fl = {0};
  REQUIRE_OK(hoct_discmc_extract(vol, 1000.0, &fl, &err), err);
  hoct_xpolygon *in = calloc(fl.count, sizeof *in);
  for (size_t i = 0; i < fl.count; i++) {
    in[i].plane = fl.f[i].plane;
    in[i].n = 3;
    for (int k = 0; k < 3; k++)
      in[i].v[k] = hoct_xpoint_int(fl.f[i].v[k][0], fl.f[i].v[k][1], fl.f[i].v[k][2]);
  }
  hoct_mesh_opts o;
  hoct_mesh_opts_init(&o);
  o.vol = vol;
  o.normals = 1;
  hoct_mesh *m = NULL;
  REQUIRE_OK(hoct_mesh_build(in, fl.count, NULL, 0, &o, &m, &err), err);
  hoct_mesh_stats st;
  REQUIRE_OK(hoct_mesh_check(m, &st, &err), err);
  CHECK(st.world_volume > 0 && fabs(st.world_volume - st.volume * 0.75) < 1e-6 * st.volume);
  /* normals point outward: away from the sphere's centre in world space */
  {
    double ci[3] = {(dims[0] - 1) / 2.0, (dims[1] - 1) / 2.0, (dims[2] - 1) / 2.0}, cw[3];
    hoct_volume_world(vol, ci, cw);
    size_t inward = 0;
    for (size_t v = 0; v < m->nverts; v++) {
      double w[3], d = 0;
      hoct_mesh_vertex_world(m, v, w);
      for (int k = 0; k < 3; k++) d += (w[k] - cw[k]) * m->normals[v][k];
      inward += d <= 0;
    }
    CHECKF(inward == 0, "%zu normals point inward", inward);
  }
  const char *ply = hoct_test_path("s.ply"), *plyp = hoct_test_path("sp.ply");
  char plyb[1024], plypb[1024], objb[1024], stlb[1024];
  snprintf(plyb, sizeof plyb, "%s", ply);
  snprintf(plypb, sizeof plypb, "%s", plyp);
  snprintf(objb, sizeof objb, "%s", hoct_test_path("s.obj"));
  snprintf(stlb, sizeof stlb, "%s", hoct_test_path("s.stl"));
  REQUIRE_OK(hoct_mesh_write(m, plyb, NULL, &err), err);
  hoct_mesh_write_opts wo = {HOCT_MESH_AUTO, 1, 0};
  REQUIRE_OK(hoct_mesh_write(m, plypb, &wo, &err), err);
  REQUIRE_OK(hoct_mesh_write(m, objb, NULL, &err), err);
  REQUIRE_OK(hoct_mesh_write(m, stlb, NULL, &err), err);
  rmesh r;
  CHECK(read_ply(plyb, &r));
  compare("PLY", m, &r, 0, st.world_volume);
  {
    size_t len;
    char *h = (char *)slurp(plyb, &len);
    CHECK(h && strstr(h, "comment hoct mesh: world coordinates, SPACE=LPS\n") != NULL);
    free(h);
    h = (char *)slurp(objb, &len);
    CHECK(h && strncmp(h, "# hoct mesh: world coordinates, SPACE=LPS\n", 42) == 0);
    free(h);
  }
  /* the file's normals are the mesh's */
  if (r.nv == m->nverts) {
    double md = 0;
    for (size_t v = 0; v < r.nv; v++)
      for (int k = 0; k < 3; k++) md = fmax(md, fabs(r.nrm[3 * v + k] - m->normals[v][k]));
    CHECKF(md == 0, "PLY normals differ by %g", md);
  }
  rfree(&r);
  CHECK(read_ply(plypb, &r));
  compare("PLY polygons", m, &r, 1, st.world_volume);
  rfree(&r);
  CHECK(read_obj(objb, &r));
  compare("OBJ", m, &r, 0, st.world_volume);
  rfree(&r);
  {
    size_t len;
    unsigned char *b = slurp(stlb, &len);
    CHECK(b && len == 84 + 50 * m->ntris && rd_u32(b + 80) == m->ntris);
    CHECK(b && strncmp((char *)b, "solid", 5) != 0);
    CHECK(b && memchr(b, 0, 80) && strstr((char *)b, "SPACE=LPS") != NULL); /* 3D Slicer's tag */
    if (b && len == 84 + 50 * m->ntris) {
      float *soup = malloc(9 * m->ntris * sizeof(float));
      double maxd = 0;
      for (size_t t = 0; t < m->ntris; t++)
        for (int k = 0; k < 3; k++) {
          double w[3];
          hoct_mesh_vertex_world(m, m->tris[t][2 - k], w);
          for (int c = 0; c < 3; c++) {
            soup[9 * t + 3 * k + c] = rd_f32(b + 84 + 50 * t + 12 + 12 * k + 4 * c);
            maxd = fmax(maxd, fabs(soup[9 * t + 3 * k + c] - w[c]));
          }
        }
      CHECKF(maxd < 1e-4, "STL coordinates differ by %g", maxd);
      double v = soup_volume(soup, m->ntris);
      CHECKF(fabs(v - st.world_volume) < 1e-4 * st.world_volume, "STL volume %g vs %g", v,
             st.world_volume);
      free(soup);
    }
    free(b);
  }
  /* VTK's readers */
  long np = 0, nc = 0;
  if (vtk_counts("vtkPLYReader", plyb, &np, &nc)) {
    CHECKF(np == (long)m->nverts && nc == (long)m->ntris, "vtkPLYReader: %ld points %ld cells",
           np, nc);
    CHECK(vtk_counts("vtkPLYReader", plypb, &np, &nc) && nc == (long)m->npolys);
    CHECK(vtk_counts("vtkOBJReader", objb, &np, &nc) && np == (long)m->nverts &&
          nc == (long)m->ntris);
    CHECK(vtk_counts("vtkSTLReader", stlb, &np, &nc) && np == (long)m->nverts &&
          nc == (long)m->ntris);
    printf("VTK readers: %ld points, %ld triangles, %zu polygons: same as written\n", np, nc,
           m->npolys);
  } else {
    const char *req = getenv("HOCT_REQUIRE_DATA");
    if (req && strcmp(req, "1") == 0) {
      fprintf(stderr, "python3 with vtk is required (HOCT_REQUIRE_DATA=1)\n");
      hoct_test_failures++;
    } else {
      printf("skipping the VTK reader checks: no python3 with vtk\n");
    }
  }
  vtk_wide(m);
  /* failures: a missing folder; an existing file stays as it was */
  char bad[1100];
  snprintf(bad, sizeof bad, "%s/missing/x.ply", hoct_test_tmpdir());
  CHECK(hoct_mesh_write(m, bad, NULL, &err) == HOCT_ERR_IO);
  CHECKF(strstr(err.msg, bad) != NULL, "message does not name the file: %s", err.msg);
  struct stat sb;
  CHECK(stat(bad, &sb) != 0);
  {
    /* a target that cannot be replaced (a folder): the write fails, leaves no temporary */
    char dir[1100], tgt[1200], cmd[2600];
    snprintf(dir, sizeof dir, "%s/busy", hoct_test_tmpdir());
    mkdir(dir, 0755);
    snprintf(tgt, sizeof tgt, "%s/x.ply", dir);
    mkdir(tgt, 0755);
    CHECK(hoct_mesh_write(m, tgt, NULL, &err) != HOCT_OK);
    CHECKF(strstr(err.msg, tgt) != NULL, "message does not name the file: %s", err.msg);
    CHECK(stat(tgt, &sb) == 0 && S_ISDIR(sb.st_mode));
    snprintf(cmd, sizeof cmd, "test \"$(ls -A '%s')\" = x.ply", dir);
    CHECKF(hoct_test_system(cmd) == 0, "a temporary file was left in %s", dir);
  }
  if (geteuid() != 0) {
    char ro[1100], tgt[1200];
    snprintf(ro, sizeof ro, "%s/ro", hoct_test_tmpdir());
    mkdir(ro, 0755);
    snprintf(tgt, sizeof tgt, "%s/old.stl", ro);
    FILE *f = fopen(tgt, "wb");
    fputs("old", f);
    fclose(f);
    chmod(ro, 0555);
    CHECK(hoct_mesh_write(m, tgt, NULL, &err) == HOCT_ERR_IO);
    CHECK(strstr(err.msg, tgt) != NULL);
    size_t len;
    unsigned char *b = slurp(tgt, &len);
    CHECK(b && len == 3 && memcmp(b, "old", 3) == 0);
    free(b);
    chmod(ro, 0755);
  }
  hoct_mesh_free(m);
  free(in);
  hoct_facets_free(&fl);
  hoct_volume_free(vol);
  big_polygon_file();
  return hoct_test_done("test_mesh_files");
}
