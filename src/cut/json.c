/* The cut (and, when given, its bricks' seams and file names) as JSON. */
#include <math.h>
#include <stdio.h>
#include "hoct/cut.h"
#include "util/util.h"

static void jnum(FILE *fp, double v) {
  if (isfinite(v)) fprintf(fp, "%.17g", v);
  else fputs("null", fp);
}

hoct_status hoct_cut_write_json(const hoct_cut *cut, const hoct_bricks *bricks,
                                const char *path, hoct_error *err) {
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
    if (bricks) {
      fputs(", \"seam\": ", fp);
      jnum(fp, bricks->seam[q]);
      fprintf(fp, ", \"file\": \"brick_%06lld.nrrd\"", (long long)q);
    }
    fputs("}", fp);
  }
  fputs("\n  ]\n}\n", fp);
  if (ferror(fp)) {
    util_atomic_abort(&a);
    return hoct_fail(err, HOCT_ERR_IO, "%s: write failed", path);
  }
  return util_atomic_commit(&a, err);
}
