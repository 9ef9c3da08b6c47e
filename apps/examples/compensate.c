/* Compensates one gyro axis read from standard input, one number per line, and writes one
   compensated number per line: driftflow's C API, as a C program or a ctypes binding uses it. */
#include <stdio.h>

#include <driftflow/driftflow.h>

int main(void) {
  driftflow_options options;
  driftflow_compensator* c = NULL;
  double raw, out;
  driftflow_model model;

  driftflow_options_init(&options); /* AKF-PSR; tau and m by the C-C method */
  options.n_min = 2000;             /* the prior window: 20 s at 100 Hz */
  if (driftflow_compensator_new(&options, &c) != DRIFTFLOW_OK) {
    fprintf(stderr, "error: %s\n", driftflow_last_error());
    return 2;
  }
  while (scanf("%lf", &raw) == 1) {
    if (driftflow_compensator_push(c, raw, &out) != DRIFTFLOW_OK) {
      fprintf(stderr, "error: %s\n", driftflow_compensator_error(c));
      driftflow_compensator_free(c);
      return 2;
    }
    printf("%.17g\n", out);
  }
  if (driftflow_compensator_model(c, &model) == DRIFTFLOW_OK) {
    fprintf(stderr, "tau %d, m %d, l %d, q %g, r %g\n", model.tau, model.m, model.l, model.q,
            model.r);
  }
  driftflow_compensator_free(c);
  return 0;
}
