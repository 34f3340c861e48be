/* hoct render: an image of a .hoct (or a volume, encoded losslessly on the fly): the cut's
 * bricks and the surface composited in depth order, written as PNG. A thin layer over
 * hoct/render.h. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "cli.h"
#include "hoct/render.h"

static void help(FILE *fp) {
  fputs("Usage: hoct render IN.hoct|VOLUME -o out.png [--scene FILE.json] [--iso V]\n"
        "                   [--tf ct-bone|ct-skin|mri|FILE] [--mode hybrid|volume|surface]\n"
        "                   [--view AZ,EL] [--size WxH] [--budget SIZE] [--box ...]\n"
        "                   [--orbit N] [--depth depth.png] [--renderer auto|cpu|gl] [--threads N]\n"
        "\n"
        "Renders the octree's multiresolution cut (texture bricks, one slice per texel layer,\n"
        "perpendicular to the brick axis closest to the view) and the isosurface's polygons,\n"
        "each drawn between the two slices that bound it, so that surface and volume\n"
        "composite in true depth order (paper section 5). Without --budget or a focus the\n"
        "cut is the full-resolution one; with a focus and no budget, the paper's rule. The\n"
        "scene file gives the camera, image, transfer function, material and lights (see\n"
        "docs/cli.md); options given here win over it.\n"
        "\n"
        "Options:\n"
        "  -o, --output FILE.png        the image (8-bit RGBA), written atomically\n"
        "      --scene FILE.json        scene file\n"
        "      --iso V                  the surface's isovalue (hybrid and surface modes)\n"
        "      --tf NAME|FILE           transfer function: ct-bone (default), ct-skin, mri,\n"
        "                               or a JSON file (ParaView colour map or hoct's own)\n"
        "      --mode M                 hybrid (default), volume or surface\n"
        "      --view AZ,EL             camera azimuth and elevation, degrees (30,20)\n"
        "      --distance D             eye distance, radii of the bounding sphere (3.5)\n"
        "      --orthographic           parallel projection\n"
        "      --up X,Y,Z               world direction shown upwards (0,0,1); a CT whose z\n"
        "                               runs from the head down: 0,0,-1\n"
        "      --size WxH               image size in pixels (512x512; at most 16384 a side)\n"
        "      --flat                   flat shading (the polygons' planes) instead of the\n"
        "                               volume's gradient\n"
        "      --budget SIZE            texture memory for the cut: 8MB, 8MiB, 512KiB or bytes\n"
        CLI_FOCUS_HELP
        "      --brick N                brick capacity, texels per side with borders (64)\n"
        "      --surface full|multires  the surface: full resolution (default), or full\n"
        "                               resolution in the focus and coarser outside (paper\n"
        "                               Fig. 5; needs a focus)\n"
        "      --orbit N                N views around the volume (azimuth in 360/N steps),\n"
        "                               written to OUT_000.png, OUT_001.png, ...\n"
        "      --depth FILE.png         also the depth image (16-bit grey, 65535: nothing)\n"
        "      --renderer auto|cpu|gl   gl: OpenGL through EGL (a GPU, else Mesa's llvmpipe);\n"
        "                               cpu: the reference; auto (default): gl where an EGL\n"
        "                               device works, else cpu with a notice on stderr\n"
        "  -u U                         error bound when encoding a volume input (0)\n"
        "      --threads N              threads (default: the processors, at most 16); the\n"
        "                               image is the same for every count\n"
        "      --json                   machine-readable summary on stdout\n"
        "  -h, --help                   this help\n"
        "\n"
        "Exit status: 0 ok, 1 failure, 2 usage error.\n"
        "\n"
        "Examples:\n"
        "  hoct render head.hoct --iso 1500 -o head.png\n"
        "  hoct render head.hoct --iso 1500 --tf ct-skin --budget 4MiB --view -90,10 --up 0,0,-1 -o h4.png\n"
        "  hoct render head.nhdr --mode volume --tf ct-skin --size 256x256 -o vol.png\n"
        "  hoct render head.hoct --scene scene.json --orbit 36 -o frames/head.png\n",
        fp);
}

static int parse_wxh(const char *s, int64_t *w, int64_t *h) {
  char *end;
  long long a = strtoll(s, &end, 10);
  if (end == s || (*end != 'x' && *end != 'X' && *end != ',')) return 0;
  const char *t = end + 1;
  long long b = strtoll(t, &end, 10);
  if (end == t || *end) return 0;
  *w = a, *h = b;
  return 1;
}

/* OUT.png -> OUT_007.png */
static void frame_name(const char *out, int i, char *buf, size_t n) {
  const char *dot = strrchr(out, '.');
  const char *slash = strrchr(out, '/');
  if (!dot || (slash && dot < slash)) dot = out + strlen(out);
  snprintf(buf, n, "%.*s_%03d%s", (int)(dot - out), out, i, dot);
}

int cmd_render(int argc, char **argv) {
  enum { OPT_SCENE = CLI_OPT_FIRST_FREE, OPT_ISO, OPT_TF, OPT_MODE, OPT_VIEW, OPT_SIZE,
         OPT_BUDGET, OPT_BRICK, OPT_ORBIT, OPT_DEPTH, OPT_RENDERER, OPT_THREADS, OPT_JSON,
         OPT_DIST, OPT_ORTHO, OPT_FLAT, OPT_UP, OPT_SURF };
  static const struct option longopts[] = {
      CLI_FOCUS_LONGOPTS,
      {"scene", required_argument, NULL, OPT_SCENE},   {"iso", required_argument, NULL, OPT_ISO},
      {"tf", required_argument, NULL, OPT_TF},         {"mode", required_argument, NULL, OPT_MODE},
      {"view", required_argument, NULL, OPT_VIEW},     {"size", required_argument, NULL, OPT_SIZE},
      {"budget", required_argument, NULL, OPT_BUDGET}, {"brick", required_argument, NULL, OPT_BRICK},
      {"orbit", required_argument, NULL, OPT_ORBIT},   {"depth", required_argument, NULL, OPT_DEPTH},
      {"renderer", required_argument, NULL, OPT_RENDERER},
      {"threads", required_argument, NULL, OPT_THREADS},
      {"distance", required_argument, NULL, OPT_DIST}, {"orthographic", no_argument, NULL, OPT_ORTHO},
      {"flat", no_argument, NULL, OPT_FLAT},           {"up", required_argument, NULL, OPT_UP},
      {"surface", required_argument, NULL, OPT_SURF},           {"json", no_argument, NULL, OPT_JSON},
      {"output", required_argument, NULL, 'o'},        {"help", no_argument, NULL, 'h'},
      {NULL, 0, NULL, 0}};
  const char *out = NULL, *scene_file = NULL, *tf_arg = NULL, *mode_arg = NULL, *depth_out = NULL;
  const char *view_arg = NULL, *size_arg = NULL;
  double up[3];
  int have_up = 0;
  cli_focus fo;
  memset(&fo, 0, sizeof fo);
  double iso = NAN, dist = -1, u = 0;
  int64_t budget = 0, brick = 64, orbit = 0, threads = cli_default_threads();
  int json = 0, ortho = 0, flat = 0, c, multires = 0;
  int renderer = 0; /* 0 auto, 1 cpu, 2 gl */
  optind = 1;
  while ((c = getopt_long(argc, argv, "ho:u:", longopts, NULL)) != -1) {
    int r = cli_focus_option(&fo, c, optarg, "render");
    if (r < 0) return CLI_USAGE;
    if (r > 0) continue;
    switch (c) {
    case OPT_SCENE: scene_file = optarg; break;
    case OPT_ISO:
      if (!cli_parse_double(optarg, &iso)) return cli_usage("render", "--iso '%s': want a number", optarg);
      break;
    case OPT_TF: tf_arg = optarg; break;
    case OPT_MODE:
      if (strcmp(optarg, "hybrid") && strcmp(optarg, "volume") && strcmp(optarg, "surface"))
        return cli_usage("render", "--mode '%s': want hybrid, volume or surface", optarg);
      mode_arg = optarg;
      break;
    case OPT_VIEW: view_arg = optarg; break;
    case OPT_SIZE: size_arg = optarg; break;
    case OPT_BUDGET:
      if (!cli_parse_size(optarg, &budget) || budget <= 0)
        return cli_usage("render", "--budget '%s': want a size > 0: " CLI_SIZE_UNITS, optarg);
      break;
    case OPT_BRICK:
      if (!cli_parse_int64(optarg, &brick) || brick < 4 || brick > 1024)
        return cli_usage("render", "--brick '%s': want texels per side, 4 .. 1024", optarg);
      break;
    case OPT_ORBIT:
      if (!cli_parse_int64(optarg, &orbit) || orbit < 1 || orbit > 3600)
        return cli_usage("render", "--orbit '%s': want 1 .. 3600 views", optarg);
      break;
    case OPT_DEPTH: depth_out = optarg; break;
    case OPT_RENDERER:
      if (!strcmp(optarg, "auto")) renderer = 0;
      else if (!strcmp(optarg, "cpu")) renderer = 1;
      else if (!strcmp(optarg, "gl")) renderer = 2;
      else return cli_usage("render", "--renderer '%s': want auto, cpu or gl", optarg);
      break;
    case OPT_THREADS:
      if (!cli_parse_int64(optarg, &threads) || threads < 1 || threads > 64)
        return cli_usage("render", "--threads '%s': want 1 .. 64", optarg);
      break;
    case OPT_DIST:
      if (!cli_parse_double(optarg, &dist) || !(dist > 1))
        return cli_usage("render", "--distance '%s': want a number > 1 (radii)", optarg);
      break;
    case 'u':
      if (!cli_parse_double(optarg, &u) || u < 0) return cli_usage("render", "-u '%s': want a number >= 0", optarg);
      break;
    case OPT_UP:
      if (!cli_parse_double_3(optarg, up) || (up[0] == 0 && up[1] == 0 && up[2] == 0))
        return cli_usage("render", "--up '%s': want a non-zero vector X,Y,Z", optarg);
      have_up = 1;
      break;
    case OPT_SURF:
      if (!strcmp(optarg, "full")) multires = 0;
      else if (!strcmp(optarg, "multires")) multires = 1;
      else return cli_usage("render", "--surface '%s': want full or multires", optarg);
      break;
    case OPT_ORTHO: ortho = 1; break;
    case OPT_FLAT: flat = 1; break;
    case OPT_JSON: json = 1; break;
    case 'o': out = optarg; break;
    case 'h': help(stdout); return CLI_OK;
    default: return cli_usage_getopt("render");
    }
  }
  if (optind >= argc) return cli_usage("render", "missing the input IN.hoct or VOLUME");
  if (optind + 1 < argc) return cli_usage("render", "one input at a time ('%s' is extra)", argv[optind + 1]);
  if (!out || !*out) return cli_usage("render", "missing -o out.png");
  if (depth_out && !*depth_out) return cli_usage("render", "--depth: empty file name");
  if (orbit && depth_out) return cli_usage("render", "--orbit and --depth together are not supported");
  const char *in = argv[optind];

  /* the scene: defaults, then the file, then the options */
  hoct_error err = {0};
  hoct_scene sc;
  hoct_scene_init(&sc);
  if (scene_file && hoct_scene_read(scene_file, &sc, &err)) return cli_fail_err(&err);
  if (tf_arg && hoct_tf_preset(tf_arg, &sc.tf, NULL) && hoct_tf_read(tf_arg, &sc.tf, &err))
    return cli_fail_err(&err);
  if (mode_arg)
    sc.mode = !strcmp(mode_arg, "volume") ? HOCT_RENDER_VOLUME
              : !strcmp(mode_arg, "surface") ? HOCT_RENDER_SURFACE : HOCT_RENDER_HYBRID;
  if (view_arg) {
    double v[2];
    char *end;
    v[0] = strtod(view_arg, &end);
    if (end == view_arg || *end != ',' || !cli_parse_double(end + 1, &v[1]) || !isfinite(v[0]) ||
        v[1] < -90 || v[1] > 90)
      return cli_usage("render", "--view '%s': want AZ,EL in degrees (EL in -90 .. 90)", view_arg);
    sc.camera.azimuth = v[0], sc.camera.elevation = v[1];
  }
  if (size_arg) {
    int64_t w, h;
    if (!parse_wxh(size_arg, &w, &h))
      return cli_usage("render", "--size '%s': want WxH, such as 512x512", size_arg);
    if (w < 1 || h < 1 || w > HOCT_RENDER_MAX_SIDE || h > HOCT_RENDER_MAX_SIDE ||
        w * h > HOCT_RENDER_MAX_PIXELS)
      return cli_usage("render", "--size '%s': want 1 .. %d pixels a side and at most %lld "
                       "pixels", size_arg, HOCT_RENDER_MAX_SIDE, (long long)HOCT_RENDER_MAX_PIXELS);
    sc.width = (int)w, sc.height = (int)h;
  }
  if (dist > 0) sc.camera.distance = dist;
  if (ortho) sc.camera.projection = HOCT_ORTHOGRAPHIC;
  if (have_up) memcpy(sc.camera.up, up, sizeof up);
  if (flat) sc.normals = HOCT_NORMALS_FLAT;
  if (!isnan(iso)) sc.iso = iso;
  if (hoct_scene_check(&sc, &err)) return cli_usage("render", "%s", err.msg);
  if (sc.mode != HOCT_RENDER_VOLUME && isnan(sc.iso))
    return cli_usage("render", "%s mode needs an isovalue: --iso V (or \"iso\" in the scene), or "
                     "--mode volume", sc.mode == HOCT_RENDER_SURFACE ? "surface" : "hybrid");

  hoct_cut_opts co;
  hoct_cut_opts_init(&co);
  hoct_focus_extra extra;
  int frc = cli_focus_resolve(&fo, &co.focus, &extra, "render");
  if (frc) return frc;
  if (multires && !cli_focus_given(&fo))
    return cli_usage("render", "--surface multires needs a focus (--box, --range or --focus)");

  int rc = CLI_FAIL;
  hoct_tree *t = NULL;
  hoct_volume *vol = NULL;
  hoct_cut *cut = NULL;
  hoct_bricks *bricks = NULL;
  hoct_hsurface *surf = NULL;
  hoct_render_data *data = NULL;
  hoct_render_gl_context *gl = NULL;
  hoct_image *im = NULL;
  double t0 = cli_now();
  if (cli_is_hoct(in)) {
    if (cli_load_tree(in, (int)threads, &t, &err)) { cli_fail_err(&err); goto done; }
  } else {
    cli_read rd;
    memset(&rd, 0, sizeof rd);
    if ((rc = cli_read_volume(&rd, in, &vol))) goto done;
    rc = CLI_FAIL;
    hoct_build_opts bo;
    hoct_build_opts_init(&bo);
    bo.u = u;
    if (hoct_tree_build(vol, &bo, &t, &err)) { cli_fail_err(&err); goto done; }
    hoct_volume_free(vol);
    vol = NULL;
  }
  double t_load = cli_now() - t0;
  int64_t dims[3];
  int depth;
  double ubuild;
  hoct_tree_shape(t, dims, &depth, &ubuild);
  co.u_focus = extra.u_focus >= 0 ? extra.u_focus : -1;
  co.u_context = extra.u_context >= 0 ? extra.u_context : -1;
  if (!cli_focus_given(&fo) && !budget && co.u_context < 0) co.u_context = ubuild; /* full res */
  co.budget = budget;
  co.brick = (int)brick;
  hoct_tree_info info;
  hoct_tree_get_info(t, &info);
  co.info = &info;
  t0 = cli_now();
  if (hoct_cut_select(t, &co, &cut, &err)) {
    cli_fail_err(&err);
    goto done;
  }
  if (cut->note[0]) fprintf(stderr, "hoct render: note: %s\n", cut->note);
  if (hoct_cut_build_bricks(t, cut, &bricks, &err)) { cli_fail_err(&err); goto done; }
  double t_cut = cli_now() - t0;
  t0 = cli_now();
  hoct_surface_opts so;
  hoct_surface_opts_init(&so);
  so.threads = (int)threads;
  if (sc.mode != HOCT_RENDER_VOLUME && multires) {
    hoct_msurface_opts mso;
    hoct_msurface_opts_init(&mso);
    mso.focus = co.focus;
    mso.threads = (int)threads;
    if (hoct_hsurface_build_focus(t, sc.iso, &mso, &surf, NULL, &err)) { cli_fail_err(&err); goto done; }
  } else if (sc.mode != HOCT_RENDER_VOLUME) {
    if (cli_is_hoct(in) &&
        hoct_hsurface_load(in, t, sc.iso, HOCT_SURFACE_FULL, &surf, &err)) {
      cli_fail_err(&err);
      goto done;
    }
    if (!surf && hoct_hsurface_build(t, sc.iso, &so, &surf, &err)) { cli_fail_err(&err); goto done; }
  }
  double t_surf = cli_now() - t0;
  hoct_render_opts ro;
  hoct_render_opts_init(&ro);
  ro.threads = (int)threads;
  cli_progress_state prog;
  cli_progress_init(&prog);
  ro.progress = cli_progress;
  ro.progress_ctx = &prog;
  t0 = cli_now();
  if (hoct_render_prepare(t, cut, bricks, surf, &ro, &data, &err)) { cli_fail_err(&err); goto done; }
  double t_prep = cli_now() - t0;
  hoct_bricks_free(bricks);
  bricks = NULL;
  if (renderer != 1 && hoct_render_gl_open(data, &ro, &gl, &err)) {
    if (renderer == 2) { cli_fail_err(&err); goto done; }
    fprintf(stderr, "hoct render: OpenGL unavailable (%s); using the CPU renderer\n", err.msg);
  }
  int frames = orbit ? (int)orbit : 1;
  double az0 = sc.camera.azimuth, t_render = 0;
  hoct_render_stats st;
  memset(&st, 0, sizeof st);
  for (int f = 0; f < frames; f++) {
    char name[4200];
    if (orbit) {
      frame_name(out, f, name, sizeof name);
      sc.camera.azimuth = az0 + 360.0 * f / frames;
    } else {
      snprintf(name, sizeof name, "%s", out);
    }
    if (gl ? hoct_render_gl_draw(gl, &sc, &ro, &im, &st, &err)
           : hoct_render_cpu(data, &sc, &ro, &im, &st, &err)) {
      cli_progress_end(&prog);
      cli_fail_err(&err);
      goto done;
    }
    cli_progress_end(&prog);
    t_render += st.seconds;
    if (hoct_image_write_png(im, name, &err)) { cli_fail_err(&err); goto done; }
    /* one image: from here it runs to its end (the depth image); an orbit stays
     * interruptible between frames and keeps the frames already written */
    if (!orbit) cli_finishing();
    if (depth_out && hoct_image_write_depth_png(im, depth_out, &err)) { cli_fail_err(&err); goto done; }
    hoct_image_free(im);
    im = NULL;
  }
  FILE *rep = stdout;
  char b1[32];
  if (json) {
    cli_json j;
    cli_json_init(&j, rep);
    cli_json_object_begin(&j, NULL);
    cli_json_string(&j, "input", in);
    cli_json_string(&j, "output", out);
    cli_json_int(&j, "width", sc.width);
    cli_json_int(&j, "height", sc.height);
    cli_json_int(&j, "frames", frames);
    cli_json_string(&j, "renderer", gl ? "gl" : "cpu");
    cli_json_string(&j, "mode", sc.mode == HOCT_RENDER_VOLUME ? "volume"
                                : sc.mode == HOCT_RENDER_SURFACE ? "surface" : "hybrid");
    cli_json_int(&j, "bricks", cut->count);
    cli_json_int(&j, "texture_bytes", cut->bytes);
    cli_json_number(&j, "max_error", cut->max_error);
    cli_json_int(&j, "polygons", st.polygons);
    cli_json_int(&j, "pieces", st.pieces);
    cli_json_int(&j, "slices", st.slices);
    cli_json_object_begin(&j, "seconds");
    cli_json_number(&j, "load", t_load);
    cli_json_number(&j, "cut", t_cut);
    cli_json_number(&j, "surface", t_surf);
    cli_json_number(&j, "prepare", t_prep);
    cli_json_number(&j, "frame", t_render / frames);
    cli_json_object_end(&j);
    cli_json_object_end(&j);
    cli_json_finish(&j);
  } else {
    fprintf(rep, "render    %s -> %s: %d x %d, %d frame%s, %s renderer\n", in, out, sc.width,
            sc.height, frames, frames > 1 ? "s" : "", gl ? "gl" : "cpu");
    if (gl) fprintf(rep, "gl        %s\n", hoct_render_gl_name(gl));
    fprintf(rep, "cut       %lld bricks, %s of texels, max error %g\n", (long long)cut->count,
            cli_size(cut->bytes, b1), cut->max_error);
    fprintf(rep, "surface   %lld polygons, %lld pieces in slabs\n", (long long)st.polygons,
            (long long)st.pieces);
    fprintf(rep, "time      load %.2f s, cut %.2f s, surface %.2f s, prepare %.2f s, frame %.3f s\n",
            t_load, t_cut, t_surf, t_prep, t_render / frames);
  }
  rc = CLI_OK;
done:
  hoct_image_free(im);
  hoct_render_gl_close(gl);
  hoct_render_data_free(data);
  hoct_hsurface_free(surf);
  hoct_bricks_free(bricks);
  hoct_cut_free(cut);
  hoct_tree_free(t);
  hoct_volume_free(vol);
  return rc;
}
