/* hoct-mpi: the bounded-memory build shared by the processes of an MPI job (Open MPI), the
 * same file as `hoct build` (docs/large-scans.md).
 *
 *   mpirun -np N hoct-mpi build IN -u U -o OUT.hoct [--q Q] [--level N] [--threads N]
 *                                   [--memory SIZE] [raw options]
 *
 * Each process reads the slabs of 64^3 chunks it owns (a contiguous run of them), finds their
 * part of the octree and codes their corners; the processes join the chunks' summaries (the
 * cut's bits, the predictor costs, the nodes above the chunks), the token counts and the
 * records' sizes by collective operations, each decodes the one plane of the next process's
 * slabs it predicts from, and rank 0 writes the file from every process's records file. The
 * library does the work (src/tree/bounded.c); this is the MPI side of its tree_comm. */
#include <getopt.h>
#include <limits.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "cli.h"
#include "tree/tree_internal.h"

typedef struct mctx {
  MPI_Comm comm;
  int rank, size;
  int agreed; /* the last failure was agreed by every process */
  double t0;
} mctx;

#define PIECE ((size_t)1 << 27) /* elements per collective call: counts are ints */

static hoct_status mpi_fail(hoct_error *err, int rc, const char *what) {
  char s[MPI_MAX_ERROR_STRING];
  int n = 0;
  MPI_Error_string(rc, s, &n);
  return hoct_fail(err, HOCT_ERR_IO, "MPI %s failed: %s", what, s);
}

static hoct_status m_sum(void *ctx, uint64_t *v, size_t n, hoct_error *err) {
  mctx *m = ctx;
  for (size_t at = 0; at < n; at += PIECE) {
    int k = (int)(n - at < PIECE ? n - at : PIECE);
    int rc = MPI_Allreduce(MPI_IN_PLACE, v + at, k, MPI_UINT64_T, MPI_SUM, m->comm);
    if (rc != MPI_SUCCESS) return mpi_fail(err, rc, "Allreduce");
  }
  return HOCT_OK;
}

static hoct_status m_bor(void *ctx, uint8_t *v, size_t n, hoct_error *err) {
  mctx *m = ctx;
  for (size_t at = 0; at < n; at += PIECE) {
    int k = (int)(n - at < PIECE ? n - at : PIECE);
    int rc = MPI_Allreduce(MPI_IN_PLACE, v + at, k, MPI_UNSIGNED_CHAR, MPI_BOR, m->comm);
    if (rc != MPI_SUCCESS) return mpi_fail(err, rc, "Allreduce");
  }
  return HOCT_OK;
}

static hoct_status m_gather(void *ctx, const void *mine, void *all, size_t n, hoct_error *err) {
  mctx *m = ctx;
  if (n > INT_MAX) return hoct_fail(err, HOCT_ERR_ARG, "MPI Allgather: %zu bytes per process", n);
  int rc = MPI_Allgather(mine, (int)n, MPI_BYTE, all, (int)n, MPI_BYTE, m->comm);
  return rc == MPI_SUCCESS ? HOCT_OK : mpi_fail(err, rc, "Allgather");
}

static hoct_status m_agree(void *ctx, hoct_status st, hoct_error *err) {
  mctx *m = ctx;
  int mine = st ? m->rank : m->size, first = m->size;
  if (MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, m->comm) != MPI_SUCCESS)
    return hoct_fail(err, HOCT_ERR_IO, "MPI Allreduce failed");
  if (first == m->size) return HOCT_OK;
  int code = (int)st;
  MPI_Bcast(&code, 1, MPI_INT, first, m->comm);
  MPI_Bcast(err->msg, (int)sizeof err->msg, MPI_CHAR, first, m->comm);
  err->msg[sizeof err->msg - 1] = 0;
  err->status = (hoct_status)code;
  if (first != m->rank && m->size > 1) {
    hoct_error e = *err;
    snprintf(err->msg, sizeof err->msg, "rank %d: %.480s", first, e.msg);
  }
  m->agreed = 1;
  return (hoct_status)code;
}

/* Progress: every process says where it is, on its standard error (mpirun gathers them). */
static int progress(void *ctx, const char *step, double done) {
  mctx *m = ctx;
  (void)done;
  fprintf(stderr, "hoct-mpi: rank %d of %d: %s (%.1f s)\n", m->rank, m->size, step,
          MPI_Wtime() - m->t0);
  return 0;
}

static void help(FILE *fp) {
  fputs("Usage: mpirun -np N hoct-mpi build IN -u U -o OUT.hoct [--q Q] [--level N]\n"
        "                     [--threads N] [--memory SIZE] [raw options]\n"
        "\n"
        "Builds IN as hoct build --memory does, shared by the N processes of an MPI job: each\n"
        "reads and codes its own slabs of 64^3 chunks, and rank 0 writes OUT (atomically) from\n"
        "every process's records. The file is the same bytes as hoct build's, for any N.\n"
        "Scratch files go beside OUT, which must be a folder every process can reach.\n"
        "\n"
        "Options: as hoct build (-u, -o, --q, --level, --threads per process, default 1;\n"
        "--memory, the bound per process, default none).\n"
        "\n" CLI_RAW_HELP,
        fp);
}

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  mctx m = {MPI_COMM_WORLD, 0, 1, 0, MPI_Wtime()};
  MPI_Comm_rank(m.comm, &m.rank);
  MPI_Comm_size(m.comm, &m.size);
  enum { OPT_Q = CLI_OPT_FIRST_FREE, OPT_LEVEL, OPT_THREADS, OPT_MEMORY };
  static const struct option longopts[] = {
      {"max-error", required_argument, NULL, 'u'}, {"output", required_argument, NULL, 'o'},
      {"q", required_argument, NULL, OPT_Q},       {"level", required_argument, NULL, OPT_LEVEL},
      {"threads", required_argument, NULL, OPT_THREADS},
      {"memory", required_argument, NULL, OPT_MEMORY},
      {"help", no_argument, NULL, 'h'},            CLI_RAW_LONGOPTS,
      {NULL, 0, NULL, 0}};
  cli_read rd;
  memset(&rd, 0, sizeof rd);
  double u = 0, q = -1;
  int64_t level = 0, threads = 1, memory = 0;
  int have_u = 0, c, rc = CLI_OK;
  const char *out = NULL;
  if (argc < 2 || strcmp(argv[1], "build") != 0) {
    if (argc >= 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"))) {
      if (m.rank == 0) help(stdout);
    } else if (m.rank == 0) {
      fprintf(stderr, "hoct-mpi: the one command is 'build'\n");
      help(stderr);
      rc = CLI_USAGE;
    }
    MPI_Finalize();
    return rc;
  }
  optind = 2;
  opterr = m.rank == 0;
  while ((c = getopt_long(argc, argv, "u:o:h", longopts, NULL)) != -1) {
    int r = cli_read_option(&rd, c, optarg, "build");
    if (r < 0) rc = CLI_USAGE;
    if (r) continue;
    switch (c) {
    case 'u': have_u = cli_parse_double(optarg, &u) && u >= 0; if (!have_u) rc = CLI_USAGE; break;
    case 'o': out = optarg; break;
    case OPT_Q: if (!cli_parse_double(optarg, &q) || q < 0) rc = CLI_USAGE; break;
    case OPT_LEVEL: if (!cli_parse_int64(optarg, &level) || level < 1 || level > 19) rc = CLI_USAGE; break;
    case OPT_THREADS: if (!cli_parse_int64(optarg, &threads) || threads < 1 || threads > 64) rc = CLI_USAGE; break;
    case OPT_MEMORY: if (!cli_parse_size(optarg, &memory) || memory < 1) rc = CLI_USAGE; break;
    case 'h': if (m.rank == 0) help(stdout); MPI_Finalize(); return CLI_OK;
    default: rc = CLI_USAGE;
    }
  }
  if (!rc && (optind + 1 != argc || !have_u || !out || !*out || q > u)) rc = CLI_USAGE;
  if (!rc && cli_read_check(&rd, "build")) rc = CLI_USAGE;
  if (rc) {
    if (m.rank == 0)
      fprintf(stderr, "hoct-mpi build: want IN -u U -o OUT.hoct (0 <= --q <= U, --level 1..19, "
                      "--threads 1..64, --memory a size)\nTry 'hoct-mpi --help'.\n");
    MPI_Finalize();
    return rc;
  }
  const char *in = argv[optind];
  hoct_read_opts ro;
  hoct_raw_desc raw;
  cli_read_opts(&rd, &ro, &raw);
  hoct_build_opts opts;
  hoct_build_opts_init(&opts);
  opts.u = u;
  opts.q = q;
  opts.level = (int)level;
  opts.threads = (int)threads;
  opts.memory = memory;
  opts.progress = progress;
  opts.progress_ctx = &m;
  tree_comm cm = {&m, m.rank, m.size, m_sum, m_bor, m_gather, m_agree};
  hoct_error err = {0};
  hoct_tree_info info;
  hoct_status st = tree_build_file_comm(in, &ro, &opts, out, &cm, &info, &err);
  if (st && !m.agreed) {
    /* this process alone failed, where the others wait for it: stop the job */
    fprintf(stderr, "hoct-mpi: rank %d: %s\n", m.rank, err.msg);
    MPI_Abort(m.comm, CLI_FAIL);
    return CLI_FAIL;
  }
  if (st) {
    if (m.rank == 0) fprintf(stderr, "hoct-mpi: %s\n", err.msg);
    MPI_Finalize();
    return CLI_FAIL;
  }
  if (m.rank == 0) {
    int64_t n = info.dims[0] * info.dims[1] * info.dims[2];
    char b1[32];
    printf("output    %s: %s, %.2f:1, built by %d processes in %.2f s\n", out,
           cli_size(info.compressed_bytes, b1),
           (double)n * (double)hoct_type_size(info.type) / (double)info.compressed_bytes, m.size,
           MPI_Wtime() - m.t0);
  }
  MPI_Finalize();
  return CLI_OK;
}
