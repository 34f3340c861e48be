/* hoct decode: reconstruct the volume from a .hoct file and write it as NRRD or NIfTI-1. */
#include <string.h>
#include "cli.h"

static void help(FILE *fp) {
  fputs("Usage: hoct decode IN.hoct -o OUT.nrrd|OUT.nhdr|OUT.nii|OUT.nii.gz [--gzip] [--json]\n"
        "\n"
        "Reconstructs the volume stored in IN.hoct (same dimensions, type and geometry as the\n"
        "original; every sample within the u it was built with) and writes it by the name's\n"
        "extension: NRRD, a .nrrd with the data attached or a .nhdr header with a detached\n"
        ".raw beside it; or NIfTI-1, .nii or .nii.gz (gzip; geometry in RAS, float32 header\n"
        "fields). \"-o -\" writes an attached NRRD to standard output. The write is atomic:\n"
        "after a failure an existing OUT is unchanged and no new file appears.\n"
        "\n"
        "Options:\n"
        "  -o, --output OUT           the file to write (.nrrd, .nhdr, .nii, .nii.gz or -),\n"
        "                             required\n"
        "  -z, --gzip                 gzip-compress the samples (NRRD; .nii.gz always is)\n"
        "      --json                 machine-readable report on stdout\n"
        "  -h, --help                 this help\n"
        "\n"
        "Examples:\n"
        "  hoct decode tooth.hoct -o tooth-decoded.nrrd\n"
        "  hoct decode head.hoct -o head.nrrd --gzip\n"
        "  hoct decode head.hoct -o head.nhdr      # writes head.nhdr and head.raw\n"
        "  hoct decode head.hoct -o head.nii.gz    # for FSL, ITK-SNAP, 3D Slicer\n"
        "  hoct decode head.hoct -o - | unu minmax -\n",
        fp);
}

int cmd_decode(int argc, char **argv) {
  enum { OPT_JSON = CLI_OPT_FIRST_FREE };
  static const struct option longopts[] = {{"output", required_argument, NULL, 'o'},
                                           {"gzip", no_argument, NULL, 'z'},
                                           {"json", no_argument, NULL, OPT_JSON},
                                           {"help", no_argument, NULL, 'h'},
                                           {NULL, 0, NULL, 0}};
  const char *out = NULL;
  int gzip = 0, json = 0, c;
  while ((c = getopt_long(argc, argv, "ho:z", longopts, NULL)) != -1) {
    switch (c) {
    case 'o': out = optarg; break;
    case 'z': gzip = 1; break;
    case OPT_JSON: json = 1; break;
    case 'h': help(stdout); return CLI_OK;
    default: return cli_usage_getopt("decode");
    }
  }
  if (optind >= argc) return cli_usage("decode", "missing the input IN.hoct");
  if (optind + 1 < argc) return cli_usage("decode", "one input at a time ('%s' is extra)", argv[optind + 1]);
  if (!out || !*out) return cli_usage("decode", "missing -o OUT (" CLI_VOLUME_OUTPUTS ")");
  int to_stdout = strcmp(out, "-") == 0;
  if (cli_volume_output_check("decode", out, gzip)) return CLI_USAGE;
  const char *in = argv[optind];
  if (cli_same_file(in, out)) return cli_usage("decode", "-o '%s' would overwrite the input", out);

  hoct_error err = {0};
  hoct_tree *t = NULL;
  hoct_volume *v = NULL;
  int rc = CLI_FAIL;
  cli_progress_state prog; /* the step, on a terminal */
  cli_progress_init(&prog);
  cli_progress(&prog, "load", 0);
  double t0 = cli_now();
  if (hoct_tree_load(in, &t, &err)) {
    cli_fail_err(&err);
    goto done;
  }
  cli_progress(&prog, "decode", 0.2);
  if (hoct_tree_decode(t, &v, &err)) {
    cli_fail_err(&err);
    goto done;
  }
  double t_decode = cli_now() - t0;
  t0 = cli_now();
  cli_progress(&prog, "write", 0.7);
  if (cli_write_volume(v, out, gzip, &err)) {
    cli_fail_err(&err);
    goto done;
  }
  cli_progress_end(&prog);
  cli_finishing();
  double t_write = cli_now() - t0;
  FILE *rep = to_stdout ? stderr : stdout;
  if (json) {
    cli_json j;
    cli_json_init(&j, rep);
    cli_json_object_begin(&j, NULL);
    cli_json_io(&j, in, out, v);
    cli_json_bool(&j, "gzip", gzip);
    cli_json_object_begin(&j, "seconds");
    cli_json_number(&j, "decode", t_decode);
    cli_json_number(&j, "write", t_write);
    cli_json_object_end(&j);
    cli_json_object_end(&j);
    cli_json_finish(&j);
  } else if (!to_stdout) {
    char b[32];
    printf("decoded   %s: %lld x %lld x %lld %s (%s)\n", in, (long long)v->dims[0],
           (long long)v->dims[1], (long long)v->dims[2], hoct_type_name(v->type),
           cli_size(hoct_volume_count(v) * (int64_t)hoct_type_size(v->type), b));
    printf("wrote     %s%s\n", out, gzip ? " (gzip)" : "");
    printf("time      decode %.2f s, write %.2f s\n", t_decode, t_write);
  }
  rc = CLI_OK;
done:
  hoct_volume_free(v);
  hoct_tree_free(t);
  return rc;
}
