/* hoct info: describe a volume (geometry, values, histogram) or a .hoct file (levels, nodes,
 * sizes, threshold). */
#include <math.h>
#include <string.h>
#include "cli.h"

static void help(FILE *fp) {
  fputs("Usage: hoct info FILE [--json] [raw options]\n"
        "\n"
        "Describes FILE. For a volume: dimensions, sample type, spacing, origin, direction\n"
        "matrix (columns are the index axes i, j, k), space (LPS, RAS or unknown), value\n"
        "range, mean, percentiles 1/50/99 and a compact histogram. For a .hoct file\n"
        "(recognised by its extension or its magic bytes): the same geometry, the tree depth,\n"
        "nodes and terminal nodes per level, stored corner samples, file size by section,\n"
        "ratio against the raw volume, bits per sample, the threshold u and its split into\n"
        "nodal and quantization parts, the share of samples decoded from terminal nodes\n"
        "above the leaves, and the stored surfaces (isovalue, mode, size). Size, ratio and\n"
        "bits per sample are the volume encoding's: surfaces are counted apart.\n"
        "\n"
        "Options:\n"
        "      --json                 machine-readable output on stdout\n"
        "  -h, --help                 this help\n"
        "\n" CLI_RAW_HELP
        "\n"
        "Examples:\n"
        "  hoct info tooth.nhdr\n"
        "  hoct info head.nii.gz --json\n"
        "  hoct info tooth.hoct\n"
        "  hoct info scan.raw --raw-dims 256,256,113 --raw-type uint16 --raw-spacing 1,1,2\n",
        fp);
}

/* World bounding box of the sample grid: min and max over the 8 corner samples. */
static void world_box(const int64_t dims[3], const double spacing[3], const double origin[3],
                      double dir[3][3], double lo[3], double hi[3]) {
  for (int r = 0; r < 3; r++) {
    lo[r] = INFINITY;
    hi[r] = -INFINITY;
  }
  for (int c = 0; c < 8; c++) {
    double idx[3] = {(c & 1) ? (double)(dims[0] - 1) : 0, (c & 2) ? (double)(dims[1] - 1) : 0,
                     (c & 4) ? (double)(dims[2] - 1) : 0};
    for (int r = 0; r < 3; r++) {
      double w = origin[r];
      for (int a = 0; a < 3; a++) w += dir[r][a] * idx[a] * spacing[a];
      if (w < lo[r]) lo[r] = w;
      if (w > hi[r]) hi[r] = w;
    }
  }
}

static void print_geometry(const int64_t dims[3], hoct_type type, const double spacing[3],
                           const double origin[3], double dir[3][3], hoct_space space) {
  char b[32];
  int64_t n = dims[0] * dims[1] * dims[2];
  printf("dims        %lld x %lld x %lld (%lld samples)\n", (long long)dims[0],
         (long long)dims[1], (long long)dims[2], (long long)n);
  printf("type        %s (%s raw)\n", hoct_type_name(type),
         cli_size(n * (int64_t)hoct_type_size(type), b));
  printf("spacing     %g %g %g\n", spacing[0], spacing[1], spacing[2]);
  printf("origin      %g %g %g\n", origin[0], origin[1], origin[2]);
  printf("direction   i (%g %g %g)  j (%g %g %g)  k (%g %g %g)\n", dir[0][0], dir[1][0],
         dir[2][0], dir[0][1], dir[1][1], dir[2][1], dir[0][2], dir[1][2], dir[2][2]);
  printf("space       %s\n", hoct_space_name(space));
  double lo[3], hi[3];
  world_box(dims, spacing, origin, dir, lo, hi);
  printf("world box   %g .. %g, %g .. %g, %g .. %g (sample centres, %s)\n", lo[0], hi[0], lo[1],
         hi[1], lo[2], hi[2], hoct_space_name(space));
}

static void json_geometry(cli_json *j, const int64_t dims[3], hoct_type type,
                          const double spacing[3], const double origin[3], double dir[3][3],
                          hoct_space space) {
  cli_json_row_begin(j, "dims");
  for (int a = 0; a < 3; a++) cli_json_int(j, NULL, dims[a]);
  cli_json_array_end(j);
  cli_json_int(j, "samples", dims[0] * dims[1] * dims[2]);
  cli_json_string(j, "type", hoct_type_name(type));
  cli_json_int(j, "raw_bytes", dims[0] * dims[1] * dims[2] * (int64_t)hoct_type_size(type));
  cli_json_row_begin(j, "spacing");
  for (int a = 0; a < 3; a++) cli_json_number(j, NULL, spacing[a]);
  cli_json_array_end(j);
  cli_json_row_begin(j, "origin");
  for (int a = 0; a < 3; a++) cli_json_number(j, NULL, origin[a]);
  cli_json_array_end(j);
  cli_json_array_begin(j, "direction"); /* rows; column c is the direction of index axis c */
  for (int r = 0; r < 3; r++) {
    cli_json_row_begin(j, NULL);
    for (int c = 0; c < 3; c++) cli_json_number(j, NULL, dir[r][c]);
    cli_json_array_end(j);
  }
  cli_json_array_end(j);
  cli_json_string(j, "space", hoct_space_name(space));
  double lo[3], hi[3];
  world_box(dims, spacing, origin, dir, lo, hi);
  cli_json_object_row_begin(j, "world_box");
  cli_json_row_begin(j, "min");
  for (int a = 0; a < 3; a++) cli_json_number(j, NULL, lo[a]);
  cli_json_array_end(j);
  cli_json_row_begin(j, "max");
  for (int a = 0; a < 3; a++) cli_json_number(j, NULL, hi[a]);
  cli_json_array_end(j);
  cli_json_object_end(j);
}

/* One character per bin, on a log scale so that small populations stay visible. */
static void sparkline(const int64_t *hist, int n, char *out) {
  static const char ramp[] = " .:-=+*#%@";
  int64_t top = 0;
  for (int b = 0; b < n; b++)
    if (hist[b] > top) top = hist[b];
  for (int b = 0; b < n; b++) {
    int lvl = 0;
    if (hist[b] > 0 && top > 0) {
      lvl = 1 + (int)(8.0 * log((double)hist[b]) / log((double)top + 1) + 0.5);
      if (lvl > 9) lvl = 9;
      if (lvl < 1) lvl = 1;
    }
    out[b] = ramp[lvl];
  }
  out[n] = '\0';
}

static int info_volume(const char *path, const cli_read *rd, int json) {
  hoct_volume *v;
  int rc = cli_read_volume(rd, path, &v);
  if (rc) return rc;
  cli_stats s;
  if (!cli_volume_stats(v, &s)) {
    hoct_volume_free(v);
    return cli_fail("out of memory for the histogram");
  }
  if (json) {
    cli_json j;
    cli_json_init(&j, stdout);
    cli_json_object_begin(&j, NULL);
    cli_json_string(&j, "file", path);
    cli_json_string(&j, "kind", "volume");
    json_geometry(&j, v->dims, v->type, v->spacing, v->origin, v->direction, v->space);
    cli_json_number(&j, "min", s.min);
    cli_json_number(&j, "max", s.max);
    cli_json_number(&j, "mean", s.mean);
    cli_json_number(&j, "stddev", s.stddev);
    cli_json_object_begin(&j, "percentiles");
    cli_json_number(&j, "p1", s.p1);
    cli_json_number(&j, "p50", s.p50);
    cli_json_number(&j, "p99", s.p99);
    cli_json_bool(&j, "exact", s.exact_percentiles);
    cli_json_object_end(&j);
    cli_json_object_begin(&j, "histogram");
    cli_json_number(&j, "lo", s.min);
    cli_json_number(&j, "hi", s.max);
    cli_json_row_begin(&j, "counts");
    for (int b = 0; b < CLI_HIST_BINS; b++) cli_json_int(&j, NULL, s.hist[b]);
    cli_json_array_end(&j);
    cli_json_object_end(&j);
    cli_json_object_end(&j);
    cli_json_finish(&j);
  } else {
    printf("file        %s\n", path);
    printf("kind        volume\n");
    print_geometry(v->dims, v->type, v->spacing, v->origin, v->direction, v->space);
    printf("range       %g .. %g\n", s.min, s.max);
    printf("mean        %.6g (standard deviation %.6g)\n", s.mean, s.stddev);
    printf("percentiles 1%% %g, 50%% %g, 99%% %g%s\n", s.p1, s.p50, s.p99,
           s.exact_percentiles ? "" : " (binned)");
    char line[CLI_HIST_BINS + 1];
    sparkline(s.hist, CLI_HIST_BINS, line);
    printf("histogram   [%s] %d bins over %g .. %g, log scale\n", line, CLI_HIST_BINS, s.min,
           s.max);
    int64_t n = hoct_volume_count(v);
    double w = (s.max - s.min) / CLI_HIST_BINS;
    for (int b = 0; b < CLI_HIST_BINS; b++) {
      if (!s.hist[b]) continue;
      printf("            %10.6g .. %-10.6g %6.2f%%\n", s.min + b * w,
             b == CLI_HIST_BINS - 1 ? s.max : s.min + (b + 1) * w,
             100.0 * (double)s.hist[b] / (double)n);
    }
  }
  hoct_volume_free(v);
  return CLI_OK;
}


static int info_hoct(const char *path, int json) {
  hoct_error err = {0};
  hoct_tree *t;
  /* the header, structure and chunk table only: nothing is decoded */
  if (hoct_tree_open(path, &t, &err) != HOCT_OK) return cli_fail_err(&err);
  hoct_tree_info in;
  memset(&in, 0, sizeof in);
  hoct_tree_get_info(t, &in);
  int depth = in.depth < 0 ? 0 : in.depth > 63 ? 63 : in.depth;
  hoct_hsurface_stored *surfs = NULL;
  int nsurf = 0;
  if (hoct_hsurface_list(path, &surfs, &nsurf, &err) != HOCT_OK) {
    hoct_tree_free(t);
    return cli_fail_err(&err);
  }
  int64_t n = in.dims[0] * in.dims[1] * in.dims[2];
  int64_t raw = n * (int64_t)hoct_type_size(in.type);
  /* the ratio is the volume encoding's, as the file was before any surface was added: the
   * surfaces' and unknown sections' bytes and their 32-byte table entries are apart (the
   * volume encoding is the 32-byte header and 4 sections) */
  int64_t extra_entries = in.section_bytes[0] - 32 - 4 * 32;
  if (extra_entries < 0) extra_entries = 0;
  int64_t vol_bytes =
      in.compressed_bytes - in.section_bytes[5] - in.section_bytes[6] - extra_entries;
  double ratio = vol_bytes > 0 ? (double)raw / (double)vol_bytes : 0;
  double bps = n > 0 ? 8.0 * (double)vol_bytes / (double)n : 0;
  double nonleaf = n > 0 ? (double)in.samples_from_nonleaf / (double)n : 0;
  if (json) {
    cli_json j;
    cli_json_init(&j, stdout);
    cli_json_object_begin(&j, NULL);
    cli_json_string(&j, "file", path);
    cli_json_string(&j, "kind", "hoct");
    json_geometry(&j, in.dims, in.type, in.spacing, in.origin, in.direction, in.space);
    cli_json_number(&j, "min", in.value_min);
    cli_json_number(&j, "max", in.value_max);
    cli_json_int(&j, "depth", in.depth);
    cli_json_number(&j, "u", in.u);
    cli_json_number(&j, "u_nodal", in.u_nodal);
    cli_json_number(&j, "u_quant", in.u_quant);
    cli_json_array_begin(&j, "levels");
    for (int l = 0; l <= depth; l++) {
      cli_json_object_row_begin(&j, NULL);
      cli_json_int(&j, "level", l);
      cli_json_int(&j, "nodes", in.nodes[l]);
      cli_json_int(&j, "terminal", in.terminal[l]);
      cli_json_object_end(&j);
    }
    cli_json_array_end(&j);
    cli_json_int(&j, "stored_samples", in.stored_samples);
    cli_json_int(&j, "samples_from_nonleaf", in.samples_from_nonleaf);
    cli_json_number(&j, "nonleaf_share", nonleaf);
    cli_json_int(&j, "compressed_bytes", in.compressed_bytes);
    cli_json_int(&j, "volume_bytes", vol_bytes);
    cli_json_object_begin(&j, "section_bytes");
    for (int i = 0; i < 8; i++)
      if (in.section_bytes[i] && hoct_tree_section_name(i)) cli_json_int(&j, hoct_tree_section_name(i), in.section_bytes[i]);
    cli_json_object_end(&j);
    cli_json_number(&j, "ratio", ratio);
    cli_json_number(&j, "bits_per_sample", bps);
    cli_json_int(&j, "metadata_bytes", in.metadata_bytes);
    cli_json_array_begin(&j, "surfaces");
    for (int i = 0; i < nsurf; i++) {
      cli_json_object_row_begin(&j, NULL);
      cli_json_number(&j, "iso", surfs[i].iso);
      cli_json_string(&j, "mode", surfs[i].mode == HOCT_SURFACE_ADAPTIVE ? "adaptive" : "full");
      cli_json_bool(&j, "merged", surfs[i].merged);
      cli_json_int(&j, "bytes", surfs[i].bytes);
      cli_json_int(&j, "body_bytes", surfs[i].body_bytes);
      cli_json_object_end(&j);
    }
    cli_json_array_end(&j);
    cli_json_object_end(&j);
    cli_json_finish(&j);
  } else {
    char b1[32], b2[32];
    printf("file        %s\n", path);
    printf("kind        hoct\n");
    print_geometry(in.dims, in.type, in.spacing, in.origin, in.direction, in.space);
    printf("range       %g .. %g (original)\n", in.value_min, in.value_max);
    printf("u           %g (nodal %g + quantization %g)\n", in.u, in.u_nodal, in.u_quant);
    printf("depth       %d (levels 0 .. %d, leaves at %d)\n", in.depth, in.depth, in.depth);
    printf("level       nodes    terminal\n");
    for (int l = 0; l <= depth; l++)
      printf("  %2d %12lld %11lld\n", l, (long long)in.nodes[l], (long long)in.terminal[l]);
    printf("stored      %lld corner samples (%.2f%% of the samples)\n",
           (long long)in.stored_samples, n ? 100.0 * (double)in.stored_samples / (double)n : 0);
    printf("non-leaf    %lld samples decoded from terminal nodes above the leaves (%.2f%%)\n",
           (long long)in.samples_from_nonleaf, 100.0 * nonleaf);
    printf("size        %s (%lld bytes) in the file", cli_size(in.compressed_bytes, b1),
           (long long)in.compressed_bytes);
    if (vol_bytes != in.compressed_bytes)
      printf(": volume encoding %s, stored surfaces and other sections %s",
             cli_size(vol_bytes, b1), cli_size(in.compressed_bytes - vol_bytes, b2));
    printf("\n");
    printf("ratio       %.2f:1, %.3f bits/sample (raw %s over the volume encoding%s)\n", ratio,
           bps, cli_size(raw, b2),
           vol_bytes != in.compressed_bytes ? " alone; stored surfaces not counted" : "");
    printf("sections   ");
    for (int i = 0; i < 8; i++)
      if (in.section_bytes[i] && hoct_tree_section_name(i)) printf(" %s %s;", hoct_tree_section_name(i), cli_size(in.section_bytes[i], b1));
    printf("\n");
    printf("metadata    %s in memory (%.3f bytes per sample)\n", cli_size(in.metadata_bytes, b1),
           n ? (double)in.metadata_bytes / (double)n : 0);
    printf("surfaces    %d stored%s", nsurf, nsurf ? ", isovalues" : "");
    for (int i = 0; i < nsurf; i++) printf("%s %g", i ? "," : "", surfs[i].iso);
    printf("%s\n", nsurf ? ":" : "");
    for (int i = 0; i < nsurf; i++)
      printf("            isovalue %g, %s%s, %s (%s unpacked)\n", surfs[i].iso,
             surfs[i].mode == HOCT_SURFACE_ADAPTIVE ? "adaptive" : "full resolution",
             surfs[i].merged ? ", merged" : "", cli_size(surfs[i].bytes, b1),
             cli_size(surfs[i].body_bytes, b2));
  }
  hoct_hsurface_list_free(surfs);
  hoct_tree_free(t);
  return CLI_OK;
}

int cmd_info(int argc, char **argv) {
  static const struct option longopts[] = {
      {"json", no_argument, NULL, 'j'}, {"help", no_argument, NULL, 'h'}, CLI_RAW_LONGOPTS,
      {NULL, 0, NULL, 0}};
  cli_read rd;
  memset(&rd, 0, sizeof rd);
  int json = 0, c;
  while ((c = getopt_long(argc, argv, "h", longopts, NULL)) != -1) {
    int r = cli_read_option(&rd, c, optarg, "info");
    if (r < 0) return CLI_USAGE;
    if (r > 0) continue;
    switch (c) {
    case 'j': json = 1; break;
    case 'h': help(stdout); return CLI_OK;
    default: return cli_usage_getopt("info");
    }
  }
  if (optind >= argc) return cli_usage("info", "missing FILE");
  if (optind + 1 < argc) return cli_usage("info", "one FILE at a time ('%s' is extra)", argv[optind + 1]);
  if (cli_read_check(&rd, "info")) return CLI_USAGE;
  const char *path = argv[optind];
  if (!rd.raw_given && cli_is_hoct(path)) return info_hoct(path, json);
  return info_volume(path, &rd, json);
}
