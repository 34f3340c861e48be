/* The cut (and, when given, its bricks' seams and file names) as JSON. */
#define _XOPEN_SOURCE 700 /* realpath */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "hoct/cut.h"
#include "util/util.h"

static void jnum(FILE *fp, double v) {
  if (isfinite(v)) fprintf(fp, "%.17g", v);
  else fputs("null", fp);
}

/* a JSON string, escaped */
static void jstr(FILE *fp, const char *s) {
  fputc('"', fp);
  for (const unsigned char *c = (const unsigned char *)s; *c; c++) {
    if (*c == '"' || *c == '\\') fprintf(fp, "\\%c", *c);
    else if (*c < 0x20) fprintf(fp, "\\u%04x", *c);
    else fputc(*c, fp);
  }
  fputc('"', fp);
}

static void jvec(FILE *fp, const double *v, int n) {
  fputc('[', fp);
  for (int q = 0; q < n; q++) {
    if (q) fputs(", ", fp);
    jnum(fp, v[q]);
  }
  fputc(']', fp);
}

/* The folder dir as a path from the folder holding the JSON file json (both canonical, so
 * that "..", symbolic links and the current folder do not matter: the files can move
 * together); dir as given for a JSON on standard output or where either cannot be resolved. */
static void relative_to(const char *dir, const char *json, char *out, size_t n) {
  snprintf(out, n, "%s", dir);
  if (!strcmp(json, "-")) return;
  char a[PATH_MAX], b[PATH_MAX], jd[PATH_MAX];
  snprintf(jd, sizeof jd, "%s", json);
  char *slash = strrchr(jd, '/');
  if (!slash) snprintf(jd, sizeof jd, ".");
  else if (slash == jd) jd[1] = 0;
  else *slash = 0;
  if (!realpath(dir, a) || !realpath(jd, b)) return;
  size_t common = 0, la = strlen(a), lb = strlen(b);
  /* the longest shared prefix that ends at a component boundary in both */
  for (size_t q = 0; q <= la && q <= lb; q++) {
    int ea = q == la || a[q] == '/', eb = q == lb || b[q] == '/';
    if (ea && eb) common = q;
    if (q == la || q == lb || a[q] != b[q]) break;
  }
  size_t k = 0;
  out[0] = 0;
  for (size_t q = common; q < lb && lb > 1; q++) /* one ".." per component of b past it */
    if (b[q] == '/' && k + 4 < n) k += (size_t)snprintf(out + k, n - k, "%s..", k ? "/" : "");
  const char *rest = a + common;
  while (*rest == '/') rest++;
  if (*rest) snprintf(out + k, n - k, "%s%s", k ? "/" : "", rest);
  else if (!k) snprintf(out, n, ".");
}

void hoct_cut_json_opts_init(hoct_cut_json_opts *o) { memset(o, 0, sizeof *o); }

/* legacy: hoct_cut_write_json's behaviour, a "file" per node whenever there are bricks */
static hoct_status write_json(const hoct_cut *cut, const hoct_bricks *bricks,
                              const hoct_cut_json_opts *opts, int legacy, const char *path,
                              hoct_error *err) {
  hoct_cut_json_opts none;
  if (!opts) {
    hoct_cut_json_opts_init(&none);
    opts = &none;
  }
  util_atomic a;
  hoct_status st = util_atomic_open(&a, path, err);
  if (st) return st;
  FILE *fp = a.fp;
  fprintf(fp, "{\n  \"depth\": %d,\n  \"u_build\": ", cut->depth);
  jnum(fp, cut->u_build);
  fputs(",\n  \"u_focus\": ", fp);
  jnum(fp, cut->u_focus);
  fputs(",\n  \"u_context\": ", fp);
  jnum(fp, cut->u_context);
  fprintf(fp, ",\n  \"brick\": %d,\n  \"border\": %d,\n  \"min_cells\": %d,\n"
              "  \"budget_bytes\": %lld,\n  \"method\": \"%s\",\n", cut->brick, cut->border,
          cut->min_cells, (long long)cut->budget,
          !cut->budget ? "paper" : cut->method == HOCT_CUT_EXACT ? "exact" : "sweep");
  fputs("  \"focus\": ", fp);
  if (!cut->have_focus) {
    fputs("null", fp);
  } else {
    fputs("{", fp);
    if (cut->focus.has_box) {
      fputs("\"box_index\": [", fp);
      for (int q = 0; q < 6; q++) {
        if (q) fputs(", ", fp);
        jnum(fp, cut->focus.box[q]);
      }
      fputs("], \"falloff\": ", fp);
      jnum(fp, cut->focus.falloff);
      fputs(", ", fp);
    }
    if (cut->focus.has_range) {
      fputs("\"range\": [", fp);
      jnum(fp, cut->focus.lo);
      fputs(", ", fp);
      jnum(fp, cut->focus.hi);
      fputs("], ", fp);
    }
    fputs("\"floor\": ", fp);
    jnum(fp, cut->focus.floor);
    fputs("}", fp);
  }
  fprintf(fp, ",\n  \"note\": \"%s\",\n  \"nodes\": %lld,\n  \"texels\": %lld,\n"
              "  \"bytes\": %lld,\n  \"max_error\": ", cut->note, (long long)cut->count,
          (long long)cut->texels, (long long)cut->bytes);
  jnum(fp, cut->max_error);
  fputs(",\n  \"max_weighted_error\": ", fp);
  jnum(fp, cut->max_weighted);
  fprintf(fp, ",\n  \"over_tolerance\": %lld,\n", (long long)cut->over_tolerance);
  fprintf(fp, "  \"volume\": {\"dims\": [%lld, %lld, %lld], \"type\": \"%s\", \"spacing\": ",
          (long long)cut->volume.dims[0], (long long)cut->volume.dims[1],
          (long long)cut->volume.dims[2], hoct_type_name(cut->volume.type));
  jvec(fp, cut->volume.spacing, 3);
  fputs(", \"origin\": ", fp);
  jvec(fp, cut->volume.origin, 3);
  fputs(", \"direction\": [", fp);
  for (int r = 0; r < 3; r++) {
    if (r) fputs(", ", fp);
    jvec(fp, cut->volume.direction[r], 3);
  }
  fprintf(fp, "], \"space\": \"%s\"},\n", hoct_space_name(cut->volume.space));
  char rel[PATH_MAX + 64];
  if (opts->bricks_dir) {
    relative_to(opts->bricks_dir, path, rel, sizeof rel);
    fputs("  \"bricks_dir\": ", fp);
    jstr(fp, rel);
    fputs(",\n", fp);
  }
  if (opts->vtk_dir) {
    relative_to(opts->vtk_dir, path, rel, sizeof rel);
    size_t k = strlen(rel);
    snprintf(rel + k, sizeof rel - k, "/cut.vtm");
    fputs("  \"vtk\": ", fp);
    jstr(fp, rel);
    fputs(",\n", fp);
  }
  if (bricks) {
    double ms = 0;
    for (int64_t q = 0; q < bricks->count; q++)
      if (bricks->seam[q] > ms) ms = bricks->seam[q];
    fprintf(fp, "  \"seam_texels\": %lld,\n  \"max_seam\": ", (long long)bricks->seam_texels);
    jnum(fp, ms);
    fputs(",\n", fp);
  }
  fputs("  \"cut\": [", fp);
  for (int64_t q = 0; q < cut->count; q++) {
    const hoct_cut_node *n = &cut->nodes[q];
    fprintf(fp, "%s\n    {\"level\": %d, \"i\": %lld, \"j\": %lld, \"k\": %lld, \"p\": %d, "
                "\"box\": [%lld, %lld, %lld, %lld, %lld, %lld], \"stride\": %lld, "
                "\"texels\": [%lld, %lld, %lld], \"bytes\": %lld, \"imp\": ",
            q ? "," : "", n->level, (long long)n->i, (long long)n->j, (long long)n->k, n->p,
            (long long)n->box[0], (long long)n->box[1], (long long)n->box[2],
            (long long)n->box[3], (long long)n->box[4], (long long)n->box[5],
            (long long)n->stride, (long long)n->texels[0], (long long)n->texels[1],
            (long long)n->texels[2], (long long)n->bytes);
    jnum(fp, n->imp);
    fputs(", \"error\": ", fp);
    jnum(fp, n->error);
    fputs(", \"tolerated\": ", fp);
    jnum(fp, n->tolerated);
    /* the lattice in world coordinates: texel (0, 0, 0), borders included, and the steps */
    double idx0[3], w0[3] = {0, 0, 0}, sp[3];
    for (int ax = 0; ax < 3; ax++) {
      idx0[ax] = (double)(n->box[ax] - (int64_t)cut->border * n->stride);
      sp[ax] = cut->volume.spacing[ax] * (double)n->stride;
    }
    for (int r = 0; r < 3; r++) {
      w0[r] = cut->volume.origin[r];
      for (int ax = 0; ax < 3; ax++)
        w0[r] += cut->volume.direction[r][ax] * idx0[ax] * cut->volume.spacing[ax];
    }
    fputs(", \"origin\": ", fp);
    jvec(fp, w0, 3);
    fputs(", \"spacing\": ", fp);
    jvec(fp, sp, 3);
    if (bricks) {
      fputs(", \"seam\": ", fp);
      jnum(fp, bricks->seam[q]);
      if (legacy || opts->bricks_dir)
        fprintf(fp, ", \"file\": \"brick_%06lld.nrrd\"", (long long)q);
    }
    if (opts->vtk_dir) fprintf(fp, ", \"vtk_file\": \"brick_%06lld.vti\"", (long long)q);
    fputs("}", fp);
  }
  fputs("\n  ]\n}\n", fp);
  if (ferror(fp)) {
    util_atomic_abort(&a);
    return hoct_fail(err, HOCT_ERR_IO, "%s: write failed", path);
  }
  return util_atomic_commit(&a, err);
}

hoct_status hoct_cut_write_json(const hoct_cut *cut, const hoct_bricks *bricks,
                                const char *path, hoct_error *err) {
  return write_json(cut, bricks, NULL, 1, path, err);
}

hoct_status hoct_cut_write_json_opts(const hoct_cut *cut, const hoct_bricks *bricks,
                                     const hoct_cut_json_opts *opts, const char *path,
                                     hoct_error *err) {
  return write_json(cut, bricks, opts, 0, path, err);
}
