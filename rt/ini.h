/* ini.h: a small INI parser (the format of libinih): "[section]" headers,
 * "key = value" (or "key: value") pairs, full-line comments starting with ';'
 * or '#', inline " ;" comments, surrounding whitespace trimmed, optional
 * double quotes around a value. Lines are limited to MW_INI_LINE_MAX bytes.
 * Works on a caller buffer: no allocation, no global state. */
#ifndef MW_RT_INI_H
#define MW_RT_INI_H

#include <stddef.h>

#define MW_INI_LINE_MAX 512

/* Called once per pair; returns 0 to continue, non-zero to stop with an error. */
typedef int (*mw_ini_handler)(void *user, const char *section, const char *key,
                              const char *value, int line);

/* Parses len bytes of text (NUL bytes are an error). Returns 0, or the
 * 1-based number of the first bad line (syntax error, line too long, or the
 * handler refused the pair). */
int mw_ini_parse(const char *text, size_t len, mw_ini_handler handler, void *user);

#endif
