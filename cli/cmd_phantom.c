/* hoct phantom: write one of the library's generated volumes as NRRD or NIfTI-1 (for tests, demos and
 * trying hoct without a scanner at hand). */
#include <string.h>
#include "cli.h"

static void help(FILE *fp) {
  fputs("Usage: hoct phantom KIND -o OUT.nrrd|OUT.nhdr|OUT.nii|OUT.nii.gz [--dims NX,NY,NZ]\n"
        "                    [--type T] [options]\n"
        "\n"
        "Writes a generated volume, as NRRD or NIfTI-1 by the extension of OUT (the same as\n"
        "hoct decode). KIND is one of:\n"
        "  shepp-logan      the 3D Shepp-Logan head (Kak and Slaney's 10 ellipsoids) on\n"
        "                   [-1, 1]^3, CT-like: air 0, brain 1020, skull 2000 (int16: air -1000);\n"
        "                   types uint16, int16, float32\n"
        "  marschner-lobb   the Marschner-Lobb signal (f_M = 6, alpha = 0.25), scaled to 0 .. 255\n"
        "                   for integer types, 0 .. 1 for float32\n"
        "  sphere           1000 - 10 * (signed distance to a sphere of radius --radius around\n"
        "                   the centre, in index units): iso 1000 is the sphere\n"
        "  torus            the same for a torus of radii --ring and --radius in the x-y plane\n"
        "  random           seeded white noise in [--lo, --hi], blurred --smooth times\n"
        "Values are rounded and clamped to the type's range.\n"
        "\n"
        "Options:\n"
        "  -o, --output OUT           the file to write (.nrrd, .nhdr, .nii, .nii.gz or -),\n"
        "                             required\n"
        "  -d, --dims NX,NY,NZ        samples per axis (default 64,64,64)\n"
        "  -t, --type T               sample type (default int16 for shepp-logan, uint8 for\n"
        "                             marschner-lobb, uint16 for sphere, torus and random)\n"
        "      --radius R             sphere radius, torus tube radius (default: a quarter of\n"
        "                             the smallest dimension; an eighth for the tube)\n"
        "      --ring R               torus ring radius (default: a quarter of the smallest\n"
        "                             x-y dimension)\n"
        "      --seed S               random seed (default 1)\n"
        "      --lo LO, --hi HI       random range (default 0 .. 1000)\n"
        "      --smooth N             random: passes of a 3-tap box filter (default 2)\n"
        "  -z, --gzip                 gzip-compress the samples (NRRD; .nii.gz always is)\n"
        "  -h, --help                 this help\n"
        "\n"
        "Examples:\n"
        "  hoct phantom shepp-logan -o head.nrrd --dims 128,128,128\n"
        "  hoct phantom shepp-logan -o head.nii.gz\n"
        "  hoct phantom sphere -o ball.nrrd --dims 65,65,65 --radius 20 --type float32\n"
        "  hoct phantom random -o noise.nhdr --seed 7 --lo -1000 --hi 3000 --type int16\n",
        fp);
}

int cmd_phantom(int argc, char **argv) {
  enum { OPT_RADIUS = CLI_OPT_FIRST_FREE, OPT_RING, OPT_SEED, OPT_LO, OPT_HI, OPT_SMOOTH };
  static const struct option longopts[] = {
      {"output", required_argument, NULL, 'o'},  {"dims", required_argument, NULL, 'd'},
      {"type", required_argument, NULL, 't'},    {"radius", required_argument, NULL, OPT_RADIUS},
      {"ring", required_argument, NULL, OPT_RING}, {"seed", required_argument, NULL, OPT_SEED},
      {"lo", required_argument, NULL, OPT_LO},   {"hi", required_argument, NULL, OPT_HI},
      {"smooth", required_argument, NULL, OPT_SMOOTH}, {"gzip", no_argument, NULL, 'z'},
      {"help", no_argument, NULL, 'h'},          {NULL, 0, NULL, 0}};
  const char *out = NULL;
  int64_t dims[3] = {64, 64, 64}, seed = 1, smooth = 2;
  hoct_type type = 0;
  double radius = -1, ring = -1, lo = 0, hi = 1000;
  int gzip = 0, c;
  while ((c = getopt_long(argc, argv, "ho:d:t:z", longopts, NULL)) != -1) {
    switch (c) {
    case 'o': out = optarg; break;
    case 'd':
      if (!cli_parse_int64_3(optarg, dims) || dims[0] < 2 || dims[1] < 2 || dims[2] < 2)
        return cli_usage("phantom", "--dims '%s': want three integers >= 2, e.g. 64,64,64",
                         optarg);
      break;
    case 't':
      if (!(type = hoct_type_from_name(optarg)))
        return cli_usage("phantom", "--type '%s': not a sample type", optarg);
      break;
    case OPT_RADIUS:
      if (!cli_parse_double(optarg, &radius) || radius < 0)
        return cli_usage("phantom", "--radius '%s': want a number >= 0", optarg);
      break;
    case OPT_RING:
      if (!cli_parse_double(optarg, &ring) || ring < 0)
        return cli_usage("phantom", "--ring '%s': want a number >= 0", optarg);
      break;
    case OPT_SEED:
      if (!cli_parse_int64(optarg, &seed))
        return cli_usage("phantom", "--seed '%s': want an integer", optarg);
      break;
    case OPT_LO:
      if (!cli_parse_double(optarg, &lo))
        return cli_usage("phantom", "--lo '%s': want a number", optarg);
      break;
    case OPT_HI:
      if (!cli_parse_double(optarg, &hi))
        return cli_usage("phantom", "--hi '%s': want a number", optarg);
      break;
    case OPT_SMOOTH:
      if (!cli_parse_int64(optarg, &smooth) || smooth < 0 || smooth > 1000)
        return cli_usage("phantom", "--smooth '%s': want an integer from 0 to 1000", optarg);
      break;
    case 'z': gzip = 1; break;
    case 'h': help(stdout); return CLI_OK;
    default: return cli_usage_getopt("phantom");
    }
  }
  if (optind >= argc) return cli_usage("phantom", "missing KIND (shepp-logan, marschner-lobb, sphere, torus, random)");
  if (optind + 1 < argc) return cli_usage("phantom", "unexpected argument '%s'", argv[optind + 1]);
  if (!out || !*out) return cli_usage("phantom", "missing -o OUT (" CLI_VOLUME_OUTPUTS ")");
  if (cli_volume_output_check("phantom", out, gzip)) return CLI_USAGE;
  const char *kind = argv[optind];
  int64_t small = dims[0] < dims[1] ? dims[0] : dims[1];
  int64_t small_xy = small;
  if (dims[2] < small) small = dims[2];
  hoct_error err = {0};
  hoct_volume *v = NULL;
  hoct_status st;
  if (strcmp(kind, "shepp-logan") == 0) {
    st = hoct_phantom_shepp_logan(dims, type ? type : HOCT_INT16, &v, &err);
  } else if (strcmp(kind, "marschner-lobb") == 0) {
    st = hoct_phantom_marschner_lobb(dims, type ? type : HOCT_UINT8, &v, &err);
  } else if (strcmp(kind, "sphere") == 0) {
    st = hoct_phantom_sphere(dims, type ? type : HOCT_UINT16,
                             radius >= 0 ? radius : (double)small / 4, &v, &err);
  } else if (strcmp(kind, "torus") == 0) {
    st = hoct_phantom_torus(dims, type ? type : HOCT_UINT16,
                            ring >= 0 ? ring : (double)small_xy / 4,
                            radius >= 0 ? radius : (double)small / 8, &v, &err);
  } else if (strcmp(kind, "random") == 0) {
    st = hoct_phantom_random(dims, type ? type : HOCT_UINT16, (uint64_t)seed, lo, hi, (int)smooth,
                             &v, &err);
  } else {
    return cli_usage("phantom",
                     "unknown KIND '%s' (shepp-logan, marschner-lobb, sphere, torus, random)",
                     kind);
  }
  if (st) {
    cli_fail_err(&err);
    return st == HOCT_ERR_ARG ? CLI_USAGE : CLI_FAIL; /* a bad combination of options */
  }
  st = cli_write_volume(v, out, gzip, &err);
  hoct_volume_free(v);
  if (st) return cli_fail_err(&err);
  cli_finishing();
  return CLI_OK;
}
