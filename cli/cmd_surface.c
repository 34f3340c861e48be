/* hoct surface: the isosurface of a volume or a .hoct as a mesh file, from the Hybrid
 * Octree's surface encoding (DiscMC, lossless merge), with the paper's Table 1/2 statistics. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#include "hoct/cut.h"
#include "hoct/mesh.h"

static void help(FILE *fp) {
  fputs("Usage: hoct surface IN --iso V -o MESH [-u U] [--adaptive] [--unmerged] [--caps]\n"
        "                    [--normals] [--polygons] [--store] [--stats] [--json] [raw options]\n"
        "                    [--box x0,y0,z0,x1,y1,z1 | --range lo,hi | --focus F] [--u-surface E]\n"
        "\n"
        "Extracts the isosurface v = V (inside is v >= V) of IN, a volume or a .hoct file, as a\n"
        "closed, consistently oriented mesh in world coordinates. Every facet lies on one of\n"
        "DiscMC's 13 plane families; coplanar facets are merged without any error, first in the\n"
        "octree (the Hybrid Octree's terminal surface nodes) and then across it for the file.\n"
        "For a .hoct, a surface encoding stored for V is reused; the file is never changed\n"
        "unless --store asks to add the new encoding to it (atomically, after the mesh is\n"
        "written). A volume is encoded in memory with -u first.\n"
        "With a focus (box and/or value range), a multiresolution surface: full resolution\n"
        "where the focus is, and outside the coarsest octree node whose approximation (its\n"
        "corners' DiscMC case) stays within E / Imp of the full-resolution surface, E in\n"
        "cells; seams are closed on the coarser side. It is not stored in the .hoct.\n"
        "\n"
        "Options:\n"
        "  -i, --iso V          the isovalue, in data units (required)\n"
        "  -o, --output MESH    by the extension: .ply (binary), .obj, .stl (binary), .vtk\n"
        "                       (VTK legacy polydata) or .vtp (VTK XML polydata, ParaView),\n"
        "                       written atomically; another extension is a usage error\n"
        "  -u, --max-error U    for a volume input: the encoding's largest error (default 0)\n"
        "      --adaptive       the paper's extraction from the compressed volume: one cell per\n"
        "                       crossed terminal volume node, cracks closed (default: full\n"
        "                       resolution over the decoded volume)\n"
        "      --unmerged       no merging: one facet group per crossed cell\n"
        "      --caps           close the surface on the volume's border (for 3D printing)\n"
        "      --normals        vertex normals from the volume's gradient (not for STL)\n"
        "      --relocate       move vertices from edge midpoints to the interpolated crossing\n"
        "                       (DiscMC's accuracy step: smoother, closer to marching cubes;\n"
        "                       polygons are then no longer exactly planar)\n"
        "      --polygons       write the merged polygons instead of triangles (not for STL)\n"
        "      --store          .hoct input: add the surface encoding to the file (after the\n"
        "                       mesh is written), so that the next run reuses it; without it\n"
        "                       the input is only read\n"
        "      --no-store       the default (kept for older scripts)\n"
        "      --stats          the paper's Table 1/2: terminal surface nodes per configuration\n"
        "                       before and after merging, full resolution and adaptive (with a\n"
        "                       focus: multiresolution) side by side, polygons, triangles,\n"
        "                       simplification rates, Hausdorff distance\n"
        "      --json           machine-readable report on stdout\n"
        "      --threads N      threads (default: the processors, at most 16); the output is\n"
        "                       the same for every count\n"
        "\n"
        "Multiresolution (paper Fig. 5; Imp as in hoct cut):\n"
        CLI_FOCUS_HELP
        "      --u-surface E            tolerated surface error of a coarse node just outside\n"
        "                               the focus, in cells (default 1); E / Imp farther out\n"
        "                               (the focus itself is at full resolution)\n"
        "  -h, --help           this help\n"
        "\n" CLI_RAW_HELP
        "\n"
        "Examples:\n"
        "  hoct surface cthead.nhdr --iso 1500 -o skull.ply --stats\n"
        "  hoct build head.nii.gz -u 4 -o head.hoct && hoct surface head.hoct --iso 600 -o skin.stl --caps\n"
        "  hoct surface head.hoct --iso 600 --adaptive -o skin-adaptive.ply --json\n"
        "  hoct surface head.hoct --iso 1500 --box 60,150,0,200,256,60 -o jaw.ply --stats\n",
        fp);
}

/* Table 1/2 layout for one encoding (before / after merging per configuration). */
static void print_table(FILE *fp, const char *title, const hoct_surface_stats *st) {
  fprintf(fp, "%-22s", title);
  for (int c = 1; c < HOCT_CONFIG_COUNT; c++) fprintf(fp, " %8s", hoct_config_name(c));
  fprintf(fp, " %9s %9s\n", "nodes", "polygons");
  fprintf(fp, "%-22s", "  before merging");
  for (int c = 1; c < HOCT_CONFIG_COUNT; c++) fprintf(fp, " %8lld", (long long)st->nodes_before[c]);
  fprintf(fp, " %9lld %9lld\n", (long long)st->total_before, (long long)st->polygons_before);
  fprintf(fp, "%-22s", "  after merging");
  for (int c = 1; c < HOCT_CONFIG_COUNT; c++) fprintf(fp, " %8lld", (long long)st->nodes_after[c]);
  fprintf(fp, " %9lld %9lld\n", (long long)st->total_after, (long long)st->polygons_after);
  fprintf(fp, "  simplification: %.1f %% of nodes, %.1f %% of polygons (the paper's reading)\n",
          100 * st->rate_nodes, 100 * st->rate_polygons);
  if (st->mode != HOCT_SURFACE_FULL)
    fprintf(fp, "  crack patches: %lld polygons (kept explicit, not merged)\n",
            (long long)st->explicit_polygons);
  if (st->mode == HOCT_SURFACE_MULTIRES)
    fprintf(fp, "  cells: %lld in the focus at full resolution, %lld coarse approximations "
                "(largest recorded error %.3g cells, tolerated %g / Imp)\n",
            (long long)st->focus_cells, (long long)st->approx_cells, st->max_approx_error,
            st->u_surface);
  fprintf(fp, "  time: extract %.3f s, merge %.3f s\n", st->seconds_extract, st->seconds_merge);
}

static const char *mode_name(int mode) {
  return mode == HOCT_SURFACE_ADAPTIVE ? "adaptive" : mode == HOCT_SURFACE_MULTIRES ? "multires" : "full";
}

static void json_stats(cli_json *j, const char *key, const hoct_surface_stats *st) {
  cli_json_object_begin(j, key);
  cli_json_string(j, "mode", mode_name(st->mode));
  cli_json_object_row_begin(j, "nodes_before");
  for (int c = 1; c < HOCT_CONFIG_COUNT; c++) cli_json_int(j, hoct_config_name(c), st->nodes_before[c]);
  cli_json_object_end(j);
  cli_json_object_row_begin(j, "nodes_after");
  for (int c = 1; c < HOCT_CONFIG_COUNT; c++) cli_json_int(j, hoct_config_name(c), st->nodes_after[c]);
  cli_json_object_end(j);
  cli_json_int(j, "total_before", st->total_before);
  cli_json_int(j, "total_after", st->total_after);
  cli_json_int(j, "polygons_before", st->polygons_before);
  cli_json_int(j, "polygons_after", st->polygons_after);
  cli_json_number(j, "rate_nodes", st->rate_nodes);
  cli_json_number(j, "rate_polygons", st->rate_polygons);
  cli_json_int(j, "explicit_polygons", st->explicit_polygons);
  if (st->mode == HOCT_SURFACE_MULTIRES) {
    cli_json_int(j, "focus_cells", st->focus_cells);
    cli_json_int(j, "approx_cells", st->approx_cells);
    cli_json_number(j, "max_approx_error", st->max_approx_error);
    cli_json_number(j, "u_surface", st->u_surface);
  }
  cli_json_number(j, "seconds_extract", st->seconds_extract);
  cli_json_number(j, "seconds_merge", st->seconds_merge);
  cli_json_object_end(j);
}


/* Symmetric Hausdorff distance (sampled, index units) between two encodings. */
static hoct_status distance(const hoct_hsurface *a, const hoct_hsurface *b, int threads,
                            double *hd, hoct_error *err) {
  hoct_xpolygon *pa = NULL, *pb = NULL;
  size_t na = 0, nb = 0;
  double ab = 0, ba = 0;
  hoct_surface_opts so;
  hoct_surface_opts_init(&so);
  so.threads = threads;
  hoct_status st = hoct_hsurface_polygons(a, &so, &pa, &na, err);
  if (!st) st = hoct_hsurface_polygons(b, &so, &pb, &nb, err);
  if (!st && na && nb) st = hoct_surface_hausdorff(pa, na, pb, nb, 0.25, &ab, &ba, err);
  free(pa);
  free(pb);
  *hd = ab > ba ? ab : ba;
  return st;
}

int cmd_surface(int argc, char **argv) {
  enum { OPT_JSON = CLI_OPT_FIRST_FREE, OPT_ADAPTIVE, OPT_UNMERGED, OPT_CAPS, OPT_NORMALS,
         OPT_POLYGONS, OPT_STATS, OPT_NOSTORE, OPT_STORE, OPT_RELOCATE, OPT_USURF, OPT_THREADS };
  static const struct option longopts[] = {
      {"iso", required_argument, NULL, 'i'},       {"output", required_argument, NULL, 'o'},
      {"max-error", required_argument, NULL, 'u'}, {"adaptive", no_argument, NULL, OPT_ADAPTIVE},
      {"unmerged", no_argument, NULL, OPT_UNMERGED}, {"caps", no_argument, NULL, OPT_CAPS},
      {"normals", no_argument, NULL, OPT_NORMALS}, {"polygons", no_argument, NULL, OPT_POLYGONS},
      {"stats", no_argument, NULL, OPT_STATS},     {"no-store", no_argument, NULL, OPT_NOSTORE},
      {"store", no_argument, NULL, OPT_STORE},     {"relocate", no_argument, NULL, OPT_RELOCATE}, {"u-surface", required_argument, NULL, OPT_USURF},
      {"threads", required_argument, NULL, OPT_THREADS},
      CLI_FOCUS_LONGOPTS,
      {"json", no_argument, NULL, OPT_JSON},       {"help", no_argument, NULL, 'h'},
      CLI_RAW_LONGOPTS,                            {NULL, 0, NULL, 0}};
  cli_read rd;
  memset(&rd, 0, sizeof rd);
  int c, have_iso = 0, adaptive = 0, unmerged = 0, caps = 0, normals = 0, polygons = 0;
  int stats = 0, want_store = 0, json = 0, relocate = 0;
  double iso = 0, u = 0, u_surface = -1;
  int64_t threads = cli_default_threads();
  cli_focus fo;
  memset(&fo, 0, sizeof fo);
  const char *out = NULL;
  while ((c = getopt_long(argc, argv, "hi:o:u:", longopts, NULL)) != -1) {
    int r = cli_read_option(&rd, c, optarg, "surface");
    if (r < 0) return CLI_USAGE;
    if (r > 0) continue;
    r = cli_focus_option(&fo, c, optarg, "surface");
    if (r < 0) return CLI_USAGE;
    if (r > 0) continue;
    switch (c) {
    case 'i':
      if (!cli_parse_double(optarg, &iso))
        return cli_usage("surface", "--iso '%s': want a finite number (the isovalue)", optarg);
      have_iso = 1;
      break;
    case 'o': out = optarg; break;
    case 'u':
      if (!cli_parse_double(optarg, &u) || u < 0)
        return cli_usage("surface", "-u '%s': want a number >= 0", optarg);
      break;
    case OPT_ADAPTIVE: adaptive = 1; break;
    case OPT_UNMERGED: unmerged = 1; break;
    case OPT_CAPS: caps = 1; break;
    case OPT_NORMALS: normals = 1; break;
    case OPT_POLYGONS: polygons = 1; break;
    case OPT_STATS: stats = 1; break;
    case OPT_NOSTORE: want_store = 0; break;
    case OPT_STORE: want_store = 1; break;
    case OPT_RELOCATE: relocate = 1; break;
    case OPT_JSON: json = 1; break;
    case OPT_THREADS:
      if (!cli_parse_int64(optarg, &threads) || threads < 1 || threads > 64)
        return cli_usage("surface", "--threads '%s': want 1 .. 64", optarg);
      break;
    case OPT_USURF:
      if (!cli_parse_double(optarg, &u_surface) || u_surface < 0)
        return cli_usage("surface", "--u-surface '%s': want a number >= 0 (cells)", optarg);
      break;
    case 'h': help(stdout); return CLI_OK;
    default: return cli_usage_getopt("surface");
    }
  }
  if (optind >= argc) return cli_usage("surface", "missing the input IN (a volume or a .hoct)");
  if (optind + 1 < argc) return cli_usage("surface", "one input at a time ('%s' is extra)", argv[optind + 1]);
  if (!have_iso) return cli_usage("surface", "missing --iso V");
  if (!out || !*out) return cli_usage("surface", "missing -o MESH");
  if (cli_read_check(&rd, "surface")) return CLI_USAGE;
  int multires = cli_focus_given(&fo);
  if (!multires && (fo.world || fo.falloff > 0 || fo.floor_ > 0 || u_surface >= 0))
    return cli_usage("surface", "--world, --falloff, --floor and --u-surface need a focus "
                     "(--box, --range or --focus)");
  if (multires && adaptive)
    return cli_usage("surface", "--adaptive and a focus exclude each other (a focus already "
                     "gives a multiresolution surface)");
  hoct_msurface_opts mso;
  hoct_msurface_opts_init(&mso);
  if (multires) {
    int frc = cli_focus_resolve(&fo, &mso.focus, NULL, "surface");
    if (frc) return frc;
    mso.u_surface = u_surface;
    mso.merge = !unmerged;
    mso.threads = (int)threads;
  }
  const char *in = argv[optind];
  if (cli_same_file(in, out)) return cli_usage("surface", "-o '%s' would overwrite the input", out);
  hoct_mesh_format fmt = hoct_mesh_format_from_name(out);
  if (!fmt && cli_is_plain_output(out) && !cli_is_stdout(out))
    return cli_usage("surface", "-o '%s': a mesh file must end in .ply, .obj, .stl, .vtk (VTK "
                     "legacy) or .vtp (VTK XML)", out);
  if (fmt == HOCT_MESH_STL && (normals || polygons))
    return cli_usage("surface", "%s%s%s: STL holds triangles with face normals only (use .ply, "
                     ".obj, .vtk or .vtp)", normals ? "--normals" : "",
                     normals && polygons ? " and " : "", polygons ? "--polygons" : "");
  int is_hoct = !rd.raw_given && cli_is_hoct(in);
  if (want_store && !is_hoct)
    return cli_usage("surface", "--store: '%s' is not a .hoct file (only a .hoct stores surfaces)", in);
  if (want_store && (multires || unmerged))
    return cli_usage("surface", "--store: %s surface is not stored (only merged full or "
                     "adaptive ones are)", multires ? "a multiresolution" : "an unmerged");
  FILE *rep = strcmp(out, "-") == 0 ? stderr : stdout;

  hoct_error err = {0};
  hoct_tree *tree = NULL;
  hoct_volume *vol = NULL;
  hoct_hsurface *surf = NULL, *other = NULL;
  hoct_mesh *mesh = NULL;
  int rc = CLI_FAIL, reused = 0, store = 0;
  /* a bar on a terminal: the step and the share of the steps done (the encoding of a volume
   * input reports its own progress) */
  cli_progress_state prog;
  cli_progress_init(&prog);
  cli_progress(&prog, "load", 0);
  double t0 = cli_now();
  if (is_hoct) {
    if (cli_load_tree(in, (int)threads, &tree, &err)) { cli_fail_err(&err); goto done; }
  } else {
    if ((rc = cli_read_volume(&rd, in, &vol))) goto done;
    rc = CLI_FAIL;
    hoct_build_opts bo;
    hoct_build_opts_init(&bo);
    bo.u = u;
    bo.progress = cli_progress;
    bo.progress_ctx = &prog;
    if (hoct_tree_build(vol, &bo, &tree, &err)) { cli_fail_err(&err); goto done; }
  }
  double t_load = cli_now() - t0;
  hoct_tree_info ti;
  hoct_tree_get_info(tree, &ti);
  hoct_surface_mode mode = adaptive ? HOCT_SURFACE_ADAPTIVE : HOCT_SURFACE_FULL;
  hoct_surface_opts sopt;
  hoct_surface_opts_init(&sopt);
  sopt.mode = mode;
  sopt.merge = !unmerged;
  sopt.threads = (int)threads;
  t0 = cli_now();
  hoct_status st;
  char note[256] = "";
  cli_progress(&prog, multires ? "multires surface" : adaptive ? "adaptive surface" : "surface", 0.3);
  if (multires)
    st = hoct_hsurface_build_focus(tree, iso, &mso, &surf, note, &err);
  else if (is_hoct && !unmerged) {
    /* stored (with --store) after the mesh is written (below): an interrupted run, or one
     * whose input cannot be written, still leaves the mesh or changes nothing */
    st = hoct_hsurface_load(in, tree, iso, mode, &surf, &err);
    reused = !st && surf;
    store = !st && !surf && want_store;
    if (!st && !surf) st = hoct_hsurface_build(tree, iso, &sopt, &surf, &err);
  } else
    st = hoct_hsurface_build(tree, iso, &sopt, &surf, &err);
  if (st) { cli_fail_err(&err); goto done; }
  double t_surface = cli_now() - t0;
  if (note[0]) {
    cli_progress_end(&prog);
    fprintf(stderr, "hoct surface: note: %s\n", note);
  }
  /* --adaptive differs from full resolution only through crossed cells above the leaves */
  int64_t coarse_cells = 0;
  if (adaptive) {
    hoct_surface_stats as;
    hoct_hsurface_get_stats(surf, &as);
    for (int l = 0; l < ti.depth && l < 64; l++) coarse_cells += as.cells_per_level[l];
    if (coarse_cells == 0) {
      cli_progress_end(&prog);
      if (ti.u_nodal == 0)
        fprintf(stderr, "hoct surface: note: --adaptive changes nothing here: all of u = %g went "
                        "to quantization (nodal part 0), so terminal nodes above the leaves are "
                        "exactly trilinear and none is crossed; %s with --q 0 (or --q below "
                        "-u) to let the octree coarsen\n", ti.u,
                is_hoct ? "rebuild the .hoct" : "encode it with 'hoct build'");
      else
        fprintf(stderr, "hoct surface: note: --adaptive changes nothing here: no terminal node "
                        "above the leaves is crossed by iso %g (their error is bounded by the "
                        "nodal part %g of u; where the surface is, the octree keeps leaves)\n",
                iso, ti.u_nodal);
    }
  }
  hoct_surface_stats ss, so;
  double hausdorff = 0;
  hoct_hsurface_get_stats(surf, &ss);
  memset(&so, 0, sizeof so);
  if (stats) { /* the other mode, for the side-by-side table */
    cli_progress(&prog, "statistics", 0.5);
    hoct_surface_opts oopt = sopt;
    oopt.mode = adaptive || multires ? HOCT_SURFACE_FULL : HOCT_SURFACE_ADAPTIVE;
    if (hoct_hsurface_build(tree, iso, &oopt, &other, &err)) {
      cli_fail_err(&err);
      goto done;
    }
    hoct_hsurface_get_stats(other, &so);
    if (distance(surf, other, (int)threads, &hausdorff, &err)) { cli_fail_err(&err); goto done; }
  }

  hoct_mesh_opts mo;
  hoct_mesh_opts_init(&mo);
  mo.merge = !unmerged;
  mo.caps = caps;
  mo.normals = normals;
  mo.relocate = relocate;
  mo.threads = (int)threads;
  mo.vol = hoct_tree_volume(tree);
  mo.iso = iso;
  t0 = cli_now();
  cli_progress(&prog, "mesh", 0.7);
  if (hoct_mesh_build_hsurface(surf, &mo, &mesh, &err)) { cli_fail_err(&err); goto done; }
  double t_mesh = cli_now() - t0;
  hoct_mesh_stats ms;
  if (hoct_mesh_check(mesh, &ms, &err)) { cli_fail_err(&err); goto done; }
  hoct_mesh_write_opts wo = {HOCT_MESH_AUTO, polygons, 0};
  t0 = cli_now();
  cli_progress(&prog, "write", 0.9);
  if (hoct_mesh_write(mesh, out, &wo, &err)) { cli_fail_err(&err); goto done; }
  cli_finishing();
  cli_progress_end(&prog);
  if (polygons && (fmt == HOCT_MESH_PLY || fmt == HOCT_MESH_AUTO)) {
    size_t big = 0, most = 0;
    for (size_t p = 0; p < mesh->npolys; p++) {
      size_t n = mesh->poly_off[p + 1] - mesh->poly_off[p];
      if (n > 255) big++;
      if (n > most) most = n;
    }
    if (big)
      fprintf(stderr, "hoct surface: note: %zu polygons have more than 255 vertices (up to %zu); "
                      "the PLY counts them in a uint, but VTK's PLY reader (ParaView, 3D "
                      "Slicer) keeps 8 bits of a count: use .vtp, .vtk or .obj there\n", big, most);
  }
  if (store && hoct_hsurface_save(surf, in, &err)) {
    cli_fail("%s is written, but --store could not add the surface to the input: %s", out,
             err.msg);
    goto done;
  }
  double t_write = cli_now() - t0;
  int empty = ms.triangles == 0;
  const char *why_empty = iso <= ti.value_min ? "the isovalue is at or below every sample"
                          : iso > ti.value_max ? "the isovalue is above every sample"
                                                 : "no cell is crossed";

  if (json) {
    cli_json j;
    cli_json_init(&j, rep);
    cli_json_object_begin(&j, NULL);
    cli_json_string(&j, "input", in);
    cli_json_string(&j, "output", out);
    cli_json_number(&j, "iso", iso);
    cli_json_string(&j, "mode", mode_name(ss.mode));
    cli_json_bool(&j, "merged", !unmerged);
    cli_json_bool(&j, "reused_stored_encoding", reused);
    cli_json_bool(&j, "stored", store);
    if (adaptive) cli_json_int(&j, "adaptive_coarse_cells", coarse_cells);
    cli_json_number(&j, "u", ti.u);
    cli_json_bool(&j, "empty", empty);
    cli_json_int(&j, "vertices", (int64_t)ms.vertices);
    cli_json_int(&j, "triangles", (int64_t)ms.triangles);
    cli_json_int(&j, "polygons", (int64_t)ms.polygons);
    cli_json_int(&j, "boundary_edges", (int64_t)ms.boundary_edges);
    cli_json_int(&j, "boundary_edges_off_border", (int64_t)ms.boundary_off_box);
    cli_json_int(&j, "euler", ms.euler);
    cli_json_number(&j, "area_world", ms.world_area);
    cli_json_number(&j, "volume_world", ms.world_volume);
    json_stats(&j, "encoding", &ss);
    if (stats) {
      json_stats(&j, "other_mode", &so);
      cli_json_number(&j, multires ? "hausdorff_full_multires" : "hausdorff_full_adaptive", hausdorff);
    }
    cli_json_object_begin(&j, "seconds");
    cli_json_number(&j, "load", t_load);
    cli_json_number(&j, "surface", t_surface);
    cli_json_number(&j, "mesh", t_mesh);
    cli_json_number(&j, "write", t_write);
    cli_json_object_end(&j);
    cli_json_object_end(&j);
    cli_json_finish(&j);
  } else {
    fprintf(rep, "input     %s (u = %g)\n", in, ti.u);
    fprintf(rep, "surface   iso %g, %s, %s%s\n", iso,
            multires ? "multiresolution" : adaptive ? "adaptive" : "full resolution",
            unmerged ? "unmerged" : "merged",
            reused ? ", stored encoding reused" : store ? ", encoding stored into the input" : "");
    if (empty) fprintf(rep, "empty     %s; an empty mesh was written\n", why_empty);
    if (multires)
      fprintf(rep, "focus     %lld cells at full resolution, %lld coarse cells outside (largest "
                   "recorded error %.3g cells), %lld crack patches\n", (long long)ss.focus_cells,
              (long long)ss.approx_cells, ss.max_approx_error, (long long)ss.explicit_polygons);
    fprintf(rep, "mesh      %s: %zu polygons, %zu triangles, %zu vertices\n", out, ms.polygons,
            ms.triangles, ms.vertices);
    if (ms.boundary_edges == 0)
      fprintf(rep, "closed    yes: every edge is shared by two triangles; Euler %lld\n",
              (long long)ms.euler);
    else if (ms.boundary_off_box == 0)
      fprintf(rep, "closed    inside the volume: %zu open edges, all on the volume's border "
                   "(--caps closes them); Euler %lld\n", ms.boundary_edges, (long long)ms.euler);
    else
      fprintf(rep, "closed    no: %zu open edges, %zu of them inside the volume (not on its "
                   "border); Euler %lld\n", ms.boundary_edges, ms.boundary_off_box,
              (long long)ms.euler);
    fprintf(rep, "size      area %.6g, enclosed volume %.6g (world units)\n", ms.world_area,
            ms.world_volume);
    fprintf(rep, "time      load %.2f s, surface %.3f s, mesh %.3f s, write %.3f s\n", t_load,
            t_surface, t_mesh, t_write);
    if (stats && multires) {
      fputc('\n', rep);
      int64_t pm = ss.polygons_after + ss.explicit_polygons;
      print_table(rep, "full resolution", &so);
      print_table(rep, "multiresolution", &ss);
      fprintf(rep, "polygons: %lld multiresolution against %lld at full resolution (%.1f %% fewer), "
                   "symmetric Hausdorff distance %.3g (index units, sampled)\n", (long long)pm,
              (long long)so.polygons_after,
              so.polygons_after ? 100.0 * (1.0 - (double)pm / (double)so.polygons_after) : 0.0,
              hausdorff);
    } else if (stats) {
      fputc('\n', rep);
      const hoct_surface_stats *full = adaptive ? &so : &ss, *ad = adaptive ? &ss : &so;
      print_table(rep, "full resolution", full);
      print_table(rep, "adaptive (compressed)", ad);
      fprintf(rep, "symmetric Hausdorff distance, adaptive to full resolution: %.3g (index units,"
                   " sampled)\n", hausdorff);
      fprintf(rep, "(full resolution: every leaf cell of the decoded volume, at u = 0 the original,"
                   " the paper's Table 1; adaptive: one cell per terminal volume node, its Table 2."
                   " Build with --q 0 to give u to the octree and make the adaptive cells coarser)\n");
    }
  }
  rc = CLI_OK;
done:
  hoct_mesh_free(mesh);
  hoct_hsurface_free(other);
  hoct_hsurface_free(surf);
  hoct_tree_free(tree);
  hoct_volume_free(vol);
  return rc;
}
