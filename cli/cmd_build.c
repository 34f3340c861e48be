/* hoct build: read a volume, encode it with a largest error u, save the .hoct (atomically),
 * decode it back once and report size, ratio, measured error and time. */
#include <math.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>
#include "cli.h"

static void help(FILE *fp) {
  fputs("Usage: hoct build IN -u U -o OUT.hoct [--q Q] [--level N] [--threads N] [--memory SIZE]\n"
        "                  [--json]\n"
        "                  [raw options]\n"
        "\n"
        "Encodes the volume IN as a Hybrid Octree in which every decoded sample is within U\n"
        "of the original, in the volume's own units (after NIfTI scaling); U = 0 is lossless,\n"
        "bit-exact for float32. OUT is written atomically: after a failure an existing OUT is\n"
        "unchanged and no new file appears. The saved file is then loaded and decoded once, and\n"
        "the measured largest error and RMSE are reported with the size, the ratio against the\n"
        "raw volume, bits per sample and the time taken.\n"
        "\n"
        "Options:\n"
        "  -u, --max-error U          largest error allowed on any sample (>= 0), required\n"
        "  -o, --output OUT           the .hoct file to write (\"-\" for standard output)\n"
        "      --q Q                  the part of U given to corner quantization, in data\n"
        "                             units, 0 .. U; the rest bounds the octree's nodal error\n"
        "                             (default: all of U, which made the smallest files on\n"
        "                             every scan measured)\n"
        "      --level N              entropy coder effort, 1 (fast) .. 19 (default: library's)\n"
        "      --threads N            threads for coding the corner chunks (default: the\n"
        "                             processors, at most 16); the file does not depend on it\n"
        "      --memory SIZE          build in bounded memory: read IN a row of 64^3 chunks\n"
        "                             at a time (three passes; scratch files beside OUT),\n"
        "                             the same file as without it; SIZE is the bound, refused\n"
        "                             when below what the volume's rows need. The file is not\n"
        "                             decoded back (hoct compare IN OUT.hoct measures it).\n"
        "                             Without it, a volume whose build would not fit in half\n"
        "                             the machine's memory is built within half of it.\n"
        "      --json                 machine-readable report on stdout\n"
        "  -h, --help                 this help\n"
        "\n" CLI_RAW_HELP
        "\n"
        "Examples:\n"
        "  hoct build tooth.nhdr -u 0 -o tooth-lossless.hoct\n"
        "  hoct build head.nii.gz -u 4 -o head.hoct --json\n"
        "  hoct build scan.raw --raw-dims 512,512,300 --raw-type int16 --raw-spacing 0.49,0.49,2 \\\n"
        "             -u 16 -o scan.hoct\n",
        fp);
}

/* Without --memory: a bound of half the machine's memory where reading the volume whole and
 * building it (about 2.2 times its bytes and 64 MiB) would not fit in it; else 0. */
static int64_t auto_memory(const cli_read *rd, const char *in) {
  long pages = sysconf(_SC_PHYS_PAGES), psz = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || psz <= 0) return 0;
  int64_t half = (int64_t)pages * psz / 2;
  /* a file with its samples attached, far smaller than that (even inflated tenfold), needs no
   * look at its header, whose reader makes a pass over a float file's samples */
  struct stat sb;
  size_t len = strlen(in);
  static const char *const attached[] = {".nrrd", ".nii", ".nii.gz", ".mha", ".vtk"};
  int with_data = 0;
  for (size_t i = 0; i < sizeof attached / sizeof attached[0]; i++) {
    size_t k = strlen(attached[i]);
    with_data |= len >= k && strcasecmp(in + len - k, attached[i]) == 0;
  }
  if (!rd->raw_given && with_data && stat(in, &sb) == 0 && (int64_t)sb.st_size * 22 < half)
    return 0;
  hoct_read_opts ro;
  hoct_raw_desc raw;
  cli_read_opts(rd, &ro, &raw);
  hoct_slab_reader *r = NULL;
  hoct_error err = {0};
  if (hoct_slab_reader_open(in, &ro, &r, &err)) return 0; /* the whole read reports it */
  const hoct_volume *g = hoct_slab_reader_info(r);
  int64_t bytes = hoct_volume_count(g) * (int64_t)hoct_type_size(g->type);
  hoct_slab_reader_close(r);
  return bytes / 5 * 11 + ((int64_t)64 << 20) > half ? half : 0;
}

/* The build options of the command line, with progress on the terminal. */
static void build_opts(hoct_build_opts *opts, double u, double q, int64_t level, int64_t threads,
                       cli_progress_state *prog) {
  hoct_build_opts_init(opts);
  opts->u = u;
  opts->q = q;
  if (level) opts->level = (int)level;
  opts->threads = (int)threads;
  cli_progress_init(prog);
  opts->progress = cli_progress;
  opts->progress_ctx = prog;
}

/* hoct build --memory: the library builds the file from IN a window at a time. */
static int build_bounded(const cli_read *rd, const char *in, const char *out, double u, double q,
                         int64_t level, int64_t threads, int64_t memory, int json, FILE *rep) {
  hoct_read_opts ro;
  hoct_raw_desc raw;
  cli_read_opts(rd, &ro, &raw);
  hoct_build_opts opts;
  cli_progress_state prog;
  build_opts(&opts, u, q, level, threads, &prog);
  opts.memory = memory;
  hoct_error err = {0};
  hoct_tree_info info;
  double t0 = cli_now();
  hoct_status st = hoct_tree_build_file(in, &ro, &opts, out, &info, &err);
  cli_progress_end(&prog);
  double t_build = cli_now() - t0;
  if (st) {
    if (!strstr(err.msg, in) && !strstr(err.msg, out)) return cli_fail("%s: %s", in, err.msg);
    return cli_fail_err(&err);
  }
  cli_finishing();
  int64_t n = info.dims[0] * info.dims[1] * info.dims[2];
  int64_t rawb = n * (int64_t)hoct_type_size(info.type);
  double ratio = info.compressed_bytes > 0 ? (double)rawb / (double)info.compressed_bytes : 0;
  double bps = 8.0 * (double)info.compressed_bytes / (double)n;
  char b1[32], b2[32], b3[32];
  if (json) {
    cli_json j;
    cli_json_init(&j, rep);
    cli_json_object_begin(&j, NULL);
    cli_json_string(&j, "input", in);
    cli_json_string(&j, "output", out);
    cli_json_number(&j, "u", u);
    cli_json_number(&j, "u_nodal", info.u_nodal);
    cli_json_number(&j, "u_quant", info.u_quant);
    cli_json_int(&j, "memory_bound", memory);
    cli_json_int(&j, "raw_bytes", rawb);
    cli_json_int(&j, "compressed_bytes", info.compressed_bytes);
    cli_json_number(&j, "ratio", ratio);
    cli_json_number(&j, "bits_per_sample", bps);
    cli_json_object_begin(&j, "seconds");
    cli_json_number(&j, "build", t_build);
    cli_json_object_end(&j);
    cli_json_object_end(&j);
    cli_json_finish(&j);
  } else {
    fprintf(rep, "input     %s: %lld x %lld x %lld %s (%s)\n", in, (long long)info.dims[0],
            (long long)info.dims[1], (long long)info.dims[2], hoct_type_name(info.type),
            cli_size(rawb, b1));
    fprintf(rep, "output    %s: %s\n", out, cli_size(info.compressed_bytes, b2));
    fprintf(rep, "ratio     %.2f:1, %.3f bits/sample\n", ratio, bps);
    fprintf(rep, "error     within u = %g (nodal %g + quantization %g); not decoded back in "
            "bounded memory\n", u, info.u_nodal, info.u_quant);
    fprintf(rep, "time      build %.2f s, within a memory bound of %s\n", t_build,
            cli_size(memory, b3));
  }
  return CLI_OK;
}

int cmd_build(int argc, char **argv) {
  enum { OPT_JSON = CLI_OPT_FIRST_FREE, OPT_Q, OPT_LEVEL, OPT_THREADS, OPT_MEMORY };
  static const struct option longopts[] = {
      {"max-error", required_argument, NULL, 'u'}, {"output", required_argument, NULL, 'o'},
      {"q", required_argument, NULL, OPT_Q},       {"level", required_argument, NULL, OPT_LEVEL},
      {"json", no_argument, NULL, OPT_JSON},       {"help", no_argument, NULL, 'h'},
      {"threads", required_argument, NULL, OPT_THREADS},
      {"memory", required_argument, NULL, OPT_MEMORY}, CLI_RAW_LONGOPTS,                            {NULL, 0, NULL, 0}};
  cli_read rd;
  memset(&rd, 0, sizeof rd);
  int json = 0, c, have_u = 0;
  double u = 0, q = -1;
  int64_t level = 0, threads = cli_default_threads(), memory = 0;
  const char *out = NULL;
  while ((c = getopt_long(argc, argv, "hu:o:", longopts, NULL)) != -1) {
    int r = cli_read_option(&rd, c, optarg, "build");
    if (r < 0) return CLI_USAGE;
    if (r > 0) continue;
    switch (c) {
    case 'u':
      if (!cli_parse_double(optarg, &u) || u < 0)
        return cli_usage("build", "-u '%s': want a number >= 0 (the largest error allowed)",
                         optarg);
      have_u = 1;
      break;
    case 'o': out = optarg; break;
    case OPT_Q:
      if (!cli_parse_double(optarg, &q) || q < 0)
        return cli_usage("build", "--q '%s': want a number from 0 to U (data units)", optarg);
      break;
    case OPT_LEVEL:
      if (!cli_parse_int64(optarg, &level) || level < 1 || level > 19)
        return cli_usage("build", "--level '%s': want an integer from 1 to 19", optarg);
      break;
    case OPT_THREADS:
      if (!cli_parse_int64(optarg, &threads) || threads < 1 || threads > 64)
        return cli_usage("build", "--threads '%s': want 1 .. 64", optarg);
      break;
    case OPT_MEMORY:
      if (!cli_parse_size(optarg, &memory) || memory < 1)
        return cli_usage("build", "--memory '%s': want a size, " CLI_SIZE_UNITS, optarg);
      break;
    case OPT_JSON: json = 1; break;
    case 'h': help(stdout); return CLI_OK;
    default: return cli_usage_getopt("build");
    }
  }
  if (optind >= argc) return cli_usage("build", "missing the input volume IN");
  if (optind + 1 < argc) return cli_usage("build", "one input at a time ('%s' is extra)", argv[optind + 1]);
  if (!have_u) return cli_usage("build", "missing -u U (the largest error allowed; 0 is lossless)");
  if (!out || !*out) return cli_usage("build", "missing -o OUT.hoct");
  if (q > u) return cli_usage("build", "--q %g exceeds -u %g: the quantization part is a part of u", q, u);
  if (cli_read_check(&rd, "build")) return CLI_USAGE;
  const char *in = argv[optind];
  if (!rd.raw_given && cli_is_hoct(in))
    return cli_usage("build", "'%s' is already a .hoct file: build from the original volume "
                     "(or 'hoct decode' it first)", in);
  if (cli_same_file(in, out))
    return cli_usage("build", "-o '%s' would overwrite the input", out);
  {
    size_t n = strlen(out);
    if (cli_is_plain_output(out) && !cli_is_stdout(out) && (n < 5 || strcasecmp(out + n - 5, ".hoct") != 0))
      return cli_usage("build", "-o '%s': build writes a .hoct file; name it OUT.hoct (for a "
                       "volume file, 'hoct decode OUT.hoct -o %s' afterwards)", out, out);
  }
  int to_stdout = cli_is_stdout(out);
  FILE *rep = to_stdout ? stderr : stdout; /* the report never mixes with the file's bytes */
  /* a device or a FIFO (-o /dev/null) is written through: nothing to read back */
  int read_back = !to_stdout && cli_is_plain_output(out);

  if (!memory) memory = auto_memory(&rd, in);
  if (memory) return build_bounded(&rd, in, out, u, q, level, threads, memory, json, rep);

  double t0 = cli_now();
  hoct_volume *vol;
  int rc = cli_read_volume(&rd, in, &vol);
  if (rc) return rc;
  double t_read = cli_now() - t0;

  hoct_error err = {0};
  hoct_build_opts opts;
  cli_progress_state prog;
  build_opts(&opts, u, q, level, threads, &prog);
  hoct_tree *tree = NULL, *loaded = NULL;
  hoct_volume *dec = NULL;
  rc = CLI_FAIL;
  t0 = cli_now();
  hoct_status st = hoct_tree_build(vol, &opts, &tree, &err);
  cli_progress_end(&prog);
  double t_build = cli_now() - t0;
  if (st) {
    cli_fail_err(&err);
    goto done;
  }
  t0 = cli_now();
  if (hoct_tree_save(tree, out, &err)) {
    cli_fail_err(&err);
    goto done;
  }
  cli_finishing();
  double t_save = cli_now() - t0;
  /* decode what was written (the file, unless it went to stdout) */
  t0 = cli_now();
  const hoct_tree *src = tree;
  if (read_back) {
    hoct_tree_free(tree); /* only one tree in memory at a time */
    tree = NULL;
    if (cli_load_tree(out, (int)threads, &loaded, &err)) {
      cli_fail("%s: written, but reading it back failed: %s", out, err.msg);
      goto done;
    }
    src = loaded;
  }
  if (hoct_tree_decode(src, &dec, &err)) {
    cli_fail_err(&err);
    goto done;
  }
  double t_decode = cli_now() - t0;
  double maxerr, rmse;
  if (!cli_diff(vol, dec, &maxerr, &rmse, NULL)) goto done;

  hoct_tree_info info;
  memset(&info, 0, sizeof info);
  hoct_tree_get_info(src, &info);
  int64_t n = hoct_volume_count(vol);
  int64_t raw = n * (int64_t)hoct_type_size(vol->type);
  double ratio = info.compressed_bytes > 0 ? (double)raw / (double)info.compressed_bytes : 0;
  double bps = 8.0 * (double)info.compressed_bytes / (double)n;
  int ok = maxerr <= u;
  if (json) {
    cli_json j;
    cli_json_init(&j, rep);
    cli_json_object_begin(&j, NULL);
    cli_json_io(&j, in, out, vol);
    cli_json_number(&j, "u", u);
    cli_json_number(&j, "u_nodal", info.u_nodal);
    cli_json_number(&j, "u_quant", info.u_quant);
    cli_json_int(&j, "raw_bytes", raw);
    cli_json_int(&j, "compressed_bytes", info.compressed_bytes);
    cli_json_number(&j, "ratio", ratio);
    cli_json_number(&j, "bits_per_sample", bps);
    cli_json_number(&j, "max_error", maxerr);
    cli_json_number(&j, "rmse", rmse);
    cli_json_bool(&j, "within_u", ok);
    cli_json_object_begin(&j, "seconds");
    cli_json_number(&j, "read", t_read);
    cli_json_number(&j, "build", t_build);
    cli_json_number(&j, "save", t_save);
    cli_json_number(&j, "decode", t_decode);
    cli_json_object_end(&j);
    cli_json_object_end(&j);
    cli_json_finish(&j);
  } else {
    char b1[32], b2[32];
    fprintf(rep, "input     %s: %lld x %lld x %lld %s (%s)\n", in, (long long)vol->dims[0],
            (long long)vol->dims[1], (long long)vol->dims[2], hoct_type_name(vol->type),
            cli_size(raw, b1));
    fprintf(rep, "output    %s: %s\n", out, cli_size(info.compressed_bytes, b2));
    fprintf(rep, "ratio     %.2f:1, %.3f bits/sample\n", ratio, bps);
    fprintf(rep, "error     max %g (u = %g: nodal %g + quantization %g), RMSE %.4g\n", maxerr, u,
            info.u_nodal, info.u_quant, rmse);
    fprintf(rep, "time      read %.2f s, build %.2f s, save %.2f s, decode %.2f s\n", t_read,
            t_build, t_save, t_decode);
  }
  if (!ok) {
    cli_fail("%s: measured max error %g exceeds u = %g (an encoder bug; please report it)", out,
             maxerr, u);
    goto done;
  }
  rc = CLI_OK;
done:
  hoct_volume_free(dec);
  hoct_tree_free(loaded);
  hoct_tree_free(tree);
  hoct_volume_free(vol);
  return rc;
}
