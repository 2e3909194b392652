/* underact C runtime: what every kind's simulation driver shares (ua_runtime.h): the status words and their exit
 * codes, JSON output, strict number parsing, the atomic CSV file. */
#if defined(__unix__) || defined(__APPLE__)
#define _POSIX_C_SOURCE 200809L /* getpid (the temporary CSV's name) and SIGXFSZ */
#include <unistd.h>
#define UA_POSIX 1
#else
#define UA_POSIX 0
#endif
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ua_runtime.h"

/* The status words of every driver and their exit codes (ua_runtime.h). */
static const struct {
  const char *word;
  int exit_code;
} statuses[] = {
  {"ok", 0}, {"unmonitored", 0}, {"contact_lost", 3}, {"diverged", 3}, {"step_failed", 3},
  {"controller_error", 3}, {"no_control", 3}, {"bad_arguments", 2}, {"bad_parameters", 2}, {"too_long", 2},
  {"io_error", 1}};

int ua_status_exit(const char *status)
{
  size_t i;
  for (i = 0; i < sizeof statuses / sizeof statuses[0]; ++i) {
    if (strcmp(status, statuses[i].word) == 0) return statuses[i].exit_code;
  }
  return 3;
}

void ua_json_text(const char *text)
{
  putchar('"');
  for (; *text != '\0'; ++text) {
    if (*text != '"' && *text != '\\' && (unsigned char)*text >= 0x20) putchar(*text);
  }
  putchar('"');
}

void ua_json_number(const char *key, double v)
{
  if (v == v && v - v == 0.0) {
    printf(", \"%s\": %.17g", key, v);
  } else {
    printf(", \"%s\": null", key);
  }
}

void ua_json_item(int i, double v)
{
  if (v == v && v - v == 0.0) {
    printf("%s%.17g", i ? ", " : "", v);
  } else {
    printf("%snull", i ? ", " : "");
  }
}

double ua_strict_strtod(const char *text, char **end)
{
  if (*text == '\0' || *text == ' ' || (*text >= '\t' && *text <= '\r')) {
    *end = (char *)(size_t)text; /* no number here */
    return 0.0;
  }
  return strtod(text, end);
}

int ua_parse_long(const char *text, long lo, long hi, long *out)
{
  char *end;
  long v;
  if (*text == ' ' || (*text >= '\t' && *text <= '\r')) return -1;
  v = strtol(text, &end, 10);
  if (end == text || *end != '\0' || v < lo || v > hi) return -1;
  *out = v;
  return 0;
}

/* The CSV file, written atomically: to a temporary file beside the target (its name + ".tmp-" + the process id),
 * renamed onto the target by ua_csv_commit once complete, removed by ua_csv_abort (and by ua_csv_commit when a write
 * failed). SIGXFSZ is ignored, so that a file size limit makes a write fail (and the run report io_error) instead of
 * killing the process with the file cut. The target is never left half-written. */
int ua_csv_open(ua_csv_t *c, const char *target)
{
  unsigned long id;
  c->f = NULL;
  c->target = target;
  if (strlen(target) + 32 > sizeof c->tmp) return -1;
#if UA_POSIX
  id = (unsigned long)getpid();
#else
  id = (unsigned long)time(NULL) ^ ((unsigned long)clock() << 16);
#endif
#ifdef SIGXFSZ
  (void)signal(SIGXFSZ, SIG_IGN);
#endif
  snprintf(c->tmp, sizeof c->tmp, "%s.tmp-%lu", target, id);
  c->f = fopen(c->tmp, "w");
  return c->f != NULL ? 0 : -1;
}

#if !UA_POSIX
/* Copy the complete temporary file onto the target: 0, or -1. For a C library without a working rename (newlib's
 * semihosting on the emulated MCU): the temporary file is complete and checked before the target is opened. */
static int csv_copy(const char *from, const char *to)
{
  char buf[512];
  size_t n;
  int bad = 0;
  FILE *in = fopen(from, "r");
  FILE *out;
  if (in == NULL) return -1;
  out = fopen(to, "w");
  if (out == NULL) {
    (void)fclose(in);
    return -1;
  }
  while ((n = fread(buf, 1, sizeof buf, in)) > 0) {
    if (fwrite(buf, 1, n, out) != n) {
      bad = 1;
      break;
    }
  }
  bad = ferror(in) != 0 || bad;
  bad = (fclose(in) != 0) || bad;
  bad = (fflush(out) != 0) || ferror(out) != 0 || bad;
  bad = (fclose(out) != 0) || bad;
  return bad ? -1 : 0;
}
#endif

/* Close, check and rename onto the target: 0, or -1 (the temporary file removed). On POSIX the rename is atomic
 * and the target is untouched on failure; elsewhere, where rename may not replace a file or may not exist, the
 * target is replaced (removed, then renamed) or, failing that, the complete temporary file is copied onto it. */
int ua_csv_commit(ua_csv_t *c)
{
  int bad;
  if (c->f == NULL) return 0;
  bad = fflush(c->f) != 0 || ferror(c->f) != 0;
  bad = (fclose(c->f) != 0) || bad;
  c->f = NULL;
  if (!bad && rename(c->tmp, c->target) == 0) return 0;
#if !UA_POSIX
  if (!bad) {
    (void)remove(c->target);
    if (rename(c->tmp, c->target) == 0) return 0;
    if (csv_copy(c->tmp, c->target) == 0) {
      (void)remove(c->tmp);
      return 0;
    }
  }
#endif
  (void)remove(c->tmp);
  return -1;
}

void ua_csv_abort(ua_csv_t *c)
{
  if (c->f == NULL) return;
  (void)fclose(c->f);
  c->f = NULL;
  (void)remove(c->tmp);
}
