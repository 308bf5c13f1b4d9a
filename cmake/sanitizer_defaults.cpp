// Default sanitizer options, compiled into every test and fuzz-replay executable of a
// RELALT_SANITIZE build (the asan preset), so a test run by hand, by ctest or by CI behaves the
// same: stop at the first report, fail on leaks. ASAN_OPTIONS / UBSAN_OPTIONS in the environment
// still override these.
extern "C" {
const char* __asan_default_options() {
  return "halt_on_error=1:detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1:"
         "strict_string_checks=1:check_initialization_order=1";
}
const char* __ubsan_default_options() { return "halt_on_error=1:print_stacktrace=1"; }
const char* __lsan_default_options() { return "report_objects=1"; }
}
