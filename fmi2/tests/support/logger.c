/* Test support: a C-variadic FMI logger (Rust cannot define one on stable). It formats the
   message and hands everything, including the raw format string, to a recorder in the test. */
#include <stdarg.h>
#include <stdio.h>

extern void fmi2_test_record(void *env, const char *instance, int status, const char *category,
                             const char *format, const char *message);

void fmi2_test_logger(void *env, const char *instance, int status, const char *category,
                      const char *format, ...) {
    char buf[4096];
    va_list ap;
    va_start(ap, format);
    vsnprintf(buf, sizeof buf, format, ap);
    va_end(ap);
    fmi2_test_record(env, instance, status, category, format, buf);
}
