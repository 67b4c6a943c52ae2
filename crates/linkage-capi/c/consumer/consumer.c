/* Written against linkage.h alone: IK, FK and J of a design file given on the command line. */
#include <stdio.h>

#include <linkage.h>

int main(int argc, char **argv) {
  double q[2] = {0.1, -0.2}, servo[2], back[2], j[4];
  linkage_t *l;
  if (argc < 2) return 2;
  l = linkage_from_file(argv[1]);
  if (!l) {
    fprintf(stderr, "%s\n", linkage_last_error());
    return 1;
  }
  if (linkage_ik(l, q, servo) || linkage_fk(l, servo, q, back) || linkage_jacobian(l, q, j)) {
    fprintf(stderr, "%s\n", linkage_last_error());
    return 1;
  }
  printf("%.17g %.17g %.17g %.17g %.17g %.17g\n", servo[0], servo[1], j[0], j[1], j[2], j[3]);
  linkage_free(l);
  return 0;
}
