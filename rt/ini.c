/* ini.c: INI parser (format in ini.h). One pass over the text with a fixed
 * line buffer; syntax errors report their line number. */
#include "ini.h"

#include <string.h>

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

static char *trim(char *s)
{
    char *e;
    while (*s && is_space(*s))
        s++;
    e = s + strlen(s);
    while (e > s && is_space(e[-1]))
        *--e = '\0';
    return s;
}

/* strip " ;comment" / " #comment" (a comment character preceded by whitespace) */
static void strip_inline_comment(char *s)
{
    char *p;
    int in_quote = 0;
    for (p = s; *p; p++) {
        if (*p == '"')
            in_quote = !in_quote;
        else if (!in_quote && (*p == ';' || *p == '#') && p > s && is_space(p[-1])) {
            *p = '\0';
            return;
        }
    }
}

static int parse_line(char *line, char *section, size_t section_len,
                      mw_ini_handler handler, void *user, int lineno)
{
    char *s = trim(line), *sep, *key, *value;
    size_t n;
    if (*s == '\0' || *s == ';' || *s == '#')
        return 0;
    if (*s == '[') {
        char *end = strchr(s, ']');
        if (!end)
            return lineno;
        *end = '\0';
        if (trim(end + 1)[0] != '\0' && trim(end + 1)[0] != ';' && trim(end + 1)[0] != '#')
            return lineno;
        s = trim(s + 1);
        n = strlen(s);
        if (n == 0 || n >= section_len)
            return lineno;
        memcpy(section, s, n + 1);
        return 0;
    }
    sep = strpbrk(s, "=:");
    if (!sep)
        return lineno;
    *sep = '\0';
    key = trim(s);
    if (*key == '\0')
        return lineno;
    value = sep + 1;
    strip_inline_comment(value);
    value = trim(value);
    n = strlen(value);
    if (n >= 2 && value[0] == '"' && value[n - 1] == '"') {
        value[n - 1] = '\0';
        value++;
    } else if (memchr(value, '"', n)) {
        return lineno;   /* unbalanced quote */
    }
    return handler(user, section, key, value, lineno) ? lineno : 0;
}

int mw_ini_parse(const char *text, size_t len, mw_ini_handler handler, void *user)
{
    char line[MW_INI_LINE_MAX];
    char section[64] = "";
    size_t i = 0;
    int lineno = 0;
    if (text == NULL && len)
        return 1;
    while (i < len) {
        size_t j = i, n;
        int rc;
        while (j < len && text[j] != '\n')
            j++;
        lineno++;
        n = j - i;
        if (n >= sizeof line || memchr(text + i, '\0', n))
            return lineno;
        memcpy(line, text + i, n);
        line[n] = '\0';
        rc = parse_line(line, section, sizeof section, handler, user, lineno);
        if (rc)
            return rc;
        i = j + 1;
    }
    return 0;
}
