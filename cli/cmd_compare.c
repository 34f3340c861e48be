/* hoct compare: largest absolute and RMS difference between two volumes (either may be a
 * .hoct, which is decoded first). */
#include <string.h>
#include "cli.h"

static void help(FILE *fp) {
  fputs("Usage: hoct compare A B [--tolerance E] [--json] [raw options]\n"
        "\n"
        "Compares two volumes of the same dimensions sample by sample and prints the largest\n"
        "absolute difference, the RMSE and how many samples differ. A or B may be a .hoct\n"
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
    if (hoct_tree_load(path, &t, &err)) return cli_fail_err(&err);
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
      cli_json_bool(&j, "identical", ndiff == 0);
      cli_json_object_end(&j);
      cli_json_finish(&j);
    } else {
      printf("max_abs_diff %g\n", maxd);
      printf("rmse         %.6g\n", rmse);
      printf("differing    %lld of %lld samples\n", (long long)ndiff,
             (long long)hoct_volume_count(a));
      if (a->type != b->type)
        printf("types        %s and %s\n", hoct_type_name(a->type), hoct_type_name(b->type));
    }
    if (have_tol && maxd > tol)
      rc = cli_fail("%s and %s: largest difference %g exceeds the tolerance %g", pa, pb, maxd,
                    tol);
  }
  hoct_volume_free(a);
  hoct_volume_free(b);
  return rc;
}
