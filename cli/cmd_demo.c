/* hoct demo: a generated CT phantom and a real MRI, each built at u in {0, 1, 4, 16}; a
 * table of sizes and measured errors; the .hoct files written into one folder through a
 * temporary sibling folder renamed into place at the end. */
#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "cli.h"
#include "hoct/render.h"

#define DEFAULT_MRI "/usr/share/mricron/templates/ch2.nii.gz"

static void help(FILE *fp) {
  fputs("Usage: hoct demo [-o DIR] [--size N] [--mri FILE] [--json]\n"
        "\n"
        "Runs the volume encoding on two embedded examples: a generated CT phantom (the 3D\n"
        "Shepp-Logan head, N^3 int16 in Hounsfield-like units, N = 128 by default) and the\n"
        "real MRI " DEFAULT_MRI "\n"
        "(the Colin 27 T1 head from Debian's mricron-data; skipped with a message when absent).\n"
        "Each is built at u = 0, 1, 4 and 16; the table gives u, file size, ratio against the\n"
        "raw volume, bits per sample and the largest error measured after decoding the saved\n"
        "file. On each u = 4 file: the merged isosurface (PLY), a cut for 2 MiB of texture\n"
        "around the centre third (JSON) and a multiresolution surface, full resolution in that\n"
        "centre third and coarser outside (PLY), and an image of that cut with the surface\n"
        "inside it (hybrid rendering, PNG), one line each.\n"
        "The .hoct files go into DIR (default hoct-demo), through a temporary sibling\n"
        "folder renamed into place at the end: an existing DIR is replaced only on success.\n"
        "\n"
        "Options:\n"
        "  -o, --output DIR           the folder to write (default hoct-demo)\n"
        "      --size N               phantom size per axis, 2 .. 1024 (default 128)\n"
        "      --mri FILE             the MRI to use instead of the default (\"none\" skips it;\n"
        "                             a FILE given here that cannot be read is an error)\n"
        "      --json                 machine-readable table on stdout\n"
        "  -h, --help                 this help\n"
        "\n"
        "Examples:\n"
        "  hoct demo\n"
        "  hoct demo -o /tmp/demo --json\n"
        "  hoct demo --size 64 --mri none\n",
        fp);
}

/* parent folder of path ("." when none) and its last component */
static void split_path(const char *path, char *parent, size_t psz, char *base, size_t bsz) {
  char tmp[PATH_MAX];
  snprintf(tmp, sizeof tmp, "%s", path);
  size_t n = strlen(tmp);
  while (n > 1 && tmp[n - 1] == '/') tmp[--n] = '\0';
  char *slash = strrchr(tmp, '/');
  if (!slash) {
    snprintf(parent, psz, ".");
    snprintf(base, bsz, "%s", tmp);
  } else if (slash == tmp) {
    snprintf(parent, psz, "/");
    snprintf(base, bsz, "%s", slash + 1);
  } else {
    *slash = '\0';
    snprintf(parent, psz, "%s", tmp);
    snprintf(base, bsz, "%s", slash + 1);
  }
}

typedef struct demo_row {
  const char *dataset;
  double u;
  int64_t bytes, raw;
  double ratio, bps, maxerr, rmse, seconds;
} demo_row;

/* An image of the cut's bricks with the surface inside them (hybrid, the CPU renderer). */
static hoct_status render_image(const hoct_tree *t, const hoct_cut *cut, const hoct_hsurface *s,
                                const char *tf_name, double iso, int threads, const char *path,
                                hoct_render_stats *stats, hoct_error *err) {
  hoct_bricks *bricks = NULL;
  hoct_render_data *d = NULL;
  hoct_image *im = NULL;
  hoct_render_opts ro;
  hoct_render_opts_init(&ro);
  ro.threads = threads;
  hoct_scene sc;
  hoct_scene_init(&sc);
  sc.width = sc.height = 384;
  sc.camera.azimuth = 60, sc.camera.elevation = 15;
  sc.iso = iso;
  sc.material.opacity = 0.4; /* the surface translucent: the volume shows through */
  hoct_status st = hoct_tf_preset(tf_name, &sc.tf, err);
  if (!st) st = hoct_cut_build_bricks(t, cut, &bricks, err);
  if (!st) st = hoct_render_prepare(t, cut, bricks, s, &ro, &d, err);
  if (!st) st = hoct_render_cpu(d, &sc, &ro, &im, stats, err);
  if (!st) st = hoct_image_write_png(im, path, err);
  hoct_image_free(im);
  hoct_render_data_free(d);
  hoct_bricks_free(bricks);
  return st;
}

/* The surface and multiresolution stages on the u = 4 file of a dataset: a merged isosurface
 * as PLY, a cut of the volume into texture bricks for a 2 MiB budget around the centre, and
 * a multiresolution surface (full resolution in the same centre box, coarser outside). */
static int run_extras(const char *name, const char *dir, double iso, const char *tf, int json) {
  char path[PATH_MAX], mesh_path[PATH_MAX], cut_path[PATH_MAX], mr_path[PATH_MAX];
  char png_path[PATH_MAX];
  snprintf(path, sizeof path, "%s/%s-u4.hoct", dir, name);
  snprintf(mesh_path, sizeof mesh_path, "%s/%s-surface-%g.ply", dir, name, iso);
  snprintf(cut_path, sizeof cut_path, "%s/%s-cut-2MiB.json", dir, name);
  snprintf(mr_path, sizeof mr_path, "%s/%s-multires-%g.ply", dir, name, iso);
  snprintf(png_path, sizeof png_path, "%s/%s-render-2MiB.png", dir, name);
  hoct_error err = {0};
  hoct_tree *t = NULL;
  hoct_hsurface *s = NULL;
  hoct_mesh *m = NULL;
  hoct_cut *cut = NULL;
  hoct_hsurface *mr = NULL;
  hoct_mesh *mm = NULL;
  int reused = 0;
  double t0 = cli_now();
  hoct_status st = cli_load_tree(path, cli_default_threads(), &t, &err);
  int threads = cli_default_threads();
  hoct_surface_opts so;
  hoct_surface_opts_init(&so);
  so.threads = threads;
  if (!st) st = hoct_hsurface_get(t, path, iso, &so, &s, &reused, &err);
  hoct_mesh_opts mo;
  hoct_mesh_opts_init(&mo);
  if (t) mo.vol = hoct_tree_volume(t);
  mo.threads = threads;
  if (!st) st = hoct_mesh_build_hsurface(s, &mo, &m, &err);
  if (!st) st = hoct_mesh_write(m, mesh_path, NULL, &err);
  double t_surface = cli_now() - t0;
  hoct_cut_opts co;
  hoct_cut_opts_init(&co);
  co.budget = 2 << 20;
  co.brick = 64;
  hoct_tree_info ti;
  if (!st) {
    hoct_tree_get_info(t, &ti);
    co.info = &ti;
    co.focus.has_box = 1;
    for (int a = 0; a < 3; a++) { /* the middle third of the volume */
      co.focus.box[a] = (double)(ti.dims[a] - 1) / 3;
      co.focus.box[3 + a] = 2 * (double)(ti.dims[a] - 1) / 3;
    }
    st = hoct_cut_select(t, &co, &cut, &err);
  }
  if (!st) st = hoct_cut_write_json(cut, NULL, cut_path, &err);
  t0 = cli_now();
  if (!st) {
    hoct_msurface_opts mo2;
    hoct_msurface_opts_init(&mo2);
    mo2.focus = co.focus;
    mo2.threads = threads;
    st = hoct_hsurface_build_focus(t, iso, &mo2, &mr, NULL, &err);
  }
  if (!st) st = hoct_mesh_build_hsurface(mr, &mo, &mm, &err);
  if (!st) st = hoct_mesh_write(mm, mr_path, NULL, &err);
  double t_mr = cli_now() - t0;
  hoct_render_stats rs;
  memset(&rs, 0, sizeof rs);
  if (!st) st = render_image(t, cut, s, tf, iso, threads, png_path, &rs, &err);
  if (!st && !json) {
    hoct_surface_stats ss;
    hoct_hsurface_get_stats(s, &ss);
    char b[32];
    printf("%-22s surface at %g: %lld cells -> %lld terminal surface nodes after the lossless "
           "merge (%.1f %% fewer polygons), %zu polygons / %zu triangles in %s (%.2f s)\n",
           name, iso, (long long)ss.total_before, (long long)ss.total_after,
           100 * ss.rate_polygons, m->npolys, m->ntris, strrchr(mesh_path, '/') + 1, t_surface);
    printf("%-22s cut for 2 MiB around the centre: %lld bricks, %s, max error %g (weighted "
           "%g) in %s\n", name, (long long)cut->count, cli_size(cut->bytes, b), cut->max_error,
           cut->max_weighted, strrchr(cut_path, '/') + 1);
    hoct_surface_stats ms;
    hoct_hsurface_get_stats(mr, &ms);
    printf("%-22s multiresolution surface, full resolution in the centre: %lld + %lld crack "
           "patches against %lld polygons (%.1f %% fewer), %zu triangles, outside within %.2g "
           "cells, in %s (%.2f s)\n", name, (long long)ms.polygons_after,
           (long long)ms.explicit_polygons, (long long)ss.polygons_after,
           ss.polygons_after ? 100.0 * (1.0 - (double)(ms.polygons_after + ms.explicit_polygons) /
                                                  (double)ss.polygons_after) : 0.0,
           mm->ntris, ms.max_approx_error, strrchr(mr_path, '/') + 1, t_mr);
    printf("%-22s rendered, the 2 MiB cut and the surface in depth order (hybrid, %s): 384 x "
           "384 in %s (frame %.2f s)\n", name, tf, strrchr(png_path, '/') + 1, rs.seconds);
  }
  hoct_mesh_free(mm);
  hoct_hsurface_free(mr);
  hoct_cut_free(cut);
  hoct_mesh_free(m);
  hoct_hsurface_free(s);
  hoct_tree_free(t);
  return st ? cli_fail_err(&err) : CLI_OK;
}

/* Builds vol at every u, saves into dir/name-uU.hoct, loads, decodes and measures. */
static int run_dataset(const char *name, const hoct_volume *vol, const char *dir,
                       demo_row *rows, int *nrows, int json) {
  static const double us[4] = {0, 1, 4, 16};
  int64_t n = hoct_volume_count(vol);
  int64_t raw = n * (int64_t)hoct_type_size(vol->type);
  for (int i = 0; i < 4; i++) {
    hoct_error err = {0};
    hoct_build_opts opts;
    hoct_build_opts_init(&opts);
    opts.u = us[i];
    opts.threads = cli_default_threads();
    cli_progress_state prog;
    cli_progress_init(&prog);
    opts.progress = cli_progress;
    opts.progress_ctx = &prog;
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/%s-u%g.hoct", dir, name, us[i]);
    hoct_tree *t = NULL, *l = NULL;
    hoct_volume *dec = NULL;
    double t0 = cli_now();
    hoct_status st = hoct_tree_build(vol, &opts, &t, &err);
    cli_progress_end(&prog);
    if (!st) st = hoct_tree_save(t, path, &err);
    if (!st) st = cli_load_tree(path, cli_default_threads(), &l, &err);
    if (!st) st = hoct_tree_decode(l, &dec, &err);
    double secs = cli_now() - t0;
    if (st) {
      hoct_volume_free(dec);
      hoct_tree_free(t);
      hoct_tree_free(l);
      return cli_fail_err(&err);
    }
    double maxerr, rmse;
    int ok = cli_diff(vol, dec, &maxerr, &rmse, NULL);
    hoct_tree_info info;
    memset(&info, 0, sizeof info);
    hoct_tree_get_info(l, &info);
    hoct_volume_free(dec);
    hoct_tree_free(t);
    hoct_tree_free(l);
    if (!ok) return CLI_FAIL;
    demo_row *r = &rows[(*nrows)++];
    r->dataset = name;
    r->u = us[i];
    r->bytes = info.compressed_bytes;
    r->raw = raw;
    r->ratio = info.compressed_bytes > 0 ? (double)raw / (double)info.compressed_bytes : 0;
    r->bps = 8.0 * (double)info.compressed_bytes / (double)n;
    r->maxerr = maxerr;
    r->rmse = rmse;
    r->seconds = secs;
    if (!json) {
      char b[32];
      printf("%-22s %4g %11s %8.2f:1 %11.3f %10g %8.2f\n", name, r->u, cli_size(r->bytes, b),
             r->ratio, r->bps, r->maxerr, r->seconds);
      fflush(stdout);
    }
    if (maxerr > us[i])
      return cli_fail("%s: measured max error %g exceeds u = %g (an encoder bug)", path, maxerr,
                      us[i]);
  }
  return CLI_OK;
}

int cmd_demo(int argc, char **argv) {
  enum { OPT_JSON = CLI_OPT_FIRST_FREE, OPT_SIZE, OPT_MRI };
  static const struct option longopts[] = {{"output", required_argument, NULL, 'o'},
                                           {"size", required_argument, NULL, OPT_SIZE},
                                           {"mri", required_argument, NULL, OPT_MRI},
                                           {"json", no_argument, NULL, OPT_JSON},
                                           {"help", no_argument, NULL, 'h'},
                                           {NULL, 0, NULL, 0}};
  const char *out = "hoct-demo", *mri = DEFAULT_MRI;
  int json = 0, c, mri_given = 0;
  int64_t size = 128;
  while ((c = getopt_long(argc, argv, "ho:", longopts, NULL)) != -1) {
    switch (c) {
    case 'o': out = optarg; break;
    case OPT_SIZE:
      if (!cli_parse_int64(optarg, &size) || size < 2 || size > 1024)
        return cli_usage("demo", "--size '%s': want an integer from 2 to 1024", optarg);
      break;
    case OPT_MRI:
      mri = optarg;
      mri_given = 1;
      break;
    case OPT_JSON: json = 1; break;
    case 'h': help(stdout); return CLI_OK;
    default: return cli_usage_getopt("demo");
    }
  }
  if (optind < argc) return cli_usage("demo", "unexpected argument '%s'", argv[optind]);
  if (!*out) return cli_usage("demo", "-o: empty folder name");
  {
    char p_[PATH_MAX], b_[PATH_MAX];
    split_path(out, p_, sizeof p_, b_, sizeof b_);
    if (!*b_ || strcmp(b_, ".") == 0 || strcmp(b_, "..") == 0)
      return cli_usage("demo", "-o '%s': name a folder of its own (e.g. %s/hoct-demo)", out, out);
  }

  /* both inputs first: a bad one fails before anything is built or written */
  hoct_error err = {0};
  hoct_volume *ct = NULL, *mri_vol = NULL;
  const char *skipped = NULL;
  int64_t dims[3] = {size, size, size};
  if (hoct_phantom_shepp_logan(dims, HOCT_INT16, &ct, &err)) return cli_fail_err(&err);
  if (strcmp(mri, "none") == 0) {
    skipped = "skipped on request (--mri none)";
  } else if (!mri_given && access(mri, R_OK) != 0) {
    skipped = "absent";
    fprintf(stderr, "hoct: %s is absent; skipping the MRI (apt-get install mricron-data)\n",
            mri);
  } else {
    cli_read rd;
    memset(&rd, 0, sizeof rd);
    if (cli_read_volume(&rd, mri, &mri_vol)) {
      hoct_volume_free(ct);
      fprintf(stderr, "hoct: demo failed; %s left as it was\n", out);
      return CLI_FAIL;
    }
  }

  /* everything goes into a temporary sibling folder that replaces out only when complete */
  hoct_folder_write *fw;
  if (hoct_folder_begin(out, &fw, &err)) {
    hoct_volume_free(ct);
    hoct_volume_free(mri_vol);
    return cli_fail_err(&err);
  }
  const char *tmp = hoct_folder_path(fw);

  demo_row rows[8];
  int nrows = 0;
  if (!json)
    printf("%-22s %4s %11s %10s %11s %10s %8s\n", "dataset", "u", "size", "ratio",
           "bits/sample", "max error", "seconds");

  int rc = run_dataset("shepp-logan-ct", ct, tmp, rows, &nrows, json);
  if (!rc && mri_vol) rc = run_dataset("mri-colin27", mri_vol, tmp, rows, &nrows, json);
  if (!json) putchar('\n');
  /* skull of the phantom (brain 1020, bone 2000); the MRI's head at 100.5 */
  if (!rc) rc = run_extras("shepp-logan-ct", tmp, ct->type == HOCT_INT16 ? 500 : 1500,
                           "ct-skin", json);
  if (!rc && mri_vol) rc = run_extras("mri-colin27", tmp, 100.5, "mri", json);
  hoct_volume_free(ct);
  hoct_volume_free(mri_vol);
  if (!rc && hoct_folder_commit(fw, &err)) {
    fw = NULL;
    rc = cli_fail_err(&err);
  }
  if (!rc) cli_finishing();
  if (rc) {
    hoct_folder_abort(fw);
    fprintf(stderr, "hoct: demo failed; %s left as it was\n", out);
    return rc;
  }

  if (json) {
    cli_json j;
    cli_json_init(&j, stdout);
    cli_json_object_begin(&j, NULL);
    cli_json_string(&j, "output", out);
    cli_json_int(&j, "phantom_size", size);
    if (skipped) cli_json_string(&j, "mri_skipped", skipped);
    else cli_json_null(&j, "mri_skipped");
    cli_json_array_begin(&j, "rows");
    for (int i = 0; i < nrows; i++) {
      cli_json_object_begin(&j, NULL);
      cli_json_string(&j, "dataset", rows[i].dataset);
      cli_json_number(&j, "u", rows[i].u);
      cli_json_int(&j, "bytes", rows[i].bytes);
      cli_json_int(&j, "raw_bytes", rows[i].raw);
      cli_json_number(&j, "ratio", rows[i].ratio);
      cli_json_number(&j, "bits_per_sample", rows[i].bps);
      cli_json_number(&j, "max_error", rows[i].maxerr);
      cli_json_number(&j, "rmse", rows[i].rmse);
      cli_json_number(&j, "seconds", rows[i].seconds);
      cli_json_object_end(&j);
    }
    cli_json_array_end(&j);
    cli_json_object_end(&j);
    cli_json_finish(&j);
  } else {
    printf("wrote %d .hoct files (with their surface encodings), meshes and cuts into %s/\n",
           nrows, out);
  }
  return CLI_OK;
}
