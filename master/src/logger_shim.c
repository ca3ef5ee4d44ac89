/*
 * The FMI 2.0 logger callback is variadic (printf-style), which stable Rust cannot define.
 * This shim formats the message with vsnprintf and hands the finished string and the
 * component environment, untouched, to `uris_log_sink` (src/import/logger.rs), which looks the
 * environment up among the live ones before using it: an FMU that passes a bad pointer as its
 * environment gets its message dropped, and the master does not crash.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

void uris_log_sink(void *env, const char *instance, int status, const char *category,
                   const char *message);

void uris_fmi2_logger(void *env, const char *instance, int status, const char *category,
                      const char *format, ...) {
    char small[1024];
    char *text = small;
    char *heap = NULL;
    va_list args;
    int needed;

    if (format == NULL) {
        uris_log_sink(env, instance, status, category, "(null message)");
        return;
    }

    va_start(args, format);
    needed = vsnprintf(small, sizeof small, format, args);
    va_end(args);

    if (needed < 0) {
        text = "(message could not be formatted)";
    } else if ((size_t)needed >= sizeof small) {
        heap = (char *)malloc((size_t)needed + 1);
        if (heap != NULL) {
            va_start(args, format);
            vsnprintf(heap, (size_t)needed + 1, format, args);
            va_end(args);
            text = heap;
        }
        /* else: keep the truncated message in `small` */
    }

    uris_log_sink(env, instance, status, category, text);
    free(heap);
}
