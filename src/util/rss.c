/* Peak and current resident memory of this process (declared in util/util.h). */
#include <stdio.h>
#include <string.h>
#include <sys/resource.h>
#include "util/util.h"

/* The kB value of the line "key:  N kB" of /proc/self/status, or -1. */
static int64_t status_kb(const char *key) {
  FILE *fp = fopen("/proc/self/status", "r");
  if (!fp) return -1;
  char line[256];
  size_t n = strlen(key);
  long long kb = -1;
  while (fgets(line, sizeof line, fp))
    if (strncmp(line, key, n) == 0 && line[n] == ':') {
      if (sscanf(line + n + 1, "%lld", &kb) != 1) kb = -1;
      break;
    }
  fclose(fp);
  return kb < 0 ? -1 : (int64_t)kb * 1024;
}

int64_t util_peak_rss(void) {
  int64_t b = status_kb("VmHWM");
  if (b >= 0) return b;
  struct rusage ru;
  if (getrusage(RUSAGE_SELF, &ru) != 0) return -1;
  return (int64_t)ru.ru_maxrss * 1024; /* kB on Linux and the BSDs */
}

int64_t util_rss(void) { return status_kb("VmRSS"); }

int util_peak_rss_reset(void) {
  FILE *fp = fopen("/proc/self/clear_refs", "w");
  if (!fp) return -1;
  int ok = fputs("5", fp) >= 0;
  ok = fclose(fp) == 0 && ok;
  return ok ? 0 : -1;
}
