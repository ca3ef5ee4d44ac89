/*
 * The FMI 2.0 logger callback is variadic (printf-style), which stable Rust cannot define.
 * This shim formats the message with vsnprintf and hands the finished string to the Rust sink
 * stored at the start of the component environment.
 *
 * Contract with src/import/logger.rs: `componentEnvironment` points to a struct whose first
 * member is `uris_log_sink`; the sink is called with the environment pointer itself.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*uris_log_sink)(void *env, const char *instance, int status, const char *category,
                              const char *message);

typedef struct {
    uris_log_sink sink;
} uris_log_env;

void uris_fmi2_logger(void *env, const char *instance, int status, const char *category,
                      const char *format, ...) {
    char small[1024];
    char *text = small;
    char *heap = NULL;
    va_list args;
    int needed;

    if (env == NULL || ((uris_log_env *)env)->sink == NULL) {
        return;
    }
    if (format == NULL) {
        ((uris_log_env *)env)->sink(env, instance, status, category, "(null message)");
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

    ((uris_log_env *)env)->sink(env, instance, status, category, text);
    free(heap);
}
