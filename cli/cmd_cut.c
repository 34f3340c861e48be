/* hoct cut: select the multiresolution cut of a .hoct under a focus, a brick capacity and
 * (optionally) a texture budget; write the cut as JSON, the bricks as NRRD files and/or as a
 * VTK multiblock. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#include "hoct/cut.h"

static void help(FILE *fp) {
  fputs("Usage: hoct cut IN.hoct [--box x0,y0,z0,x1,y1,z1] [--world] [--range lo,hi]\n"
        "                [--focus FILE.json] [--u-focus U] [--u-context U] [--brick N]\n"
        "                [--border B] [--budget SIZE] [-o cut.json] [--bricks DIR] [--vtk DIR]\n"
        "                [--json]\n"
        "\n"
        "Selects the octree nodes that represent the volume in texture memory (the cut) and\n"
        "the resolution of each node's brick. Importance Imp is 1 for nodes that meet the\n"
        "focus (box and/or value range) and falls off as 1 / (1 + d / falloff) with the\n"
        "distance d (index units) to the box, down to a floor (default 1/64); a missed range\n"
        "gives the floor. Without --budget, the paper's rule: every node is represented within\n"
        "e* = Imp * u_focus + (1 - Imp) * u_context, as coarsely as that allows, by the largest\n"
        "nodes whose brick fits the capacity. With --budget, the cut that minimises the largest\n"
        "Imp-weighted error within that many bytes of texels (exact; borders counted).\n"
        "\n"
        "Options:\n"
        CLI_FOCUS_HELP
        "      --u-focus U              tolerated error in the focus (default: the build u;\n"
        "                               below it is refused)\n"
        "      --u-context U            tolerated error far from it (default u_focus + value\n"
        "                               range / 16)\n"
        "      --brick N                brick capacity, texels per side with borders (256)\n"
        "      --border B               replicated border texels per side (1)\n"
        "      --budget SIZE            total texel bytes: 8MB (10^6), 8MiB (2^20), 512KiB,\n"
        "                               1.5GB, or bytes; units in any case\n"
        "      --method sweep|exact     budget method: sweep (default) or the bisection\n"
        "                               reference (same result, slower)\n"
        "  -o, --output FILE            write the cut as JSON (\"-\": standard output)\n"
        "      --bricks DIR             build the bricks and write them as NRRD files into\n"
        "                               DIR (atomically: a new folder replaces an old one)\n"
        "      --vtk DIR                build the bricks and write them as a VTK multiblock:\n"
        "                               DIR/cut.vtm (open it in ParaView) and one .vti\n"
        "                               ImageData per brick in world coordinates (atomically)\n"
        "      --json                   machine-readable summary on stdout\n"
        "  -h, --help                   this help\n"
        "\n"
        "Exit status: 0 ok, 1 failure, 2 usage error.\n"
        "\n"
        "Examples:\n"
        "  hoct cut head.hoct --box 100,80,40,160,140,90 --u-context 200 -o cut.json\n"
        "  hoct cut head.hoct --range 1200,3000 --budget 8MiB --bricks bricks/ --json\n"
        "  hoct cut head.hoct --box -20,-30,10,20,10,40 --world --budget 2MiB --brick 64\n"
        "  hoct cut head.hoct --budget 8MiB --vtk head-cut -o head-cut.json\n"
        "  hoct cut head.hoct --focus teeth.json --budget 4MiB -o - \n",
        fp);
}

/* the same folder: one that exists under both names, or the same name but for trailing '/' */
static int same_folder(const char *a, const char *b) {
  if (cli_same_file(a, b)) return 1;
  size_t la = strlen(a), lb = strlen(b);
  while (la > 1 && a[la - 1] == '/') la--;
  while (lb > 1 && b[lb - 1] == '/') lb--;
  return la == lb && !strncmp(a, b, la);
}

int cmd_cut(int argc, char **argv) {
  enum { OPT_UF = CLI_OPT_FIRST_FREE, OPT_UC, OPT_BRICK, OPT_BORDER, OPT_BUDGET, OPT_BRICKS,
         OPT_JSON, OPT_METHOD, OPT_VTK };
  static const struct option longopts[] = {
      CLI_FOCUS_LONGOPTS,
      {"u-focus", required_argument, NULL, OPT_UF},    {"u-context", required_argument, NULL, OPT_UC},
      {"brick", required_argument, NULL, OPT_BRICK},   {"border", required_argument, NULL, OPT_BORDER},
      {"budget", required_argument, NULL, OPT_BUDGET}, {"bricks", required_argument, NULL, OPT_BRICKS},
      {"json", no_argument, NULL, OPT_JSON},           {"method", required_argument, NULL, OPT_METHOD},
      {"output", required_argument, NULL, 'o'},        {"help", no_argument, NULL, 'h'},
      {"vtk", required_argument, NULL, OPT_VTK},
      {NULL, 0, NULL, 0}};
  const char *out = NULL, *bricks_dir = NULL, *vtk_dir = NULL;
  cli_focus fo;
  memset(&fo, 0, sizeof fo);
  int json = 0, c;
  double uf = -1, uc = -1;
  int64_t brick = 0, border = -1, budget = 0;
  hoct_cut_method method = HOCT_CUT_SWEEP;
  optind = 1;
  while ((c = getopt_long(argc, argv, "ho:", longopts, NULL)) != -1) {
    int r = cli_focus_option(&fo, c, optarg, "cut");
    if (r < 0) return CLI_USAGE;
    if (r > 0) continue;
    switch (c) {
    case OPT_UF:
      if (!cli_parse_double(optarg, &uf) || uf < 0)
        return cli_usage("cut", "--u-focus '%s': want a number >= 0", optarg);
      break;
    case OPT_UC:
      if (!cli_parse_double(optarg, &uc) || uc < 0)
        return cli_usage("cut", "--u-context '%s': want a number >= 0", optarg);
      break;
    case OPT_BRICK:
      if (!cli_parse_int64(optarg, &brick) || brick < 2 || brick > 65536)
        return cli_usage("cut", "--brick '%s': want texels per side, 2 .. 65536", optarg);
      break;
    case OPT_BORDER:
      if (!cli_parse_int64(optarg, &border) || border < 0 || border > 64)
        return cli_usage("cut", "--border '%s': want 0 .. 64 texels", optarg);
      break;
    case OPT_BUDGET:
      if (!cli_parse_size(optarg, &budget) || budget <= 0)
        return cli_usage("cut", "--budget '%s': want a size > 0: " CLI_SIZE_UNITS, optarg);
      break;
    case OPT_METHOD:
      if (!strcmp(optarg, "sweep")) method = HOCT_CUT_SWEEP;
      else if (!strcmp(optarg, "exact")) method = HOCT_CUT_EXACT;
      else return cli_usage("cut", "--method '%s': want sweep or exact", optarg);
      break;
    case OPT_BRICKS: bricks_dir = optarg; break;
    case OPT_VTK: vtk_dir = optarg; break;
    case OPT_JSON: json = 1; break;
    case 'o': out = optarg; break;
    case 'h': help(stdout); return CLI_OK;
    default: return cli_usage_getopt("cut");
    }
  }
  if (optind >= argc) return cli_usage("cut", "missing the input IN.hoct");
  if (optind + 1 < argc) return cli_usage("cut", "one input at a time ('%s' is extra)", argv[optind + 1]);
  if (out && !*out) return cli_usage("cut", "-o: empty file name");
  if (bricks_dir && !*bricks_dir) return cli_usage("cut", "--bricks: empty folder name");
  if (vtk_dir && !*vtk_dir) return cli_usage("cut", "--vtk: empty folder name");
  if (vtk_dir && bricks_dir && same_folder(vtk_dir, bricks_dir))
    return cli_usage("cut", "--vtk and --bricks name the same folder '%s': each is written "
                     "whole, give two", vtk_dir);
  const char *in = argv[optind];
  if (!cli_is_hoct(in))
    return cli_usage("cut", "'%s' is not a .hoct file (build one with 'hoct build')", in);
  if (json && out && !strcmp(out, "-"))
    return cli_usage("cut", "--json and -o - would both write to standard output");

  hoct_error err = {0};
  hoct_cut_opts o;
  hoct_cut_opts_init(&o);
  hoct_focus_extra extra;
  int frc = cli_focus_resolve(&fo, &o.focus, &extra, "cut");
  if (frc) return frc;
  o.u_focus = uf >= 0 ? uf : extra.u_focus;
  o.u_context = uc >= 0 ? uc : extra.u_context;
  o.brick = (int)brick;
  o.border = (int)border;
  o.budget = budget;
  o.method = method;

  int rc = CLI_FAIL;
  hoct_tree *t = NULL;
  hoct_cut *cut = NULL;
  hoct_bricks *bricks = NULL;
  cli_progress_state prog; /* the step, on a terminal */
  cli_progress_init(&prog);
  cli_progress(&prog, "load", 0);
  double t0 = cli_now();
  if (cli_load_tree(in, cli_default_threads(), &t, &err)) {
    cli_fail_err(&err);
    goto done;
  }
  double t_load = cli_now() - t0;
  hoct_tree_info info;
  hoct_tree_get_info(t, &info);
  o.info = &info;
  t0 = cli_now();
  cli_progress(&prog, "select", 0.3);
  if (hoct_cut_select(t, &o, &cut, &err)) {
    cli_fail_err(&err);
    goto done;
  }
  double t_select = cli_now() - t0, t_bricks = 0, t_write = 0;
  if (cut->note[0]) {
    cli_progress_end(&prog);
    fprintf(stderr, "hoct cut: note: %s\n", cut->note);
  }
  if (bricks_dir || vtk_dir) {
    t0 = cli_now();
    cli_progress(&prog, "bricks", 0.4);
    if (hoct_cut_build_bricks(t, cut, &bricks, &err)) {
      cli_fail_err(&err);
      goto done;
    }
    t_bricks = cli_now() - t0;
    t0 = cli_now();
    cli_progress(&prog, "write bricks", 0.7);
    if (bricks_dir && hoct_bricks_write(bricks, bricks_dir, &err)) {
      cli_fail_err(&err);
      goto done;
    }
    if (vtk_dir && hoct_bricks_write_vtk(cut, bricks, vtk_dir, &err)) {
      cli_fail_err(&err);
      goto done;
    }
    cli_finishing();
    t_write = cli_now() - t0;
  }
  hoct_cut_json_opts jo;
  hoct_cut_json_opts_init(&jo);
  jo.bricks_dir = bricks_dir;
  jo.vtk_dir = vtk_dir;
  if (out && hoct_cut_write_json_opts(cut, bricks, &jo, out, &err)) {
    cli_fail_err(&err);
    goto done;
  }
  cli_finishing();
  cli_progress_end(&prog);
  FILE *rep = out && !strcmp(out, "-") ? stderr : stdout;
  double seam = 0;
  if (bricks)
    for (int64_t q = 0; q < bricks->count; q++)
      if (bricks->seam[q] > seam) seam = bricks->seam[q];
  const char *mname = !cut->budget ? "paper" : cut->method == HOCT_CUT_EXACT ? "exact" : "sweep";
  if (json) {
    cli_json j;
    cli_json_init(&j, rep);
    cli_json_object_begin(&j, NULL);
    cli_json_string(&j, "input", in);
    cli_json_int(&j, "depth", cut->depth);
    cli_json_number(&j, "u_build", cut->u_build);
    cli_json_number(&j, "u_focus", cut->u_focus);
    cli_json_number(&j, "u_context", cut->u_context);
    cli_json_int(&j, "brick", cut->brick);
    cli_json_int(&j, "border", cut->border);
    cli_json_int(&j, "budget_bytes", cut->budget);
    cli_json_string(&j, "method", mname);
    cli_json_string(&j, "note", cut->note);
    cli_json_int(&j, "nodes", cut->count);
    cli_json_int(&j, "texels", cut->texels);
    cli_json_int(&j, "bytes", cut->bytes);
    cli_json_number(&j, "max_error", cut->max_error);
    cli_json_number(&j, "max_weighted_error", cut->max_weighted);
    cli_json_int(&j, "over_tolerance", cut->over_tolerance);
    if (vtk_dir) cli_json_string(&j, "vtk", vtk_dir);
    if (bricks) {
      if (bricks_dir) cli_json_string(&j, "bricks", bricks_dir);
      cli_json_int(&j, "seam_texels", bricks->seam_texels);
      cli_json_number(&j, "max_seam", seam);
    }
    if (out) cli_json_string(&j, "output", out);
    cli_json_object_begin(&j, "seconds");
    cli_json_number(&j, "load", t_load);
    cli_json_number(&j, "select", t_select);
    cli_json_number(&j, "bricks", t_bricks);
    cli_json_number(&j, "write_bricks", t_write);
    cli_json_object_end(&j);
    cli_json_object_end(&j);
    cli_json_finish(&j);
  } else {
    char b1[32], b2[32];
    fprintf(rep, "input     %s: depth %d, built with u = %g\n", in, cut->depth, cut->u_build);
    fprintf(rep, "settings  u_focus %g, u_context %g, brick %d, border %d, %s%s\n",
            cut->u_focus, cut->u_context, cut->brick, cut->border,
            cut->budget ? "budget " : "no budget (paper rule)",
            cut->budget ? cli_size(cut->budget, b1) : "");
    fprintf(rep, "cut       %lld nodes, %lld texels, %s (%s)\n", (long long)cut->count,
            (long long)cut->texels, cli_size(cut->bytes, b2), mname);
    fprintf(rep, "error     max %g, max Imp-weighted %g, %lld nodes above e*\n", cut->max_error,
            cut->max_weighted, (long long)cut->over_tolerance);
    if (vtk_dir)
      fprintf(rep, "vtk       %s/cut.vtm: %lld .vti bricks (open the .vtm in ParaView)\n",
              vtk_dir, (long long)bricks->count);
    if (bricks_dir)
      fprintf(rep, "bricks    %s: %lld files, %lld face texels changed by coarser neighbours (max "
                   "change %g)\n", bricks_dir, (long long)bricks->count,
              (long long)bricks->seam_texels, seam);
    fprintf(rep, "time      load %.3f s, select %.2f ms, bricks %.2f ms, write %.2f s\n", t_load,
            t_select * 1e3, t_bricks * 1e3, t_write);
  }
  rc = CLI_OK;
done:
  hoct_bricks_free(bricks);
  hoct_cut_free(cut);
  hoct_tree_free(t);
  return rc;
}
