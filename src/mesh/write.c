/* Mesh files: binary little-endian PLY, OBJ, binary STL, VTK legacy and XML polydata, in
 * world coordinates, written atomically through src/util (temporary file, fsync, rename). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "mesh/mesh_internal.h"
#include "util/alloc.h"
#include "util/util.h"

typedef struct wbuf {
  util_atomic *a;
  unsigned char *b;
  size_t n, cap;
  hoct_status st;
  hoct_error *err;
} wbuf;

static void wflush(wbuf *w) {
  if (w->st == HOCT_OK && w->n) w->st = util_atomic_write(w->a, w->b, w->n, w->err);
  w->n = 0;
}
static void wput(wbuf *w, const void *p, size_t n) {
  if (w->n + n > w->cap) wflush(w);
  if (n > w->cap) {
    if (w->st == HOCT_OK) w->st = util_atomic_write(w->a, p, n, w->err);
    return;
  }
  memcpy(w->b + w->n, p, n);
  w->n += n;
}
static void wprintf_(wbuf *w, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
#include <stdarg.h>
static void wprintf_(wbuf *w, const char *fmt, ...) {
  char tmp[512];
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(tmp, sizeof tmp, fmt, ap);
  va_end(ap);
  if (n > 0) wput(w, tmp, (size_t)n < sizeof tmp ? (size_t)n : sizeof tmp - 1);
}
static void put_f32(wbuf *w, float f) {
  uint32_t u;
  memcpy(&u, &f, 4);
  unsigned char b[4] = {(unsigned char)u, (unsigned char)(u >> 8), (unsigned char)(u >> 16),
                        (unsigned char)(u >> 24)};
  wput(w, b, 4);
}
static void put_u32(wbuf *w, uint32_t u) {
  unsigned char b[4] = {(unsigned char)u, (unsigned char)(u >> 8), (unsigned char)(u >> 16),
                        (unsigned char)(u >> 24)};
  wput(w, b, 4);
}

static void put_f32_be(wbuf *w, float f) {
  uint32_t u;
  memcpy(&u, &f, 4);
  unsigned char b[4] = {(unsigned char)(u >> 24), (unsigned char)(u >> 16),
                        (unsigned char)(u >> 8), (unsigned char)u};
  wput(w, b, 4);
}
static void put_u32_be(wbuf *w, uint32_t u) {
  unsigned char b[4] = {(unsigned char)(u >> 24), (unsigned char)(u >> 16),
                        (unsigned char)(u >> 8), (unsigned char)u};
  wput(w, b, 4);
}
static void put_u64(wbuf *w, uint64_t u) {
  put_u32(w, (uint32_t)u);
  put_u32(w, (uint32_t)(u >> 32));
}
static void put_u64_be(wbuf *w, uint64_t u) {
  put_u32_be(w, (uint32_t)(u >> 32));
  put_u32_be(w, (uint32_t)u);
}

static int strcasecmp_ascii(const char *a, const char *b) {
  for (;; a++, b++) {
    int x = (unsigned char)*a, y = (unsigned char)*b;
    if (x >= 'A' && x <= 'Z') x += 32;
    if (y >= 'A' && y <= 'Z') y += 32;
    if (x != y || !x) return x - y;
  }
}

static const char *const format_names[] = {NULL, "ply", "obj", "stl", "vtk", "vtp"};

hoct_mesh_format hoct_mesh_format_from_name(const char *path) {
  size_t n = path ? strlen(path) : 0;
  const char *ext = n >= 4 ? path + n - 4 : "";
  if (ext[0] != '.') return HOCT_MESH_AUTO;
  for (int f = 1; f <= HOCT_MESH_VTP; f++)
    if (strcasecmp_ascii(ext + 1, format_names[f]) == 0) return (hoct_mesh_format)f;
  return HOCT_MESH_AUTO;
}

const char *hoct_mesh_format_name(hoct_mesh_format f) {
  return f >= HOCT_MESH_PLY && f <= HOCT_MESH_VTP ? format_names[f] : NULL;
}

/* 1 when the last component of the path has an extension (a dot not at its start). */
static int has_extension(const char *path) {
  const char *base = strrchr(path, '/');
  base = base ? base + 1 : path;
  const char *dot = strrchr(base, '.');
  return dot && dot != base;
}

/* The face f's vertex count and indices (triangles or polygons). */
static size_t face_of(const hoct_mesh *m, int polys, size_t f, const uint32_t **idx) {
  if (!polys) {
    *idx = m->tris[f];
    return 3;
  }
  *idx = m->poly_verts + m->poly_off[f];
  return m->poly_off[f + 1] - m->poly_off[f];
}

/* The corners of all faces written: the length of a VTK connectivity array. */
static size_t face_corners(const hoct_mesh *m, int polys) {
  size_t nf = polys ? m->npolys : m->ntris, total = 0;
  for (size_t f = 0; f < nf; f++) {
    const uint32_t *idx;
    total += face_of(m, polys, f, &idx);
  }
  return total;
}

int mesh_vtk_wide(hoct_mesh_format fmt, uint64_t nfaces, uint64_t ncorners) {
  uint64_t top = fmt == HOCT_MESH_VTK ? nfaces + ncorners : ncorners;
  return top > INT32_MAX;
}

/* VTK legacy POLYDATA, binary (big-endian by the format's rule): version 4.2 (a count before
 * each face's indices, 32-bit) while its size fits an int32, else version 5.1 (separate
 * OFFSETS and CONNECTIVITY arrays of vtktypeint64, which VTK reads since 9.0). */
static void write_vtk(wbuf *w, const hoct_mesh *m, int polys, int normals, int flip,
                      const char *space, int wide) {
  size_t nf = polys ? m->npolys : m->ntris, total = face_corners(m, polys);
  wide = wide || mesh_vtk_wide(HOCT_MESH_VTK, nf, total);
  wprintf_(w, "# vtk DataFile Version %s\nhoct mesh: world coordinates, %s\nBINARY\n"
              "DATASET POLYDATA\nPOINTS %zu float\n", wide ? "5.1" : "4.2", space, m->nverts);
  for (size_t v = 0; v < m->nverts; v++) {
    double p[3];
    hoct_mesh_vertex_world(m, v, p);
    for (int k = 0; k < 3; k++) put_f32_be(w, (float)p[k]);
  }
  if (wide) {
    wprintf_(w, "\nPOLYGONS %zu %zu\nOFFSETS vtktypeint64\n", nf + 1, total);
    uint64_t end = 0;
    put_u64_be(w, 0);
    for (size_t f = 0; f < nf; f++) {
      const uint32_t *idx;
      end += face_of(m, polys, f, &idx);
      put_u64_be(w, end);
    }
    wprintf_(w, "\nCONNECTIVITY vtktypeint64\n");
  } else {
    wprintf_(w, "\nPOLYGONS %zu %zu\n", nf, nf + total);
  }
  for (size_t f = 0; f < nf; f++) {
    const uint32_t *idx;
    size_t n = face_of(m, polys, f, &idx);
    if (!wide) put_u32_be(w, (uint32_t)n);
    for (size_t i = 0; i < n; i++) {
      uint32_t id = idx[flip ? n - 1 - i : i];
      if (wide) put_u64_be(w, id);
      else put_u32_be(w, id);
    }
  }
  wput(w, "\n", 1);
  if (normals) {
    wprintf_(w, "POINT_DATA %zu\nNORMALS Normals float\n", m->nverts);
    for (size_t v = 0; v < m->nverts; v++)
      for (int k = 0; k < 3; k++) put_f32_be(w, m->normals[v][k]);
    wput(w, "\n", 1);
  }
}

/* VTK XML PolyData with the arrays appended raw (UInt64 size headers, little-endian); the
 * connectivity and offsets are Int32 while every offset fits one, else Int64. */
static void write_vtp(wbuf *w, const hoct_mesh *m, int polys, int normals, int flip,
                      const char *space, int wide) {
  size_t nf = polys ? m->npolys : m->ntris, total = face_corners(m, polys);
  wide = wide || mesh_vtk_wide(HOCT_MESH_VTP, nf, total);
  const char *itype = wide ? "Int64" : "Int32";
  uint64_t isz = wide ? 8 : 4;
  uint64_t pts = 12 * (uint64_t)m->nverts, con = isz * (uint64_t)total, off = isz * (uint64_t)nf;
  uint64_t o_pts = 0, o_nrm = o_pts + 8 + pts, o_con = o_nrm + (normals ? 8 + pts : 0);
  uint64_t o_off = o_con + 8 + con;
  wprintf_(w, "<?xml version=\"1.0\"?>\n<!-- hoct mesh: world coordinates, %s -->\n"
              "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
              "header_type=\"UInt64\">\n  <PolyData>\n", space);
  wprintf_(w, "    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"0\" NumberOfLines=\"0\" "
              "NumberOfStrips=\"0\" NumberOfPolys=\"%zu\">\n", m->nverts, nf);
  if (normals)
    wprintf_(w, "      <PointData Normals=\"Normals\">\n        <DataArray type=\"Float32\" "
                "Name=\"Normals\" NumberOfComponents=\"3\" format=\"appended\" "
                "offset=\"%llu\"/>\n      </PointData>\n", (unsigned long long)o_nrm);
  wprintf_(w, "      <Points>\n        <DataArray type=\"Float32\" Name=\"Points\" "
              "NumberOfComponents=\"3\" format=\"appended\" offset=\"%llu\"/>\n"
              "      </Points>\n", (unsigned long long)o_pts);
  wprintf_(w, "      <Polys>\n        <DataArray type=\"%s\" Name=\"connectivity\" "
              "format=\"appended\" offset=\"%llu\"/>\n", itype, (unsigned long long)o_con);
  wprintf_(w, "        <DataArray type=\"%s\" Name=\"offsets\" format=\"appended\" "
              "offset=\"%llu\"/>\n      </Polys>\n", itype, (unsigned long long)o_off);
  wprintf_(w, "    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _");
  put_u64(w, pts);
  for (size_t v = 0; v < m->nverts; v++) {
    double p[3];
    hoct_mesh_vertex_world(m, v, p);
    for (int k = 0; k < 3; k++) put_f32(w, (float)p[k]);
  }
  if (normals) {
    put_u64(w, pts);
    for (size_t v = 0; v < m->nverts; v++)
      for (int k = 0; k < 3; k++) put_f32(w, m->normals[v][k]);
  }
  put_u64(w, con);
  for (size_t f = 0; f < nf; f++) {
    const uint32_t *idx;
    size_t n = face_of(m, polys, f, &idx);
    for (size_t i = 0; i < n; i++) {
      uint32_t id = idx[flip ? n - 1 - i : i];
      if (wide) put_u64(w, id);
      else put_u32(w, id);
    }
  }
  put_u64(w, off);
  uint64_t end = 0;
  for (size_t f = 0; f < nf; f++) {
    const uint32_t *idx;
    end += face_of(m, polys, f, &idx);
    if (wide) put_u64(w, end);
    else put_u32(w, (uint32_t)end);
  }
  wprintf_(w, "\n  </AppendedData>\n</VTKFile>\n");
}

static void face_normal(const double P[3][3], float n[3]) {
  double e[3], f[3], c[3];
  for (int k = 0; k < 3; k++) e[k] = P[1][k] - P[0][k], f[k] = P[2][k] - P[0][k];
  c[0] = e[1] * f[2] - e[2] * f[1];
  c[1] = e[2] * f[0] - e[0] * f[2];
  c[2] = e[0] * f[1] - e[1] * f[0];
  double l = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  for (int k = 0; k < 3; k++) n[k] = l > 0 ? (float)(c[k] / l) : 0.0f;
}

hoct_status hoct_mesh_write(const hoct_mesh *m, const char *path,
                            const hoct_mesh_write_opts *opts, hoct_error *err) {
  return mesh_write(m, path, opts, 0, err);
}

hoct_status mesh_write(const hoct_mesh *m, const char *path, const hoct_mesh_write_opts *opts,
                       int wide, hoct_error *err) {
  hoct_mesh_write_opts o;
  if (opts) o = *opts;
  else memset(&o, 0, sizeof o);
  hoct_mesh_format fmt = o.format ? o.format : hoct_mesh_format_from_name(path);
  if (!fmt && has_extension(path))
    return hoct_fail(err, HOCT_ERR_ARG, "%s: unknown mesh file extension (want .ply, .obj, "
                     ".stl, .vtk or .vtp)", path);
  if (!fmt) fmt = HOCT_MESH_PLY; /* no extension: a device, standard output */
  if (!hoct_mesh_format_name(fmt))
    return hoct_fail(err, HOCT_ERR_ARG, "%s: unknown mesh format %d", path, (int)fmt);
  if (o.polygons && fmt == HOCT_MESH_STL)
    return hoct_fail(err, HOCT_ERR_ARG, "%s: STL holds triangles only, not polygons", path);
  /* PLY and OBJ indices are int, STL's triangle count uint32; the VTK cell arrays widen to
   * 64 bits where their offsets need it */
  if (m->nverts > INT32_MAX || m->ntris > UINT32_MAX)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "%s: mesh too large (%zu vertices, %zu "
                     "triangles; at most %d and %u)", path, m->nverts, m->ntris, INT32_MAX,
                     UINT32_MAX);
  int normals = m->normals && !o.no_normals && fmt != HOCT_MESH_STL;
  int polys = o.polygons && fmt != HOCT_MESH_STL;
  double M[3][3];
  int flip = mesh_matrix(m, M) < 0;
  /* 3D Slicer takes the frame from a SPACE=RAS / SPACE=LPS tag in the header and assumes LPS
   * without one: known spaces are tagged, an unknown one is said in words */
  const char *space = m->space == HOCT_SPACE_LPS   ? "SPACE=LPS"
                      : m->space == HOCT_SPACE_RAS ? "SPACE=RAS"
                                                   : "space unknown (no SPACE tag)";
  static const char coords[] = "coordinates: world = origin + D * (index o spacing), the "
                               "volume's own frame and units (mm for scans)";
  util_atomic a;
  hoct_status st = util_atomic_open(&a, path, err);
  if (st != HOCT_OK) return st;
  wbuf w = {&a, util_malloc(1 << 20), 0, 1 << 20, HOCT_OK, err};
  if (!w.b) {
    util_atomic_abort(&a);
    return hoct_fail(err, HOCT_ERR_NOMEM, "%s: out of memory", path);
  }
  size_t nf = polys ? m->npolys : m->ntris;
  if (fmt == HOCT_MESH_PLY) {
    wprintf_(&w, "ply\nformat binary_little_endian 1.0\n");
    wprintf_(&w, "comment hoct mesh: world coordinates, %s\n", space);
    wprintf_(&w, "comment %s\n", coords);
    wprintf_(&w, "element vertex %zu\nproperty float x\nproperty float y\nproperty float z\n",
             m->nverts);
    if (normals) wprintf_(&w, "property float nx\nproperty float ny\nproperty float nz\n");
    /* polygons: a uint count whatever their size (merged ones pass 255 vertices on scans);
     * triangles: the customary uchar */
    wprintf_(&w, "element face %zu\nproperty list %s int vertex_indices\nend_header\n", nf,
             polys ? "uint" : "uchar");
    for (size_t v = 0; v < m->nverts; v++) {
      double p[3];
      hoct_mesh_vertex_world(m, v, p);
      for (int k = 0; k < 3; k++) put_f32(&w, (float)p[k]);
      if (normals)
        for (int k = 0; k < 3; k++) put_f32(&w, m->normals[v][k]);
    }
    for (size_t f = 0; f < nf; f++) {
      const uint32_t *idx = polys ? m->poly_verts + m->poly_off[f] : m->tris[f];
      size_t n = polys ? m->poly_off[f + 1] - m->poly_off[f] : 3;
      if (!polys) {
        unsigned char c = (unsigned char)n;
        wput(&w, &c, 1);
      } else {
        put_u32(&w, (uint32_t)n);
      }
      for (size_t i = 0; i < n; i++) put_u32(&w, idx[flip ? n - 1 - i : i]);
    }
  } else if (fmt == HOCT_MESH_VTK) {
    write_vtk(&w, m, polys, normals, flip, space, wide);
  } else if (fmt == HOCT_MESH_VTP) {
    write_vtp(&w, m, polys, normals, flip, space, wide);
  } else if (fmt == HOCT_MESH_OBJ) {
    wprintf_(&w, "# hoct mesh: world coordinates, %s\n# %s\n", space, coords);
    wprintf_(&w, "# %zu vertices, %zu %s\n", m->nverts, nf, polys ? "polygons" : "triangles");
    for (size_t v = 0; v < m->nverts; v++) {
      double p[3];
      hoct_mesh_vertex_world(m, v, p);
      wprintf_(&w, "v %.9g %.9g %.9g\n", p[0], p[1], p[2]);
    }
    if (normals)
      for (size_t v = 0; v < m->nverts; v++)
        wprintf_(&w, "vn %.7g %.7g %.7g\n", m->normals[v][0], m->normals[v][1],
                 m->normals[v][2]);
    for (size_t f = 0; f < nf; f++) {
      const uint32_t *idx = polys ? m->poly_verts + m->poly_off[f] : m->tris[f];
      size_t n = polys ? m->poly_off[f + 1] - m->poly_off[f] : 3;
      wput(&w, "f", 1);
      for (size_t i = 0; i < n; i++) {
        unsigned long long id = (unsigned long long)idx[flip ? n - 1 - i : i] + 1;
        if (normals) wprintf_(&w, " %llu//%llu", id, id);
        else wprintf_(&w, " %llu", id);
      }
      wput(&w, "\n", 1);
    }
  } else {
    char hdr[80];
    memset(hdr, 0, sizeof hdr);
    /* an STL header must not start with "solid" (readers would take it for ASCII) */
    snprintf(hdr, sizeof hdr, "hoct mesh: binary STL, world coordinates, %s", space);
    wput(&w, hdr, 80);
    put_u32(&w, (uint32_t)m->ntris);
    for (size_t t = 0; t < m->ntris; t++) {
      double P[3][3];
      for (int k = 0; k < 3; k++) hoct_mesh_vertex_world(m, m->tris[t][flip ? 2 - k : k], P[k]);
      float n[3];
      face_normal(P, n);
      for (int k = 0; k < 3; k++) put_f32(&w, n[k]);
      for (int k = 0; k < 3; k++)
        for (int c = 0; c < 3; c++) put_f32(&w, (float)P[k][c]);
      unsigned char z[2] = {0, 0};
      wput(&w, z, 2);
    }
  }
  wflush(&w);
  free(w.b);
  if (w.st != HOCT_OK) {
    util_atomic_abort(&a);
    return w.st;
  }
  return util_atomic_commit(&a, err);
}
