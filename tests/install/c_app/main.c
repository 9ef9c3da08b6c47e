/* The golden check through the C API: the synthetic series in, the paper-mode outputs compared
   with the golden values. Built with nothing but the pkg-config flags of driftflow:

     cc main.c $(pkg-config --cflags --libs driftflow) -lm -o golden_check_c
     golden_check_c INPUT.csv GOLDEN.csv

   Exit status 0 when every output is within 1e-9 of the golden value. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <driftflow/driftflow.h>

/* Reads column `col` (0-based) of a CSV with a header into a new array; returns its length. */
static size_t read_column(const char* path, int col, double** out) {
  FILE* f = fopen(path, "r");
  char line[512];
  size_t n = 0, cap = 1024;
  double* v = malloc(cap * sizeof *v);
  if (!f || !v || !fgets(line, sizeof line, f)) {
    fprintf(stderr, "cannot read %s\n", path);
    exit(2);
  }
  while (fgets(line, sizeof line, f)) {
    char* p = line;
    for (int i = 0; i < col && p; ++i) {
      p = strchr(p, ',');
      if (p) ++p;
    }
    if (!p) continue;
    if (n == cap) {
      cap *= 2;
      v = realloc(v, cap * sizeof *v);
      if (!v) exit(2);
    }
    v[n++] = strtod(p, NULL);
  }
  fclose(f);
  *out = v;
  return n;
}

int main(int argc, char** argv) {
  double *x, *rows, *golden, *y;
  size_t n, g, i, k;
  double worst = 0;
  driftflow_options o;
  driftflow_compensator *c = NULL, *bad = NULL;
  driftflow_model model;
  driftflow_status s;

  if (argc != 3) {
    fprintf(stderr, "usage: golden_check_c INPUT.csv GOLDEN.csv\n");
    return 2;
  }
  n = read_column(argv[1], 1, &x);    /* t_s, x */
  g = read_column(argv[2], 0, &rows); /* row, x, akf_psr_paper, ar1_kf */
  read_column(argv[2], 2, &golden);

  driftflow_options_init(&o);
  o.n_min = 2000;
  o.n_max = 2000;
  o.tau = 5;
  o.m = 2;
  o.l = 6;
  o.transition = DRIFTFLOW_TRANSITION_PAPER;
  o.adaptive = DRIFTFLOW_ADAPTIVE_NONE;
  o.clip_apply = DRIFTFLOW_CLIP_STREAM;
  if (driftflow_compensator_new(&o, &c) != DRIFTFLOW_OK) {
    fprintf(stderr, "driftflow_compensator_new: %s\n", driftflow_last_error());
    return 1;
  }
  y = malloc(n * sizeof *y);
  s = driftflow_compensator_push_many(c, x, y, n, NULL);
  if (s != DRIFTFLOW_OK) {
    fprintf(stderr, "push: %s: %s\n", driftflow_status_text(s), driftflow_compensator_error(c));
    return 1;
  }
  if (driftflow_compensator_model(c, &model) != DRIFTFLOW_OK) return 1;
  for (i = 0; i < g; ++i) {
    k = (size_t)rows[i];
    if (k >= n) return 1;
    if (fabs(y[k] - golden[i]) > worst) worst = fabs(y[k] - golden[i]);
  }
  /* An error is a status and a message, not a crash: a prior window below the minimum. */
  o.n_min = 3;
  s = driftflow_compensator_new(&o, &bad);
  printf(
      "driftflow %s (headers %s): tau %d, m %d, l %d; %zu outputs compared, largest "
      "difference %.3g\nn_min = 3 gives %s: %s\n",
      driftflow_version(), DRIFTFLOW_VERSION_STRING, model.tau, model.m, model.l, g, worst,
      driftflow_status_text(s), driftflow_last_error());
  driftflow_compensator_free(c);
  free(x);
  free(rows);
  free(golden);
  free(y);
  return g > 0 && worst <= 1e-9 && model.tau == 5 && model.m == 2 &&
                 s == DRIFTFLOW_INVALID_ARGUMENT && !bad
             ? 0
             : 1;
}
