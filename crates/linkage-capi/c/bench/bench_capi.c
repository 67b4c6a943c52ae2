/* Latency of linkage_ik, linkage_fk (warm start) and linkage_jacobian from C: N calls of each on a
 * sweep of poses (paper-2 unless a design is given), every call timed alone with clock_gettime; prints
 * the median, p99 and maximum in ns, less the cost of an empty timed call (also printed), and the mean of
 * the N calls timed as one loop (what criterion measures: compare with `cargo bench -p linkage-capi`).
 *   bench_capi [N] [design.toml] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "linkage.h"

static inline long long now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (long long)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  long long x = *(const long long *)a, y = *(const long long *)b;
  return (x > y) - (x < y);
}

static void report(const char *name, long long *t, size_t n, long long overhead, double mean) {
  qsort(t, n, sizeof *t, cmp);
  printf("%-10s median %6lld ns  p99 %6lld ns  max %8lld ns  mean (one loop) %6.1f ns\n", name, t[n / 2] - overhead,
         t[n * 99 / 100] - overhead, t[n - 1] - overhead, mean);
}

int main(int argc, char **argv) {
  size_t n = argc > 1 ? (size_t)atol(argv[1]) : 1000000, i;
  char path[1024];
  const size_t poses = 1000;
  double q[1000][2], servo[1000][2];
  long long *t = malloc(n * sizeof *t), overhead;
  volatile double sink = 0;
  linkage_t *l;
  if (argc > 2) {
    snprintf(path, sizeof path, "%s", argv[2]);
  } else {
    snprintf(path, sizeof path, "%s/paper-2.toml", LINKAGE_DESIGNS);
  }
  l = linkage_from_file(path);
  if (!l || !t) {
    fprintf(stderr, "%s\n", l ? "out of memory" : linkage_last_error());
    return 1;
  }
  /* A smooth sweep inside the workspace, as a control loop sees it: +-7 deg, 1000 poses. */
  for (i = 0; i < poses; i++) {
    double s = 2.0 * M_PI * (double)i / (double)poses;
    q[i][0] = 0.12 * sin(s);
    q[i][1] = 0.12 * cos(3.0 * s);
    if (linkage_ik(l, q[i], servo[i]) != LINKAGE_OK) {
      fprintf(stderr, "pose %zu: %s\n", i, linkage_last_error());
      return 1;
    }
  }
  for (i = 0; i < n; i++) {
    long long a = now_ns();
    t[i] = now_ns() - a;
  }
  qsort(t, n, sizeof *t, cmp);
  overhead = t[n / 2];
  printf("%zu calls each, %s; timer overhead %lld ns (subtracted)\n", n, path, overhead);
  for (i = 0; i < n; i++) {
    double out[2];
    long long a = now_ns();
    linkage_ik(l, q[i % poses], out);
    t[i] = now_ns() - a;
    sink += out[0];
  }
  {
    long long a = now_ns();
    for (i = 0; i < n; i++) {
      double out[2];
      linkage_ik(l, q[i % poses], out);
      sink += out[0];
    }
    report("ik", t, n, overhead, (double)(now_ns() - a) / (double)n);
  }
  for (i = 0; i < n; i++) {
    double out[2];
    const double *start = q[(i + poses - 1) % poses]; /* the previous pose of the sweep */
    long long a = now_ns();
    linkage_fk(l, servo[i % poses], start, out);
    t[i] = now_ns() - a;
    sink += out[0];
  }
  {
    long long a = now_ns();
    for (i = 0; i < n; i++) {
      double out[2];
      linkage_fk(l, servo[i % poses], q[(i + poses - 1) % poses], out);
      sink += out[0];
    }
    report("fk (warm)", t, n, overhead, (double)(now_ns() - a) / (double)n);
  }
  for (i = 0; i < n; i++) {
    double j[4];
    long long a = now_ns();
    linkage_jacobian(l, q[i % poses], j);
    t[i] = now_ns() - a;
    sink += j[0];
  }
  {
    long long a = now_ns();
    for (i = 0; i < n; i++) {
      double j[4];
      linkage_jacobian(l, q[i % poses], j);
      sink += j[0];
    }
    report("jacobian", t, n, overhead, (double)(now_ns() - a) / (double)n);
  }
  linkage_free(l);
  free(t);
  return sink == 12345.0;
}
