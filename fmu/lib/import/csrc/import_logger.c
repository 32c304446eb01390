/* The importer's fmi2CallbackLogger. The logger is printf-like and variadic, which
 * stable Rust cannot define, so this shim formats the message and forwards the finished
 * text to the Rust sink stored first in the component environment.
 *
 * The FMU is not trusted: its format string may name more arguments than it passes, or
 * conversions that write (%n). So the shim never hands the format to vsnprintf. It walks
 * the format itself and formats one conversion at a time with a format it builds:
 * - numbers (%d %i %u %o %x %X %c %e %f %g %a and their flags, width, precision and length
 *   modifiers) read their argument as the conversion says; a missing argument reads a
 *   leftover register or stack slot, which gives a wrong number and nothing worse;
 * - %s copies the string through process_vm_readv, which fails instead of faulting on an
 *   address that is not readable: a missing or bad pointer prints "(bad pointer)";
 * - %p prints the address; %% prints %;
 * - %n and any conversion not listed are copied as text.
 * A `*` width or precision reads an int, as printf would. Strings are read up to 64 KiB,
 * the text is cut at 128 KiB. The instance name and the category are copied the same
 * careful way. */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/uio.h>
#include <unistd.h>

/* The Rust sink (twr-import's instance.rs). It receives the environment the FMU passed,
 * unchecked: the Rust side accepts only environments of live instances, so a forged
 * pointer is never dereferenced here or there. */
void twr_import_log_sink(void *env, const char *instance_name, int status,
                         const char *category, const char *text);

enum { MAX_TEXT = 131072, MAX_STRING = 65536 };

struct out {
    char *buf;
    size_t len;
    size_t cap;
};

static void put(struct out *o, const char *s, size_t n) {
    if (o->len + n + 1 > o->cap) {
        n = o->cap > o->len + 1 ? o->cap - o->len - 1 : 0;
    }
    memcpy(o->buf + o->len, s, n);
    o->len += n;
    o->buf[o->len] = '\0';
}

/* Copies up to MAX_STRING bytes of the NUL-terminated string at `p` into `dst`, reading
 * through process_vm_readv page by page so that an unreadable address fails cleanly.
 * Returns the length, or -1 if nothing could be read. */
static long safe_copy(const char *p, char *dst) {
    if (p == NULL) {
        return -1;
    }
    long len = 0;
    pid_t self = getpid();
    while (len < MAX_STRING) {
        uintptr_t at = (uintptr_t)p + (uintptr_t)len;
        size_t page_left = 4096 - (at % 4096);
        size_t want = (size_t)(MAX_STRING - len) < page_left ? (size_t)(MAX_STRING - len) : page_left;
        struct iovec local = {dst + len, want};
        struct iovec remote = {(void *)at, want};
        ssize_t got = process_vm_readv(self, &local, 1, &remote, 1, 0);
        if (got <= 0) {
            return len > 0 ? len : -1;
        }
        char *nul = memchr(dst + len, '\0', (size_t)got);
        if (nul != NULL) {
            return (long)(nul - dst);
        }
        len += got;
    }
    return len;
}

static void format_message(struct out *o, const char *format, va_list *args) {
    const char *f = format;
    while (*f != '\0' && o->len + 1 < o->cap) {
        if (*f != '%') {
            const char *next = strchr(f, '%');
            size_t n = next != NULL ? (size_t)(next - f) : strlen(f);
            put(o, f, n);
            f += n;
            continue;
        }
        const char *start = f++;
        if (*f == '%') {
            put(o, "%", 1);
            f++;
            continue;
        }
        /* flags, width, precision */
        char spec[32];
        size_t k = 0;
        spec[k++] = '%';
        while (*f != '\0' && strchr("-+ #0", *f) != NULL && k < 8) {
            spec[k++] = *f++;
        }
        int star_width = 0, star_precision = 0, width = 0, precision = 0;
        if (*f == '*') {
            star_width = 1;
            f++;
            spec[k++] = '*';
        } else {
            while (*f >= '0' && *f <= '9' && k < 16) {
                spec[k++] = *f++;
            }
        }
        if (*f == '.') {
            spec[k++] = *f++;
            if (*f == '*') {
                star_precision = 1;
                f++;
                spec[k++] = '*';
            } else {
                while (*f >= '0' && *f <= '9' && k < 24) {
                    spec[k++] = *f++;
                }
            }
        }
        if (star_width) {
            width = va_arg(*args, int);
        }
        if (star_precision) {
            precision = va_arg(*args, int);
        }
        /* length modifiers */
        char length[3] = {0, 0, 0};
        if (*f == 'h' || *f == 'l') {
            length[0] = *f++;
            if (*f == length[0]) {
                length[1] = *f++;
            }
        } else if (*f == 'z' || *f == 'j' || *f == 't' || *f == 'L') {
            length[0] = *f++;
        }
        char conversion = *f;
        if (conversion == '\0') {
            put(o, start, strlen(start));
            return;
        }
        f++;
        static __thread char piece[MAX_STRING + 1024];
        int n = -1;
        /* The spec for snprintf: "%", the flags, width and precision (a `*` stays and its
         * value is passed), the length the argument is read with, the conversion. */
#define EMIT(len, value)                                                                   \
    do {                                                                                   \
        size_t at = k;                                                                     \
        for (const char *l = (len); *l != '\0'; l++) spec[at++] = *l;                     \
        spec[at++] = conversion;                                                           \
        spec[at] = '\0';                                                                   \
        if (star_width && star_precision)                                                  \
            n = snprintf(piece, sizeof piece, spec, width, precision, value);              \
        else if (star_width)                                                               \
            n = snprintf(piece, sizeof piece, spec, width, value);                         \
        else if (star_precision)                                                           \
            n = snprintf(piece, sizeof piece, spec, precision, value);                     \
        else                                                                               \
            n = snprintf(piece, sizeof piece, spec, value);                                \
    } while (0)
        int wide = length[0] == 'l' || length[0] == 'z' || length[0] == 'j' || length[0] == 't';
        int very_wide = length[0] == 'l' && length[1] == 'l';
        switch (conversion) {
        case 'd':
        case 'i':
            if (very_wide) {
                EMIT("ll", va_arg(*args, long long));
            } else if (wide) {
                EMIT("l", va_arg(*args, long));
            } else {
                EMIT(length, va_arg(*args, int)); /* h, hh or none */
            }
            break;
        case 'u':
        case 'o':
        case 'x':
        case 'X':
            if (very_wide) {
                EMIT("ll", va_arg(*args, unsigned long long));
            } else if (wide) {
                EMIT("l", va_arg(*args, unsigned long));
            } else {
                EMIT(length, va_arg(*args, unsigned int));
            }
            break;
        case 'c':
            EMIT("", va_arg(*args, int));
            break;
        case 'e':
        case 'E':
        case 'f':
        case 'F':
        case 'g':
        case 'G':
        case 'a':
        case 'A':
            if (length[0] == 'L') {
                EMIT("L", va_arg(*args, long double));
            } else {
                EMIT("", va_arg(*args, double));
            }
            break;
        case 'p':
            EMIT("", va_arg(*args, void *));
            break;
        case 's': {
            const char *p = va_arg(*args, const char *);
            static __thread char copied[MAX_STRING + 1];
            long got = safe_copy(p, copied);
            if (got < 0) {
                put(o, p == NULL ? "(null)" : "(bad pointer)", p == NULL ? 6 : 13);
                continue;
            }
            copied[got] = '\0';
            EMIT("", (const char *)copied);
            break;
        }
        default:
            /* %n and anything unknown: text, never a conversion. */
            put(o, start, (size_t)(f - start));
            continue;
        }
#undef EMIT
        if (n > 0) {
            put(o, piece, (size_t)n < sizeof piece ? (size_t)n : sizeof piece - 1);
        }
    }
}

void twr_import_logger(void *env, const char *instance_name, int status, const char *category,
                       const char *message, ...) {
    struct out o = {malloc(MAX_TEXT), 0, MAX_TEXT};
    char fallback[64];
    if (o.buf == NULL) {
        o.buf = fallback;
        o.cap = sizeof fallback;
    }
    o.buf[0] = '\0';
    if (message == NULL) {
        put(&o, "(NULL message)", 14);
    } else {
        /* The format itself is read safely too: it may not be a valid string. */
        static __thread char format[MAX_STRING + 1];
        long got = safe_copy(message, format);
        if (got < 0) {
            put(&o, "(unreadable message)", 20);
        } else {
            format[got] = '\0';
            va_list args;
            va_start(args, message);
            format_message(&o, format, &args);
            va_end(args);
        }
    }
    /* The instance name and the category come from the FMU as well. */
    static __thread char name[MAX_STRING + 1], cat[MAX_STRING + 1];
    long got_name = safe_copy(instance_name, name), got_cat = safe_copy(category, cat);
    name[got_name < 0 ? 0 : got_name] = '\0';
    cat[got_cat < 0 ? 0 : got_cat] = '\0';
    twr_import_log_sink(env, name, status, cat, o.buf);
    if (o.buf != fallback) {
        free(o.buf);
    }
}
