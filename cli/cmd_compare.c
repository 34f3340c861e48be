/* hoct compare: largest absolute and RMS difference between two volumes (either may be a
 * .hoct, which is decoded first). */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "cli.h"

/* Geometry agreement: spacing relative, origin relative to the larger of 1 and its size,
 * direction absolute, all within GEOM_TOL (NIfTI keeps float32 header fields: about 1e-7). */
#define GEOM_TOL 1e-5

typedef struct geom_diff {
  int spacing, origin, direction, space;
  int converted; /* LPS against RAS: b was turned into a's space before comparing */
  double b_origin[3], b_direction[3][3];
} geom_diff;

static int close_rel(double a, double b, double scale) {
  return fabs(a - b) <= GEOM_TOL * scale;
}

/* Compares the geometry of a and b; an LPS volume against a RAS one is compared as the same
 * points (x and y negated), and only an unknown space against a known one is a difference
 * of space. Returns 1 when everything agrees. */
static int geom_compare(const hoct_volume *a, const hoct_volume *b, geom_diff *g) {
  memset(g, 0, sizeof *g);
  memcpy(g->b_origin, b->origin, sizeof g->b_origin);
  memcpy(g->b_direction, b->direction, sizeof g->b_direction);
  if (a->space != b->space) {
    if (a->space != HOCT_SPACE_UNKNOWN && b->space != HOCT_SPACE_UNKNOWN) {
      g->converted = 1;
      for (int r = 0; r < 2; r++) {
        g->b_origin[r] = -g->b_origin[r];
        for (int c = 0; c < 3; c++) g->b_direction[r][c] = -g->b_direction[r][c];
      }
    } else {
      g->space = 1;
    }
  }
  for (int k = 0; k < 3; k++) {
    double s = fmax(fabs(a->spacing[k]), fabs(b->spacing[k]));
    if (!close_rel(a->spacing[k], b->spacing[k], s)) g->spacing = 1;
    double o = fmax(1, fmax(fabs(a->origin[k]), fabs(g->b_origin[k])));
    if (!close_rel(a->origin[k], g->b_origin[k], o)) g->origin = 1;
    for (int c = 0; c < 3; c++)
      if (!close_rel(a->direction[k][c], g->b_direction[k][c], 1)) g->direction = 1;
  }
  return !(g->spacing || g->origin || g->direction || g->space);
}

static void print3(const double v[3]) { printf("%g %g %g", v[0], v[1], v[2]); }
static void print_dir(const double d[3][3]) {
  for (int c = 0; c < 3; c++) printf("%s(%g %g %g)", c ? " " : "", d[0][c], d[1][c], d[2][c]);
}
static void json3(cli_json *j, const char *key, const double v[3]) {
  cli_json_row_begin(j, key);
  for (int k = 0; k < 3; k++) cli_json_number(j, NULL, v[k]);
  cli_json_array_end(j);
}
static void json_dir(cli_json *j, const char *key, const double d[3][3]) {
  cli_json_array_begin(j, key);
  for (int r = 0; r < 3; r++) json3(j, NULL, d[r]);
  cli_json_array_end(j);
}

static void help(FILE *fp) {
  fputs("Usage: hoct compare A B [--tolerance E] [--json] [raw options]\n"
        "\n"
        "Compares two volumes of the same dimensions sample by sample and prints the largest\n"
        "absolute difference, the RMSE and how many samples differ, then their geometry:\n"
        "spacing, origin, direction and space, naming what differs (within 1e-5, relative;\n"
        "an LPS volume and a RAS one are compared as the same points). They are identical\n"
        "only when both the samples and the geometry agree. A or B may be a .hoct\n"
        "file, which is decoded first. Raw options, when given, describe the inputs whose\n"
        "names do not end in a known extension (.nrrd .nhdr .nii .nii.gz .mha .mhd .vtk\n"
        ".hoct). The exit status is 1 when the dimensions differ or, with --tolerance, when\n"
        "the largest difference exceeds E.\n"
        "\n"
        "Options:\n"
        "  -t, --tolerance E          fail (exit 1) when the largest difference exceeds E\n"
        "      --json                 machine-readable output on stdout\n"
        "  -h, --help                 this help\n"
        "\n" CLI_RAW_HELP
        "\n"
        "Examples:\n"
        "  hoct compare tooth.nhdr tooth-decoded.nrrd\n"
        "  hoct compare tooth.nhdr tooth.hoct --tolerance 4\n"
        "  hoct compare a.nrrd b.nrrd --json\n"
        "  hoct compare tooth.nhdr tooth.raw --raw-dims 103,94,161 --raw-type uint16\n",
        fp);
}

static int load(const cli_read *rd, const char *path, hoct_volume **out) {
  /* raw options describe the inputs that are not in a format hoct recognises */
  int as_raw = rd->raw_given && !cli_known_format(path);
  if (!as_raw && cli_is_hoct(path)) {
    hoct_error err = {0};
    hoct_tree *t;
    *out = NULL;
    if (cli_load_tree(path, cli_default_threads(), &t, &err)) return cli_fail_err(&err);
    hoct_status st = hoct_tree_decode(t, out, &err);
    hoct_tree_free(t);
    if (st) return cli_fail_err(&err);
    return CLI_OK;
  }
  if (as_raw) return cli_read_volume(rd, path, out);
  cli_read plain = *rd;
  plain.raw_given = 0;
  return cli_read_volume(&plain, path, out);
}

int cmd_compare(int argc, char **argv) {
  enum { OPT_JSON = CLI_OPT_FIRST_FREE };
  static const struct option longopts[] = {{"tolerance", required_argument, NULL, 't'},
                                           {"json", no_argument, NULL, OPT_JSON},
                                           {"help", no_argument, NULL, 'h'},
                                           CLI_RAW_LONGOPTS,
                                           {NULL, 0, NULL, 0}};
  cli_read rd;
  memset(&rd, 0, sizeof rd);
  int json = 0, c, have_tol = 0;
  double tol = 0;
  while ((c = getopt_long(argc, argv, "ht:", longopts, NULL)) != -1) {
    int r = cli_read_option(&rd, c, optarg, "compare");
    if (r < 0) return CLI_USAGE;
    if (r > 0) continue;
    switch (c) {
    case 't':
      if (!cli_parse_double(optarg, &tol) || tol < 0)
        return cli_usage("compare", "--tolerance '%s': want a number >= 0", optarg);
      have_tol = 1;
      break;
    case OPT_JSON: json = 1; break;
    case 'h': help(stdout); return CLI_OK;
    default: return cli_usage_getopt("compare");
    }
  }
  if (argc - optind != 2) return cli_usage("compare", "want exactly two inputs, A and B");
  if (cli_read_check(&rd, "compare")) return CLI_USAGE;
  const char *pa = argv[optind], *pb = argv[optind + 1];
  hoct_volume *a = NULL, *b = NULL;
  int rc = load(&rd, pa, &a);
  if (!rc) rc = load(&rd, pb, &b);
  double maxd = 0, rmse = 0;
  int64_t ndiff = 0;
  if (!rc && !cli_diff(a, b, &maxd, &rmse, &ndiff)) rc = CLI_FAIL;
  geom_diff gd;
  int geom_same = !rc && geom_compare(a, b, &gd);
  if (!rc) {
    if (json) {
      cli_json j;
      cli_json_init(&j, stdout);
      cli_json_object_begin(&j, NULL);
      cli_json_string(&j, "a", pa);
      cli_json_string(&j, "b", pb);
      cli_json_string(&j, "type_a", hoct_type_name(a->type));
      cli_json_string(&j, "type_b", hoct_type_name(b->type));
      cli_json_number(&j, "max_abs_diff", maxd);
      cli_json_number(&j, "rmse", rmse);
      cli_json_int(&j, "samples_differing", ndiff);
      cli_json_int(&j, "samples", hoct_volume_count(a));
      cli_json_bool(&j, "samples_identical", ndiff == 0);
      cli_json_object_begin(&j, "geometry");
      cli_json_bool(&j, "same", geom_same);
      cli_json_row_begin(&j, "differs");
      if (gd.spacing) cli_json_string(&j, NULL, "spacing");
      if (gd.origin) cli_json_string(&j, NULL, "origin");
      if (gd.direction) cli_json_string(&j, NULL, "direction");
      if (gd.space) cli_json_string(&j, NULL, "space");
      cli_json_array_end(&j);
      cli_json_row_begin(&j, "space");
      cli_json_string(&j, NULL, hoct_space_name(a->space));
      cli_json_string(&j, NULL, hoct_space_name(b->space));
      cli_json_array_end(&j);
      cli_json_array_begin(&j, "spacing");
      json3(&j, NULL, a->spacing);
      json3(&j, NULL, b->spacing);
      cli_json_array_end(&j);
      cli_json_array_begin(&j, "origin");
      json3(&j, NULL, a->origin);
      json3(&j, NULL, b->origin);
      cli_json_array_end(&j);
      cli_json_array_begin(&j, "direction");
      json_dir(&j, NULL, a->direction);
      json_dir(&j, NULL, b->direction);
      cli_json_array_end(&j);
      cli_json_object_end(&j);
      cli_json_bool(&j, "identical", ndiff == 0 && geom_same);
      cli_json_object_end(&j);
      cli_json_finish(&j);
    } else {
      printf("max_abs_diff %g\n", maxd);
      printf("rmse         %.6g\n", rmse);
      printf("differing    %lld of %lld samples\n", (long long)ndiff,
             (long long)hoct_volume_count(a));
      if (a->type != b->type)
        printf("types        %s and %s\n", hoct_type_name(a->type), hoct_type_name(b->type));
      if (geom_same) {
        printf("geometry     same (spacing, origin, direction%s)\n",
               gd.converted ? "; LPS and RAS, compared as the same points" : ", space");
      } else {
        printf("geometry     differs:");
        printf("%s%s%s%s\n", gd.spacing ? " spacing" : "", gd.origin ? " origin" : "",
               gd.direction ? " direction" : "", gd.space ? " space" : "");
        if (gd.spacing) {
          printf("  spacing    "), print3(a->spacing), printf(" and "), print3(b->spacing);
          printf("\n");
        }
        if (gd.origin) {
          printf("  origin     "), print3(a->origin), printf(" and "), print3(b->origin);
          printf("\n");
        }
        if (gd.direction) {
          printf("  direction  "), print_dir(a->direction), printf(" and "),
              print_dir(b->direction);
          printf("\n");
        }
        if (gd.space || gd.converted)
          printf("  space      %s and %s\n", hoct_space_name(a->space), hoct_space_name(b->space));
      }
      printf("identical    %s\n", ndiff == 0 && geom_same ? "yes" : "no");
    }
    if (have_tol && maxd > tol)
      rc = cli_fail("%s and %s: largest difference %g exceeds the tolerance %g", pa, pb, maxd,
                    tol);
  }
  hoct_volume_free(a);
  hoct_volume_free(b);
  return rc;
}
