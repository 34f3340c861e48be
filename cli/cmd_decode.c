/* hoct decode: reconstruct the volume (or a box of it) from a .hoct file and write it as
 * NRRD or NIfTI-1. */
#include <stdlib.h>
#include <string.h>
#include "cli.h"

static void help(FILE *fp) {
  fputs("Usage: hoct decode IN.hoct -o OUT [--box X0,Y0,Z0,X1,Y1,Z1] [--threads N] [--gzip] [--json]\n"
        "       (OUT: .nrrd, .nhdr, .nii or .nii.gz)\n"
        "\n"
        "Reconstructs the volume stored in IN.hoct (same dimensions, type and geometry as the\n"
        "original; every sample within the u it was built with) and writes it by the name's\n"
        "extension: NRRD, a .nrrd with the data attached or a .nhdr header with a detached\n"
        ".raw beside it; or NIfTI-1, .nii or .nii.gz (gzip; geometry in RAS, float32 header\n"
        "fields). \"-o -\" writes an attached NRRD to standard output. The write is atomic:\n"
        "after a failure an existing OUT is unchanged and no new file appears. With --box only\n"
        "that box of samples is written (index units, inclusive, at least 2 per axis; its\n"
        "origin is the box's first sample), and only the chunks of the file it touches are\n"
        "decoded: the samples equal those of a whole decode.\n"
        "\n"
        "Options:\n"
        "  -o, --output OUT           the file to write (.nrrd, .nhdr, .nii, .nii.gz or -),\n"
        "                             required\n"
        "      --box X0,Y0,Z0,X1,Y1,Z1  the box of samples to write (index units, inclusive)\n"
        "      --threads N            threads for decoding (default: the processors, at most\n"
        "                             16); the samples do not depend on it\n"
        "  -z, --gzip                 gzip-compress the samples (NRRD; .nii.gz always is)\n"
        "      --json                 machine-readable report on stdout\n"
        "  -h, --help                 this help\n"
        "\n"
        "Examples:\n"
        "  hoct decode tooth.hoct -o tooth-decoded.nrrd\n"
        "  hoct decode head.hoct -o head.nrrd --gzip\n"
        "  hoct decode head.hoct -o head.nhdr      # writes head.nhdr and head.raw\n"
        "  hoct decode head.hoct -o head.nii.gz    # for FSL, ITK-SNAP, 3D Slicer\n"
        "  hoct decode head.hoct -o - | unu minmax -\n"
        "  hoct decode head.hoct --box 100,100,40,163,163,103 -o jaw.nrrd\n",
        fp);
}

/* "x0,y0,z0,x1,y1,z1": exactly six integers, no empty field */
static int parse_box(const char *s, int64_t box[6]) {
  char buf[64];
  for (int n = 0; n < 6; n++) {
    const char *end = strchr(s, ',');
    size_t len = end ? (size_t)(end - s) : strlen(s);
    if ((n < 5) != (end != NULL) || len == 0 || len >= sizeof buf) return 0;
    memcpy(buf, s, len);
    buf[len] = 0;
    if (!cli_parse_int64(buf, &box[n])) return 0;
    s = end ? end + 1 : s + len;
  }
  return 1;
}

int cmd_decode(int argc, char **argv) {
  enum { OPT_JSON = CLI_OPT_FIRST_FREE, OPT_BOX, OPT_THREADS };
  static const struct option longopts[] = {{"output", required_argument, NULL, 'o'},
                                           {"box", required_argument, NULL, OPT_BOX},
                                           {"threads", required_argument, NULL, OPT_THREADS},
                                           {"gzip", no_argument, NULL, 'z'},
                                           {"json", no_argument, NULL, OPT_JSON},
                                           {"help", no_argument, NULL, 'h'},
                                           {NULL, 0, NULL, 0}};
  const char *out = NULL;
  int gzip = 0, json = 0, c, has_box = 0;
  int64_t box[6], threads = cli_default_threads();
  while ((c = getopt_long(argc, argv, "ho:z", longopts, NULL)) != -1) {
    switch (c) {
    case 'o': out = optarg; break;
    case OPT_BOX:
      if (!parse_box(optarg, box))
        return cli_usage("decode", "--box '%s': want six integers X0,Y0,Z0,X1,Y1,Z1", optarg);
      has_box = 1;
      break;
    case OPT_THREADS:
      if (!cli_parse_int64(optarg, &threads) || threads < 1 || threads > 64)
        return cli_usage("decode", "--threads '%s': want 1 .. 64", optarg);
      break;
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
  if (hoct_tree_open(in, &t, &err)) {
    cli_fail_err(&err);
    goto done;
  }
  hoct_tree_set_threads(t, (int)threads);
  cli_progress(&prog, "decode", 0.2);
  {
    /* the whole volume is a box too: only the samples, none of the tree's node data */
    int64_t dims[3];
    hoct_tree_shape(t, dims, NULL, NULL);
    if (!has_box)
      for (int a = 0; a < 3; a++) {
        box[a] = 0;
        box[3 + a] = dims[a] - 1;
      }
    for (int a = 0; a < 3; a++)
      if (box[a] < 0 || box[3 + a] > dims[a] - 1 || box[3 + a] - box[a] < 1) {
        cli_usage("decode", "--box: %lld..%lld along axis %d must lie in 0..%lld and hold at "
                  "least 2 samples", (long long)box[a], (long long)box[3 + a], a,
                  (long long)dims[a] - 1);
        rc = CLI_USAGE;
        goto done;
      }
    if (hoct_tree_decode_box(t, box, box + 3, &v, &err)) {
      cli_fail_err(&err);
      goto done;
    }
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
