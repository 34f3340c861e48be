/* The bricks as a VTK XML multiblock: DIR/cut.vtm listing one ImageData (.vti) per brick, in
 * world coordinates, with the node as FieldData and the texels as raw appended PointData
 * (VTK's XML file formats: ImageData and vtkMultiBlockDataSet). */
#include <stdio.h>
#include <string.h>
#include "cut/cut_internal.h"
#include "util/util.h"

typedef struct vtk_job {
  const hoct_cut *cut;
  const hoct_bricks *b;
} vtk_job;

static const char *vtk_type(hoct_type t) {
  switch (t) {
  case HOCT_UINT8: return "UInt8";
  case HOCT_INT8: return "Int8";
  case HOCT_UINT16: return "UInt16";
  case HOCT_INT16: return "Int16";
  case HOCT_INT32: return "Int32";
  case HOCT_FLOAT32: return "Float32";
  }
  return NULL;
}

/* the samples and the headers are written as the host holds them, and declared so */
static const char *byte_order(void) {
  const uint16_t one = 1;
  unsigned char c;
  memcpy(&c, &one, 1);
  return c ? "LittleEndian" : "BigEndian";
}

/* one tuple of n components */
static void field_ints(FILE *fp, const char *name, const int64_t *v, int n) {
  fprintf(fp, "      <DataArray type=\"Int64\" Name=\"%s\" NumberOfComponents=\"%d\" "
              "NumberOfTuples=\"1\" format=\"ascii\">", name, n);
  for (int q = 0; q < n; q++) fprintf(fp, "%s%lld", q ? " " : "", (long long)v[q]);
  fputs("</DataArray>\n", fp);
}

static void field_double(FILE *fp, const char *name, double v) {
  fprintf(fp, "      <DataArray type=\"Float64\" Name=\"%s\" NumberOfTuples=\"1\" "
              "format=\"ascii\">%.17g</DataArray>\n", name, v);
}

static hoct_status write_vti(const void *ctx, const char *dir, int64_t q, hoct_error *err) {
  const vtk_job *job = ctx;
  const hoct_cut *cut = job->cut;
  const hoct_cut_node *n = &cut->nodes[q];
  const hoct_volume *v = job->b->brick[q];
  const int64_t bd = cut->border;
  const char *type = vtk_type(v->type);
  if (!type)
    return hoct_fail(err, HOCT_ERR_ARG, "brick %lld: no VTK type for its samples", (long long)q);
  char path[4200];
  snprintf(path, sizeof path, "%s/brick_%06lld.vti", dir, (long long)q);
  /* the extent runs from -border: point (0, 0, 0) is the node box's low corner, at Origin
   * (the same sum as hoct_volume_world over the volume's geometry) */
  double org[3];
  for (int r = 0; r < 3; r++) {
    org[r] = cut->volume.origin[r];
    for (int c = 0; c < 3; c++)
      org[r] += cut->volume.direction[r][c] * (double)n->box[c] * cut->volume.spacing[c];
  }
  util_atomic a;
  hoct_status st = util_atomic_open(&a, path, err);
  if (st) return st;
  FILE *fp = a.fp;
  fprintf(fp, "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" "
              "byte_order=\"%s\" header_type=\"UInt64\">\n", byte_order());
  char ext[200];
  snprintf(ext, sizeof ext, "%lld %lld %lld %lld %lld %lld", (long long)-bd,
           (long long)(n->texels[0] - 1 - bd), (long long)-bd, (long long)(n->texels[1] - 1 - bd),
           (long long)-bd, (long long)(n->texels[2] - 1 - bd));
  fprintf(fp, "  <ImageData WholeExtent=\"%s\" Origin=\"%.17g %.17g %.17g\" "
              "Spacing=\"%.17g %.17g %.17g\" Direction=\"", ext, org[0], org[1], org[2],
          v->spacing[0], v->spacing[1], v->spacing[2]);
  for (int r = 0; r < 9; r++)
    fprintf(fp, "%s%.17g", r ? " " : "", cut->volume.direction[r / 3][r % 3]);
  fputs("\">\n    <FieldData>\n", fp);
  const int64_t node = q, level = n->level, p = n->p, ijk[3] = {n->i, n->j, n->k};
  field_ints(fp, "node", &node, 1);
  field_ints(fp, "level", &level, 1);
  field_ints(fp, "ijk", ijk, 3);
  field_ints(fp, "p", &p, 1);
  field_ints(fp, "stride", &n->stride, 1);
  field_ints(fp, "box", n->box, 6);
  field_double(fp, "error", n->error);
  field_double(fp, "imp", n->imp);
  field_double(fp, "tolerated", n->tolerated);
  field_double(fp, "seam", job->b->seam[q]);
  static const char *const names[3] = {"sample_i", "sample_j", "sample_k"};
  for (int ax = 0; ax < 3; ax++) {
    fprintf(fp, "      <DataArray type=\"Int64\" Name=\"%s\" NumberOfTuples=\"%lld\" "
                "format=\"ascii\">", names[ax], (long long)n->texels[ax]);
    for (int64_t t = 0; t < n->texels[ax]; t++)
      fprintf(fp, "%s%lld", t ? " " : "",
              (long long)hoct_cut_texel_position(n, cut->border, cut->volume.dims, ax, t));
    fputs("</DataArray>\n", fp);
  }
  fprintf(fp, "    </FieldData>\n    <Piece Extent=\"%s\">\n"
              "      <PointData Scalars=\"samples\">\n"
              "        <DataArray type=\"%s\" Name=\"samples\" format=\"appended\" offset=\"0\"/>\n"
              "      </PointData>\n      <CellData>\n      </CellData>\n    </Piece>\n"
              "  </ImageData>\n  <AppendedData encoding=\"raw\">\n   _", ext, type);
  uint64_t bytes = (uint64_t)hoct_volume_count(v) * hoct_type_size(v->type);
  if (ferror(fp)) st = hoct_fail(err, HOCT_ERR_IO, "%s: write failed", path);
  if (!st) st = util_atomic_write(&a, &bytes, sizeof bytes, err);
  if (!st) st = util_atomic_write(&a, v->data, (size_t)bytes, err);
  if (!st) {
    fputs("\n  </AppendedData>\n</VTKFile>\n", fp);
    if (ferror(fp)) st = hoct_fail(err, HOCT_ERR_IO, "%s: write failed", path);
  }
  if (st) {
    util_atomic_abort(&a);
    return st;
  }
  return util_atomic_commit(&a, err);
}

static hoct_status write_vtm(const void *ctx, const char *dir, hoct_error *err) {
  const vtk_job *job = ctx;
  char path[4200];
  snprintf(path, sizeof path, "%s/cut.vtm", dir);
  util_atomic a;
  hoct_status st = util_atomic_open(&a, path, err);
  if (st) return st;
  FILE *fp = a.fp;
  fprintf(fp, "<?xml version=\"1.0\"?>\n<VTKFile type=\"vtkMultiBlockDataSet\" version=\"1.0\" "
              "byte_order=\"%s\" header_type=\"UInt64\">\n  <vtkMultiBlockDataSet>\n",
          byte_order());
  for (int64_t q = 0; q < job->cut->count; q++) {
    const hoct_cut_node *n = &job->cut->nodes[q];
    fprintf(fp, "    <DataSet index=\"%lld\" name=\"brick_%06lld level %d p %d\" "
                "file=\"brick_%06lld.vti\"/>\n", (long long)q, (long long)q, n->level, n->p,
            (long long)q);
  }
  fputs("  </vtkMultiBlockDataSet>\n</VTKFile>\n", fp);
  if (ferror(fp)) {
    util_atomic_abort(&a);
    return hoct_fail(err, HOCT_ERR_IO, "%s: write failed", path);
  }
  return util_atomic_commit(&a, err);
}

hoct_status hoct_bricks_write_vtk(const hoct_cut *cut, const hoct_bricks *b, const char *dir,
                                  hoct_error *err) {
  if (!cut || !b || b->count != cut->count)
    return hoct_fail(err, HOCT_ERR_ARG, "%s: the bricks are not the cut's (%lld bricks, %lld "
                     "nodes)", dir ? dir : "(no folder)", b ? (long long)b->count : 0LL,
                     cut ? (long long)cut->count : 0LL);
  vtk_job job = {cut, b};
  return cut_write_folder(dir, b->count, write_vti, &job, write_vtm, err);
}
