/* replay.c: the fuzz targets without libFuzzer. Calls LLVMFuzzerTestOneInput once on every
 * file named and on every file of every folder named (sorted by name; names starting with
 * '.' and README* are skipped), so that ctest replays the checked-in corpus and the past
 * crashers on every build. A crash or an abort() in a target ends the run with its signal,
 * which fails the test.
 *   replay [--known LIST] PATH...
 * LIST: a text file of known failures, one "TARGET/FILE" per line ('#' starts a comment),
 * relative to fuzz/crashers/: those are skipped (and counted) so that the test stays green
 * while the bug is open. The target's name is the basename of argv[0] without "replay_". */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fuzz_util.h"

static char known[256][256];
static int nknown;
static const char *target = "";
static int ran, skipped;

static void load_known(const char *list) {
  FILE *f = fopen(list, "r");
  if (!f) {
    fprintf(stderr, "replay: cannot read %s\n", list);
    exit(2);
  }
  char line[sizeof known[0]];
  while (fgets(line, sizeof line, f) && nknown < 256) {
    char *h = strchr(line, '#');
    if (h) *h = 0;
    char *s = line, *e = line + strlen(line);
    while (*s == ' ' || *s == '\t') s++;
    while (e > s && (e[-1] == '\n' || e[-1] == '\r' || e[-1] == ' ' || e[-1] == '\t')) *--e = 0;
    if (*s) snprintf(known[nknown++], sizeof known[0], "%s", s);
  }
  fclose(f);
}

static int is_known(const char *path) {
  const char *base = strrchr(path, '/');
  base = base ? base + 1 : path;
  char key[300];
  snprintf(key, sizeof key, "%s/%s", target, base);
  for (int i = 0; i < nknown; i++)
    if (strcmp(known[i], key) == 0) return 1;
  return 0;
}

static void run_file(const char *path) {
  if (is_known(path)) {
    printf("known failure, skipped: %s\n", path);
    skipped++;
    return;
  }
  FILE *f = fopen(path, "rb");
  if (!f) {
    fprintf(stderr, "replay: cannot open %s\n", path);
    exit(2);
  }
  size_t cap = 4096, n = 0;
  unsigned char *buf = malloc(cap);
  size_t r;
  while (buf && (r = fread(buf + n, 1, cap - n, f)) > 0) {
    n += r;
    if (n == cap) {
      unsigned char *b = realloc(buf, cap *= 2);
      if (!b) free(buf);
      buf = b;
    }
  }
  fclose(f);
  if (!buf) {
    fprintf(stderr, "replay: out of memory on %s\n", path);
    exit(2);
  }
  /* an exact-size copy, so that the sanitizers see a read past the input */
  unsigned char *exact = malloc(n ? n : 1);
  if (!exact) exit(2);
  memcpy(exact, buf, n);
  free(buf);
  fprintf(stderr, "replay: %s\n", path); /* the last one named is the culprit of a crash */
  LLVMFuzzerTestOneInput(exact, n);
  free(exact);
  ran++;
}

static int by_name(const void *a, const void *b) {
  return strcmp(*(char *const *)a, *(char *const *)b);
}

static void run_dir(const char *dir) {
  DIR *d = opendir(dir);
  if (!d) {
    fprintf(stderr, "replay: cannot open folder %s\n", dir);
    exit(2);
  }
  char **names = NULL;
  size_t n = 0, cap = 0;
  struct dirent *e;
  while ((e = readdir(d))) {
    if (e->d_name[0] == '.' || strncmp(e->d_name, "README", 6) == 0) continue;
    if (n == cap) {
      char **nn = realloc(names, (cap = cap ? 2 * cap : 64) * sizeof *names);
      if (!nn) exit(2);
      names = nn;
    }
    size_t len = strlen(dir) + strlen(e->d_name) + 2;
    names[n] = malloc(len);
    if (!names[n]) exit(2);
    snprintf(names[n++], len, "%s/%s", dir, e->d_name);
  }
  closedir(d);
  qsort(names, n, sizeof *names, by_name);
  for (size_t i = 0; i < n; i++) {
    struct stat st;
    if (stat(names[i], &st) == 0 && S_ISREG(st.st_mode)) run_file(names[i]);
    free(names[i]);
  }
  free(names);
}

int main(int argc, char **argv) {
  const char *self = strrchr(argv[0], '/');
  self = self ? self + 1 : argv[0];
  target = strncmp(self, "replay_", 7) == 0 ? self + 7 : self;
  int i = 1;
  if (i + 1 < argc && strcmp(argv[i], "--known") == 0) {
    load_known(argv[i + 1]);
    i += 2;
  }
  if (i == argc) {
    fprintf(stderr, "usage: %s [--known LIST] FILE|FOLDER...\n", argv[0]);
    return 2;
  }
  for (; i < argc; i++) {
    struct stat st;
    if (stat(argv[i], &st) != 0) {
      /* a target without crashers has no folder: nothing to replay there */
      continue;
    }
    if (S_ISDIR(st.st_mode)) run_dir(argv[i]);
    else run_file(argv[i]);
  }
  printf("%s: %d inputs replayed, %d known failures skipped\n", target, ran, skipped);
  if (ran + skipped == 0) {
    fprintf(stderr, "replay: no inputs found (is the corpus folder missing?)\n");
    return 1;
  }
  return 0;
}
