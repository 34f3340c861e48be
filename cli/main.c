/* hoct: the command-line tool. Subcommand table and dispatch; each subcommand lives in its
 * own cli/cmd_*.c and uses only the library's public headers. */
#include <string.h>
#include "cli.h"

static const struct {
  const char *name;
  cli_cmd_fn fn;
  const char *summary;
} commands[] = {
    {"info", cmd_info, "describe a volume file or a .hoct file"},
    {"build", cmd_build, "encode a volume into a .hoct file with a maximum error u"},
    {"decode", cmd_decode, "reconstruct the volume from a .hoct file, as NRRD or NIfTI-1"},
    {"compare", cmd_compare, "largest and RMS difference between two volumes"},
    {"phantom", cmd_phantom, "write a generated test volume (Shepp-Logan, sphere, ...), NRRD or NIfTI"},
    {"surface", cmd_surface, "the isosurface as a closed mesh (PLY, OBJ, STL, VTK), with statistics"},
    {"cut", cmd_cut, "choose the octree nodes and texture bricks for a focus and a budget"},
    {"render", cmd_render, "an image of the bricks and the surface in depth order (PNG)"},
    {"demo", cmd_demo, "build a CT phantom and a real MRI at several u, print a table"},
};
#define NCOMMANDS (sizeof commands / sizeof commands[0])

static void usage(FILE *fp) {
  fputs("Usage: hoct COMMAND [OPTIONS] [ARGS]\n"
        "       hoct COMMAND --help\n"
        "       hoct --help | --version\n"
        "\n"
        "The Hybrid Octree (Boada 2004): a compressed, multiresolution encoding of CT and MRI\n"
        "volumes with a guaranteed largest error u on every sample (u = 0 is lossless).\n"
        "\n"
        "Commands:\n",
        fp);
  for (size_t i = 0; i < NCOMMANDS; i++)
    fprintf(fp, "  %-9s %s\n", commands[i].name, commands[i].summary);
  fputs("\n"
        "Inputs: NRRD (.nrrd, .nhdr), NIfTI-1 (.nii, .nii.gz), MetaImage (.mha, .mhd),\n"
        "VTK legacy (.vtk), a DICOM series (a folder, or one .dcm file of it),\n"
        "or raw with --raw-dims and --raw-type.\n"
        "Exit status: 0 ok, 1 failure, 2 usage error.\n"
        "\n"
        "Examples:\n"
        "  hoct info scan.nhdr\n"
        "  hoct build scan.nhdr -u 4 -o scan.hoct\n"
        "  hoct info scan.hoct --json\n"
        "  hoct decode scan.hoct -o decoded.nrrd --gzip\n"
        "  hoct compare scan.nhdr decoded.nrrd\n"
        "  hoct phantom shepp-logan -o head.nrrd --dims 128,128,128\n"
        "  hoct demo -o hoct-demo\n",
        fp);
}

int main(int argc, char **argv) {
  if (argc < 2) {
    usage(stderr);
    return CLI_USAGE;
  }
  const char *c = argv[1];
  if (strcmp(c, "--help") == 0 || strcmp(c, "-h") == 0 || strcmp(c, "help") == 0) {
    if (strcmp(c, "help") == 0 && argc > 2) {
      /* "hoct help build" is "hoct build --help" */
      for (size_t i = 0; i < NCOMMANDS; i++)
        if (strcmp(argv[2], commands[i].name) == 0) {
          char *sub[3] = {argv[2], "--help", NULL};
          return commands[i].fn(2, sub);
        }
      fprintf(stderr, "hoct: unknown command '%s'\nTry 'hoct --help' for the list.\n", argv[2]);
      return CLI_USAGE;
    }
    usage(stdout);
    return CLI_OK;
  }
  if (strcmp(c, "--version") == 0 || strcmp(c, "-V") == 0) {
    printf("hoct %s\n", hoct_version());
    return CLI_OK;
  }
  if (c[0] == '-') {
    fprintf(stderr, "hoct: unknown option '%s'\nTry 'hoct --help' for more information.\n", c);
    return CLI_USAGE;
  }
  for (size_t i = 0; i < NCOMMANDS; i++)
    if (strcmp(c, commands[i].name) == 0) {
      /* getopt_long prefixes its messages with argv[0]: make it "hoct build" */
      static char prog[64];
      snprintf(prog, sizeof prog, "hoct %s", commands[i].name);
      argv[1] = prog;
      cli_catch_interrupts();
      int rc = commands[i].fn(argc - 1, argv + 1);
      if (cli_deferred_signal())
        fprintf(stderr, "hoct: a signal came while the outputs were being finished; they are %s\n",
                rc == CLI_OK ? "complete" : "as reported above");
      return rc;
    }
  fprintf(stderr, "hoct: unknown command '%s'\nTry 'hoct --help' for the list of commands.\n", c);
  return CLI_USAGE;
}
