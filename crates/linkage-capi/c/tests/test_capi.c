/* The C API from C: the reference values of tests/reference.txt (also checked by the Rust tests), J
 * against finite differences of the IK, FK back from a warm start, the statuses of bad input, and no
 * allocation in the per-pose calls (count_malloc.c). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "linkage.h"

extern volatile long linkage_test_allocations;
extern volatile int linkage_test_counting;

static int failures = 0;
#define CHECK(cond, ...)                                   \
  do {                                                     \
    if (!(cond)) {                                         \
      fprintf(stderr, "%s:%d: %s: ", __FILE__, __LINE__, #cond); \
      fprintf(stderr, __VA_ARGS__);                        \
      fprintf(stderr, "\n");                               \
      failures++;                                          \
    }                                                      \
  } while (0)

static linkage_t *open_design(const char *name) {
  char path[1024];
  linkage_t *l;
  snprintf(path, sizeof path, "%s/%s", LINKAGE_DESIGNS, name);
  l = linkage_from_file(path);
  if (!l) {
    fprintf(stderr, "cannot open %s: %s\n", path, linkage_last_error());
    exit(1);
  }
  return l;
}

static void check_reference(void) {
  FILE *f = fopen(LINKAGE_REFERENCE, "r");
  char line[1024], design[256];
  int rows = 0;
  if (!f) {
    fprintf(stderr, "cannot open %s\n", LINKAGE_REFERENCE);
    exit(1);
  }
  while (fgets(line, sizeof line, f)) {
    double q[2], servo_ref[2], j_ref[4], servo[2], j[4], start[2], back[2], modes[2 * LINKAGE_MAX_MODES];
    double h = 1e-6, fd[4], p[2], m[2], sp[2], sm[2], det, v_s[2] = {0.7, -1.3}, t_j[2] = {2.5, -4.0};
    double v_j[2], v_back[2], t_s[2], t_back[2];
    size_t count = 0, i;
    int k, found = 0;
    linkage_t *l;
    if (line[0] == '#' || line[0] == '\n') continue;
    if (sscanf(line, "%255s %lf %lf %lf %lf %lf %lf %lf %lf", design, &q[0], &q[1], &servo_ref[0], &servo_ref[1],
               &j_ref[0], &j_ref[1], &j_ref[2], &j_ref[3]) != 9) {
      fprintf(stderr, "bad line in reference.txt: %s", line);
      exit(1);
    }
    rows++;
    l = open_design(design);
    CHECK(linkage_ik(l, q, servo) == LINKAGE_OK, "%s", linkage_last_error());
    for (k = 0; k < 2; k++) CHECK(fabs(servo[k] - servo_ref[k]) < 1e-13, "%s servo %d: %.17g vs %.17g", design, k, servo[k], servo_ref[k]);
    CHECK(linkage_jacobian(l, q, j) == LINKAGE_OK, "%s", linkage_last_error());
    for (k = 0; k < 4; k++) CHECK(fabs(j[k] - j_ref[k]) < 1e-13, "%s J %d: %.17g vs %.17g", design, k, j[k], j_ref[k]);
    /* J = (d servo / d q)^-1 by central differences of the IK. */
    for (k = 0; k < 2; k++) {
      p[0] = m[0] = q[0];
      p[1] = m[1] = q[1];
      p[k] += h;
      m[k] -= h;
      linkage_ik(l, p, sp);
      linkage_ik(l, m, sm);
      fd[k] = (sp[0] - sm[0]) / (2 * h);     /* d servo1 / d q_k */
      fd[2 + k] = (sp[1] - sm[1]) / (2 * h); /* d servo2 / d q_k */
    }
    det = fd[0] * fd[3] - fd[1] * fd[2];
    CHECK(fabs(j[0] - fd[3] / det) < 1e-6 && fabs(j[1] + fd[1] / det) < 1e-6 && fabs(j[2] + fd[2] / det) < 1e-6 &&
              fabs(j[3] - fd[0] / det) < 1e-6,
          "%s: J against finite differences", design);
    /* FK from a warm start near the pose gives the pose back. */
    start[0] = q[0] + 0.02;
    start[1] = q[1] - 0.02;
    CHECK(linkage_fk(l, servo, start, back) == LINKAGE_OK, "%s", linkage_last_error());
    CHECK(fabs(back[0] - q[0]) < 1e-12 && fabs(back[1] - q[1]) < 1e-12, "%s: fk %.17g %.17g", design, back[0], back[1]);
    CHECK(linkage_fk_exact(l, servo, modes, LINKAGE_MAX_MODES, &count) == LINKAGE_OK, "%s", linkage_last_error());
    for (i = 0; i < count; i++) found |= fabs(modes[2 * i] - q[0]) < 1e-9 && fabs(modes[2 * i + 1] - q[1]) < 1e-9;
    CHECK(count >= 1 && count <= LINKAGE_MAX_MODES && found, "%s: pose among the %zu exact modes", design, count);
    /* Velocities and torques: the maps invert each other and keep power. */
    CHECK(linkage_servo_to_joint_velocity(l, q, v_s, v_j) == LINKAGE_OK, "%s", linkage_last_error());
    CHECK(fabs(v_j[0] - (j[0] * v_s[0] + j[1] * v_s[1])) < 1e-14, "v_joint = J v_servo");
    CHECK(linkage_joint_to_servo_velocity(l, q, v_j, v_back) == LINKAGE_OK, "%s", linkage_last_error());
    CHECK(fabs(v_back[0] - v_s[0]) < 1e-12 && fabs(v_back[1] - v_s[1]) < 1e-12, "velocity round trip");
    CHECK(linkage_joint_to_servo_torque(l, q, t_j, t_s) == LINKAGE_OK, "%s", linkage_last_error());
    CHECK(fabs(t_s[0] * v_s[0] + t_s[1] * v_s[1] - (t_j[0] * v_j[0] + t_j[1] * v_j[1])) < 1e-12, "power");
    CHECK(linkage_servo_to_joint_torque(l, q, t_s, t_back) == LINKAGE_OK, "%s", linkage_last_error());
    CHECK(fabs(t_back[0] - t_j[0]) < 1e-12 && fabs(t_back[1] - t_j[1]) < 1e-12, "torque round trip");
    linkage_free(l);
  }
  fclose(f);
  CHECK(rows == 5, "reference rows: %d", rows);
}

static void check_bad_input(void) {
  linkage_t *l = open_design("paper-2.toml");
  double q[2] = {0.1, 0.0}, nan_q[2], out[4] = {7, 7, 7, 7}, far[2] = {1.2, 1.2}, wide[2] = {0.0, 0.6};
  double wild[2] = {1.5, -2.0}, zero[2] = {0, 0};
  size_t count = 0;
  nan_q[0] = nan("");
  nan_q[1] = 0.0;
  CHECK(linkage_ik(NULL, q, out) == LINKAGE_ERR_BAD_ARGUMENT, "NULL handle");
  CHECK(strstr(linkage_last_error(), "l is NULL") != NULL, "%s", linkage_last_error());
  CHECK(linkage_ik(l, nan_q, out) == LINKAGE_ERR_BAD_ARGUMENT, "NaN");
  CHECK(strstr(linkage_last_error(), "NaN") != NULL, "%s", linkage_last_error());
  CHECK(linkage_ik(l, NULL, out) == LINKAGE_ERR_BAD_ARGUMENT, "NULL q");
  CHECK(linkage_ik(l, q, NULL) == LINKAGE_ERR_BAD_ARGUMENT, "NULL servo");
  CHECK(linkage_fk(l, q, nan_q, out) == LINKAGE_ERR_BAD_ARGUMENT, "NaN start");
  CHECK(linkage_jacobian(NULL, q, out) == LINKAGE_ERR_BAD_ARGUMENT, "NULL handle");
  CHECK(linkage_fk_exact(l, q, NULL, 4, &count) == LINKAGE_ERR_BAD_ARGUMENT, "NULL modes");
  CHECK(linkage_ik_batch(l, 1, NULL, out, NULL) == LINKAGE_ERR_BAD_ARGUMENT, "NULL batch");
  CHECK(out[0] == 7 && out[1] == 7, "outputs untouched");
  CHECK(linkage_ik(l, far, out) == LINKAGE_ERR_UNREACHABLE, "unreachable: %s", linkage_last_error());
  CHECK(linkage_ik(l, wide, out) == LINKAGE_ERR_BEYOND_LIMIT, "beyond: %s", linkage_last_error());
  CHECK(strstr(linkage_last_error(), "beyond the joint limit") != NULL, "%s", linkage_last_error());
  CHECK(out[0] != 7 && isfinite(out[0]), "beyond a limit, the angles are written");
  CHECK(linkage_fk_exact(l, wild, out, 2, &count) == LINKAGE_ERR_UNREACHABLE, "no assembly");
  CHECK(linkage_fk(l, wild, zero, out) != LINKAGE_OK, "no assembly");
  CHECK(linkage_from_file(NULL) == NULL, "NULL path");
  CHECK(linkage_from_file("/nonexistent/design.toml") == NULL, "missing file");
  CHECK(strstr(linkage_last_error(), "/nonexistent/design.toml") != NULL, "%s", linkage_last_error());
  CHECK(linkage_from_toml("[joint]\naxis1 = [0, 1]\n") == NULL, "bad TOML");
  CHECK(strncmp(linkage_last_error(), "linkage_from_toml: ", 19) == 0, "%s", linkage_last_error());
  CHECK(strcmp(linkage_status_name(LINKAGE_ERR_OTHER_BRANCH), "LINKAGE_ERR_OTHER_BRANCH") == 0, "status name");
  linkage_free(NULL);
  linkage_free(l);
}

static int run_per_pose(const linkage_t *l) {
  double q[2] = {-0.3, 0.1}, far[2] = {1.5, 1.5}, nan_q[2] = {0, 0}, wild[2] = {1.5, -2.0};
  double servo[2], j[4], v[2], modes[2 * LINKAGE_MAX_MODES], batch_q[8] = {-0.3, 0.1, 0.2, -0.1, 1.5, 1.5, 0, 0};
  double batch_out[8];
  int s = 0, st[4];
  size_t count;
  nan_q[0] = nan("");
  s |= linkage_ik(l, q, servo);
  s |= linkage_fk(l, servo, q, v);
  s |= linkage_jacobian(l, q, j);
  s |= linkage_joint_to_servo_torque(l, q, q, v);
  s |= linkage_servo_to_joint_torque(l, q, q, v);
  s |= linkage_servo_to_joint_velocity(l, q, q, v);
  s |= linkage_joint_to_servo_velocity(l, q, q, v);
  s |= linkage_fk_exact(l, servo, modes, LINKAGE_MAX_MODES, &count);
  s |= linkage_ik(l, far, v) != LINKAGE_ERR_UNREACHABLE;
  s |= linkage_ik(l, nan_q, v) != LINKAGE_ERR_BAD_ARGUMENT;
  s |= linkage_fk(l, wild, q, v) == LINKAGE_OK;
  s |= linkage_ik_batch(l, 4, batch_q, batch_out, st) != LINKAGE_ERR_UNREACHABLE;
  return s;
}

static void check_no_allocation(void) {
  linkage_t *l = open_design("humanoid-example.toml");
  int i, s = run_per_pose(l); /* the first call on this thread, outside the count */
  CHECK(s == 0, "per-pose calls: %s", linkage_last_error());
  linkage_test_allocations = 0;
  linkage_test_counting = 1;
  for (i = 0; i < 1000; i++) s |= run_per_pose(l);
  linkage_test_counting = 0;
  CHECK(s == 0, "per-pose calls: %s", linkage_last_error());
  CHECK(linkage_test_allocations == 0, "per-pose calls allocated %ld times", linkage_test_allocations);
  /* The counter works: loading a design allocates. */
  linkage_test_counting = 1;
  linkage_free(open_design("paper-2.toml"));
  linkage_test_counting = 0;
  CHECK(linkage_test_allocations > 0, "the allocation counter counts nothing");
  linkage_free(l);
}

int main(void) {
  check_reference();
  check_bad_input();
  check_no_allocation();
  if (failures) {
    fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  printf("C API: all checks passed\n");
  return 0;
}
