/*
 * Command-line parsing of the compiled programs: see cli_parse.h.
 */
#include "cli_parse.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define CLI_MAX_OPTIONS 64
#define CLI_VALUE_SHOWN 64    /* bytes of a value shown in a message */

/* The value as it may be printed on one line: control and non-ASCII bytes as \xNN, cut after CLI_VALUE_SHOWN. */
static void shown(char *buf, size_t size, const char *text)
{
    size_t k = 0, i = 0;
    for (; i < CLI_VALUE_SHOWN && text[i] != '\0' && k + 5 < size; ++i) {
        const unsigned char c = (unsigned char)text[i];
        if (c < 0x20u || c >= 0x7Fu || c == '\\') {
            k += (size_t)snprintf(buf + k, size - k, "\\x%02X", (unsigned)c);
        } else {
            buf[k++] = (char)c;
        }
    }
    if (text[i] != '\0' && k + 4 < size) {
        memcpy(buf + k, "...", 3);
        k += 3;
    }
    buf[k] = '\0';
}

static FILE *err_of(const cli_t *cli)
{
    return cli->err != NULL ? cli->err : stderr;
}

int cli_error(const cli_t *cli, const char *what)
{
    fprintf(err_of(cli), "%s: %s\n", cli->prog, what);
    return 0;
}

int cli_bad_value(const cli_t *cli, const char *opt, const char *value, const char *why, const char *allowed)
{
    char v[4 * CLI_VALUE_SHOWN + 8];
    shown(v, sizeof v, value);
    fprintf(err_of(cli), "%s: %s '%s': %s; allowed: %s\n", cli->prog, opt, v, why, allowed);
    return 0;
}

static const char *unit_suffix(const char *unit)
{
    return (unit == NULL || unit[0] == '\0' || strcmp(unit, "-") == 0) ? "" : unit;
}

static void real_allowed(char *buf, size_t size, double lo, double hi, const char *unit)
{
    const char *u = unit_suffix(unit);
    snprintf(buf, size, "a number in [%.10g, %.10g]%s%s", lo, hi, u[0] != '\0' ? " " : "", u);
}

static void integer_allowed(char *buf, size_t size, long long lo, long long hi, const char *unit)
{
    const char *u = unit_suffix(unit);
    snprintf(buf, size, "an integer in [%lld, %lld]%s%s", lo, hi, u[0] != '\0' ? " " : "", u);
}

/* What is wrong with a word as a number, given where its conversion ended (NULL: nothing). */
static const char *word_problem(const char *text, const char *end, const char *not_a)
{
    if (text[0] == '\0') {
        return "empty value";
    }
    if (isspace((unsigned char)text[0])) {
        return "a leading blank";
    }
    if (end == text) {
        return not_a;
    }
    return *end != '\0' ? "characters after the number" : NULL;
}

int cli_real(const cli_t *cli, const char *opt, const char *text, double lo, double hi, const char *unit,
             double *out)
{
    char allowed[160];
    char *end = NULL;
    const char *why;
    double v;
    real_allowed(allowed, sizeof allowed, lo, hi, unit);
    errno = 0;
    v = strtod(text, &end);
    why = word_problem(text, end, "not a number");
    if (why == NULL && errno == ERANGE) {   /* overflow gives +-HUGE_VAL (inf), underflow a tiny or zero value */
        why = fabs(v) > 1.0 ? "beyond the range of a double" : "too small for a double (underflow)";
    }
    if (why == NULL && !isfinite(v)) {
        why = "not finite";
    }
    if (why == NULL && !(v >= lo && v <= hi)) {
        why = "out of range";
    }
    if (why != NULL) {
        return cli_bad_value(cli, opt, text, why, allowed);
    }
    *out = v;
    return 1;
}

int cli_integer(const cli_t *cli, const char *opt, const char *text, long long lo, long long hi, const char *unit,
                long long *out)
{
    char allowed[160];
    char *end = NULL;
    const char *why;
    long long v;
    integer_allowed(allowed, sizeof allowed, lo, hi, unit);
    errno = 0;
    v = strtoll(text, &end, 10);
    why = word_problem(text, end, "not a decimal integer");
    if (why == NULL && errno == ERANGE) {
        why = "beyond the range of a 64-bit integer";
    }
    if (why == NULL && (v < lo || v > hi)) {
        why = "out of range";
    }
    if (why != NULL) {
        return cli_bad_value(cli, opt, text, why, allowed);
    }
    *out = v;
    return 1;
}

static void choices_allowed(char *buf, size_t size, const char *const *choices)
{
    size_t k = (size_t)snprintf(buf, size, "one of");
    for (int i = 0; choices[i] != NULL && k < size; ++i) {
        k += (size_t)snprintf(buf + k, size - k, "%s %s", i == 0 ? "" : ",", choices[i]);
    }
}

/* What an option allows, for messages and the usage. */
static void allowed_of(const cli_option_t *o, char *buf, size_t size)
{
    if (o->real != NULL) {
        real_allowed(buf, size, o->lo, o->hi, o->unit);
    } else if (o->integer != NULL) {
        integer_allowed(buf, size, (long long)o->lo, (long long)o->hi, o->unit);
    } else if (o->choices != NULL) {
        choices_allowed(buf, size, o->choices);
    } else if (o->string != NULL) {
        snprintf(buf, size, "a file path (not empty)");
    } else if (o->flag != NULL) {
        snprintf(buf, size, "a flag (no value)");
    } else {
        snprintf(buf, size, "%s", o->allowed != NULL ? o->allowed : "see --help");
    }
}

static const cli_option_t *find(const cli_option_t *opts, int n, const char *name)
{
    for (int i = 0; i < n; ++i) {
        if (strcmp(opts[i].name, name) == 0) {
            return &opts[i];
        }
    }
    return NULL;
}

static void usage(const cli_t *cli, const char *synopsis, const cli_option_t *opts, int n)
{
    FILE *out = cli->out != NULL ? cli->out : stdout;
    fprintf(out, "usage: %s %s\n", cli->prog, synopsis);
    for (int i = 0; i < n; ++i) {
        const cli_option_t *o = &opts[i];
        char head[64], allowed[256], dflt[96];
        snprintf(head, sizeof head, "%s%s%s", o->name, o->metavar != NULL ? " " : "", o->metavar != NULL ? o->metavar : "");
        allowed_of(o, allowed, sizeof allowed);
        dflt[0] = '\0';
        if (o->required) {
            snprintf(dflt, sizeof dflt, " (required)");
        } else if (o->real != NULL && *o->real >= o->lo && *o->real <= o->hi) {   /* outside: the program decides */
            snprintf(dflt, sizeof dflt, " (default %.10g)", *o->real);
        } else if (o->integer != NULL && (double)*o->integer >= o->lo && (double)*o->integer <= o->hi) {
            snprintf(dflt, sizeof dflt, " (default %lld)", *o->integer);
        } else if (o->choices != NULL && *o->index >= 0) {   /* < 0: a default the program decides */
            snprintf(dflt, sizeof dflt, " (default %s)", o->choices[*o->index]);
        } else if (o->string != NULL && *o->string != NULL) {
            snprintf(dflt, sizeof dflt, " (default %s)", *o->string);
        }
        fprintf(out, "  %-22s %s; %s%s\n", head, o->help, allowed, dflt);
    }
    fprintf(out, "  %-22s this text\n", "--help");
}

int cli_parse(const cli_t *cli, const char *synopsis, const cli_option_t *opts, int n, int argc, char **argv)
{
    unsigned char seen[CLI_MAX_OPTIONS];
    char allowed[256], msg[512], v[4 * CLI_VALUE_SHOWN + 8];
    if (n > CLI_MAX_OPTIONS) {
        return cli_error(cli, "internal error: too many options"), CLI_ERROR;
    }
    memset(seen, 0, sizeof seen);
    /* names, values present, --help */
    for (int i = 1; i < argc; ++i) {
        const cli_option_t *o;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(cli, synopsis, opts, n);
            return CLI_HELP;
        }
        o = find(opts, n, argv[i]);
        if (o == NULL) {
            size_t k;
            shown(v, sizeof v, argv[i]);
            k = (size_t)snprintf(msg, sizeof msg, "%s '%s'; allowed: the options", argv[i][0] == '-' ? "unknown option"
                                 : "not an option", v);
            for (int j = 0; j < n && k < sizeof msg; ++j) {
                k += (size_t)snprintf(msg + k, sizeof msg - k, " %s", opts[j].name);
            }
            if (k < sizeof msg) {
                snprintf(msg + k, sizeof msg - k, " (%s --help)", cli->prog);
            }
            cli_error(cli, msg);
            return CLI_ERROR;
        }
        if (o->flag == NULL) {
            /* no value, or the next word is one of the options: the value is missing */
            if (i + 1 >= argc || find(opts, n, argv[i + 1]) != NULL) {
                allowed_of(o, allowed, sizeof allowed);
                fprintf(err_of(cli), "%s: %s: missing value; allowed: %s\n", cli->prog, o->name, allowed);
                return CLI_ERROR;
            }
            ++i;
        }
        seen[o - opts] = 1;
    }
    for (int i = 0; i < n; ++i) {
        if (opts[i].required && !seen[i]) {
            fprintf(err_of(cli), "%s: %s %s missing (required); usage: %s %s\n", cli->prog, opts[i].name,
                    opts[i].metavar != NULL ? opts[i].metavar : "", cli->prog, synopsis);
            return CLI_ERROR;
        }
    }
    /* the values, in order */
    for (int i = 1; i < argc; ++i) {
        const cli_option_t *o = find(opts, n, argv[i]);
        const char *val = o->flag == NULL ? argv[++i] : NULL;
        int ok = 1;
        if (o->real != NULL) {
            ok = cli_real(cli, o->name, val, o->lo, o->hi, o->unit, o->real);
        } else if (o->integer != NULL) {
            ok = cli_integer(cli, o->name, val, (long long)o->lo, (long long)o->hi, o->unit, o->integer);
        } else if (o->choices != NULL) {
            int k = 0;
            while (o->choices[k] != NULL && strcmp(o->choices[k], val) != 0) {
                ++k;
            }
            if (o->choices[k] == NULL) {
                allowed_of(o, allowed, sizeof allowed);
                ok = cli_bad_value(cli, o->name, val, val[0] == '\0' ? "empty value" : "not one of the choices",
                                   allowed);
            } else {
                *o->index = k;
            }
        } else if (o->string != NULL) {
            if (val[0] == '\0') {
                ok = cli_bad_value(cli, o->name, val, "empty value", "a file path (not empty)");
            } else {
                *o->string = val;
            }
        } else if (o->flag != NULL) {
            *o->flag = 1;
        } else {
            ok = o->custom(cli, o->name, val, o->ctx);
        }
        if (!ok) {
            return CLI_ERROR;
        }
        if (o->given != NULL) {
            *o->given = 1;
        }
    }
    return CLI_OK;
}
