/* The importer's fmi2CallbackLogger. The logger is printf-like and
 * variadic, which stable Rust cannot define, so this shim formats the message with
 * vsnprintf and forwards the finished text to the Rust sink stored first in the
 * component environment. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*twr_import_log_sink)(void *env, const char *instance_name, int status,
                                  const char *category, const char *text);

/* The Rust side's environment starts with the sink (a #[repr(C)] struct). */
struct twr_import_log_env {
    twr_import_log_sink sink;
};

void twr_import_logger(void *env, const char *instance_name, int status, const char *category,
                     const char *message, ...) {
    char small[1024];
    char *text = small;
    const char *format = message != NULL ? message : "(NULL message)";
    va_list args;

    va_start(args, message);
    int n = vsnprintf(small, sizeof small, format, args);
    va_end(args);
    if (n < 0) {
        text = "(unformattable log message)";
    } else if ((size_t)n >= sizeof small) {
        char *large = malloc((size_t)n + 1);
        if (large != NULL) {
            va_start(args, message);
            vsnprintf(large, (size_t)n + 1, format, args);
            va_end(args);
            text = large;
        }
    }

    struct twr_import_log_env *log_env = env;
    if (log_env != NULL && log_env->sink != NULL) {
        log_env->sink(env, instance_name, status, category, text);
    } else {
        /* An FMU that lost its environment pointer: do not drop the message. */
        fprintf(stderr, "[%s] %s (status %d): %s\n", instance_name ? instance_name : "?",
                category ? category : "", status, text);
    }
    if (text != small && n >= 0) {
        free(text);
    }
}
