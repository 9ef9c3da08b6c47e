/* A shared library that is not a driftflow plugin: it exports no entry point. */
__attribute__((visibility("default"))) int some_other_library_function(void) {
  return 42;
}
