/*
 * Contracts of the programs' command-line parsing (runtime_c/common/cli_parse.h) on hostile words: empty,
 * blanks, trailing characters, nan, inf, 1e400, 1e-400, huge integers, control characters, long words, option
 * names where a value should be, and random bytes.
 *   cli_real / cli_integer: accept exactly a whole, finite (for integers: decimal), in-range number without a
 *     leading blank (an independent strtod / strtoll oracle); on acceptance the value is the oracle's and
 *     nothing is printed; on refusal the destination is untouched and exactly one line is printed,
 *     "prog: opt 'value': why; allowed: ...";
 *   cli_bad_value / cli_error: exactly one line, whatever the value holds (control characters escaped);
 *   cli_parse: CLI_OK, CLI_HELP or CLI_ERROR; an error is one line on the error stream and nothing on the
 *     output stream, help is the usage on the output stream (a line per option, and --help) and nothing on
 *     the error stream, OK prints nothing and leaves every destination within its option's range.
 * The streams are two temporary files of this process (rewound before each call).
 */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_parse.h"
#include "fuzz.h"

#define FZ_CLI_WORD 160
#define FZ_CLI_LINE 4096

static FILE *stream(int which)
{
    static FILE *files[2];
    if (files[which] == NULL) {
        files[which] = tmpfile();
        if (files[which] == NULL) {
            fprintf(stderr, "fuzz: tmpfile() failed\n");
            abort();
        }
    }
    return files[which];
}

/* What was written to the stream since it was rewound (at most FZ_CLI_LINE - 1 bytes, NUL-terminated);
 * returns the number of bytes written. */
static long written(FILE *s, char *buf)
{
    long n = ftell(s);
    size_t got;
    fflush(s);
    rewind(s);
    got = fread(buf, 1, n > 0 && n < FZ_CLI_LINE ? (size_t)n : (size_t)(FZ_CLI_LINE - 1), s);
    buf[got] = '\0';
    rewind(s);
    return n;
}

/* One line: ends with the only newline of the text, no other control character. */
static int one_line(const char *buf, long n)
{
    if (n <= 1 || n >= FZ_CLI_LINE || buf[n - 1] != '\n') {
        return 0;
    }
    for (long i = 0; i + 1 < n; ++i) {
        if ((unsigned char)buf[i] < 0x20u || buf[i] == 0x7F) {
            return 0;
        }
    }
    return 1;
}

static const char *const WORDS[] = {
    "", "0", "1", "-1", "+2", "0.5", "1e3", "1e400", "-1e400", "1e-400", "4e-320", "nan", "-nan", "inf", "-inf",
    "infinity", "NaN(1)", "0x1p3", "0x", "1x", "x1", " 1", "1 ", "\t2", "1\n", "1,2", "1e", "1e+", ".", "-", "+",
    "99999999999999999999", "-99999999999999999999", "9223372036854775807", "9223372036854775808",
    "-9223372036854775808", "4294967295", "4294967296", "1.0", "007", "5", "6", "exact", "paper", "lqr", "ok",
    "--real", "--int", "--choice", "--path", "--flag", "--custom", "--req", "--help", "-h", "--", "-x", "\xff\xfe",
    "\x1b[2J", "a=b", "M_g=1.1",
};
#define N_WORDS ((int)(sizeof WORDS / sizeof WORDS[0]))

/* A hostile word: one of WORDS, two of them glued, random bytes, or a long run. */
static void word(fz_t *f, char *w)
{
    const int64_t kind = fz_int(f, 0, 9);
    if (kind <= 5) {
        snprintf(w, FZ_CLI_WORD, "%s", WORDS[fz_int(f, 0, N_WORDS - 1)]);
    } else if (kind <= 7) {
        snprintf(w, FZ_CLI_WORD, "%s%s", WORDS[fz_int(f, 0, N_WORDS - 1)], WORDS[fz_int(f, 0, N_WORDS - 1)]);
    } else if (kind == 8) {
        const int n = (int)fz_int(f, 0, FZ_CLI_WORD - 1);
        for (int i = 0; i < n; ++i) {
            w[i] = (char)fz_int(f, 1, 255);
        }
        w[n] = '\0';
    } else {
        const int n = (int)fz_int(f, 60, FZ_CLI_WORD - 1);
        const char c = "9.e-x\x01"[fz_int(f, 0, 5)];
        memset(w, c, (size_t)n);
        w[0] = '1';
        w[n] = '\0';
    }
}

static void range(fz_t *f, double *lo, double *hi)
{
    switch (fz_int(f, 0, 4)) {
    case 0: *lo = 0.0; *hi = 1.0; break;
    case 1: *lo = -1.5; *hi = 1.5; break;
    case 2: *lo = 1.0; *hi = 4294967295.0; break;
    case 3: *lo = 0.0; *hi = 1e9; break;
    default: *lo = -1e300; *hi = 1e300; break;
    }
}

static int custom_ok(const cli_t *cli, const char *opt, const char *value, void *ctx)
{
    if (strcmp(value, "ok") != 0) {
        return cli_bad_value(cli, opt, value, "not ok", "ok");
    }
    ++*(int *)ctx;
    return 1;
}

static void check_numbers(fz_t *f, const cli_t *cli)
{
    char w[FZ_CLI_WORD], buf[FZ_CLI_LINE];
    double lo, hi, v = 777.0, oracle;
    long long iv = 777, ioracle;
    char *end = NULL;
    int ok, expect;
    long n;
    word(f, w);
    range(f, &lo, &hi);
    /* the documented acceptance, from strtod directly */
    errno = 0;
    oracle = strtod(w, &end);
    expect = w[0] != '\0' && !isspace((unsigned char)w[0]) && end != w && *end == '\0' && errno != ERANGE
             && isfinite(oracle) && oracle >= lo && oracle <= hi;
    FZ_CALL(f, cli_real);
    ok = cli_real(cli, "--opt", w, lo, hi, "s", &v);
    n = written(cli->err, buf);
    FZ_CHECK(f, ok == expect, "cli_real: accepts exactly a whole, finite, in-range number without a leading blank");
    if (ok) {
        FZ_CHECK(f, memcmp(&v, &oracle, sizeof v) == 0 && n == 0, "cli_real: the strtod value, nothing printed");
    } else {
        FZ_CHECK(f, v == 777.0, "cli_real: destination untouched on refusal");
        FZ_CHECK(f, one_line(buf, n) && strncmp(buf, "fuzz_cli: --opt '", 17) == 0 && strstr(buf, "; allowed: a number in [") != NULL,
                 "cli_real: refusal is one line naming program, option, value and what is allowed");
    }
    /* integers, from strtoll directly */
    errno = 0;
    ioracle = strtoll(w, &end, 10);
    expect = w[0] != '\0' && !isspace((unsigned char)w[0]) && end != w && *end == '\0' && errno != ERANGE
             && (double)ioracle >= lo && (double)ioracle <= hi && lo >= -9.2e18 && hi <= 9.2e18;
    if (lo >= -9.2e18 && hi <= 9.2e18) {
        FZ_CALL(f, cli_integer);
        ok = cli_integer(cli, "--opt", w, (long long)lo, (long long)hi, "-", &iv);
        n = written(cli->err, buf);
        FZ_CHECK(f, ok == expect, "cli_integer: accepts exactly a whole decimal integer in range");
        if (ok) {
            FZ_CHECK(f, iv == ioracle && n == 0, "cli_integer: the strtoll value, nothing printed");
        } else {
            FZ_CHECK(f, iv == 777, "cli_integer: destination untouched on refusal");
            FZ_CHECK(f, one_line(buf, n) && strncmp(buf, "fuzz_cli: --opt '", 17) == 0 && strstr(buf, "; allowed: an integer in [") != NULL,
                     "cli_integer: refusal is one line naming program, option, value and what is allowed");
        }
    }
    /* the message functions, whatever the value */
    FZ_CALL(f, cli_bad_value);
    FZ_CHECK(f, cli_bad_value(cli, "--opt", w, "why", "what") == 0, "cli_bad_value: returns 0");
    n = written(cli->err, buf);
    FZ_CHECK(f, one_line(buf, n) && (size_t)n <= strlen("fuzz_cli: --opt '': why; allowed: what\n") + 4 * 64 + 3,
             "cli_bad_value: one line, the value escaped and cut after 64 bytes");
    FZ_CALL(f, cli_error);
    FZ_CHECK(f, cli_error(cli, "no value") == 0, "cli_error: returns 0");
    n = written(cli->err, buf);
    FZ_CHECK(f, n == (long)strlen("fuzz_cli: no value\n") && strcmp(buf, "fuzz_cli: no value\n") == 0,
             "cli_error: prog: what");
}

static void check_parse(fz_t *f, const cli_t *cli)
{
    static const char *const CHOICES[] = { "5", "6", "exact", NULL };
    char words[9][FZ_CLI_WORD], out[FZ_CLI_LINE], err[FZ_CLI_LINE];
    char *argv[10];
    double real = 0.5;
    long long integer = 3;
    int index = 1, flag = 0, customs = 0, given = 0;
    const char *path = NULL, *req = NULL;
    const int required = fz_int(f, 0, 3) == 0;
    const cli_option_t opts[] = {
        { .name = "--real", .metavar = "S", .help = "a real", .unit = "s", .lo = 0.0, .hi = 1.0, .real = &real,
          .given = &given },
        { .name = "--int", .metavar = "N", .help = "an integer", .unit = "-", .lo = -5.0, .hi = 4294967295.0,
          .integer = &integer },
        { .name = "--choice", .metavar = "5|6|exact", .help = "a choice", .choices = CHOICES, .index = &index },
        { .name = "--path", .metavar = "FILE", .help = "a path", .string = &path },
        { .name = "--flag", .help = "a flag", .flag = &flag },
        { .name = "--custom", .metavar = "ok", .help = "custom", .custom = custom_ok, .ctx = &customs, .allowed = "ok" },
        { .name = "--req", .metavar = "R", .help = "required or not", .string = &req, .required = required },
    };
    const int n_opts = (int)(sizeof opts / sizeof opts[0]);
    const int argc = (int)fz_int(f, 1, 9);
    long n_out, n_err;
    int rc;
    argv[0] = words[0];
    snprintf(words[0], FZ_CLI_WORD, "fuzz_cli");
    for (int i = 1; i < argc; ++i) {
        word(f, words[i]);
        argv[i] = words[i];
    }
    argv[argc] = NULL;
    FZ_CALL(f, cli_parse);
    rc = cli_parse(cli, "[options]", opts, n_opts, argc, argv);
    n_out = written(cli->out, out);
    n_err = written(cli->err, err);
    FZ_CHECK(f, rc == CLI_OK || rc == CLI_HELP || rc == CLI_ERROR, "cli_parse: status");
    if (rc == CLI_ERROR) {
        FZ_CHECK(f, one_line(err, n_err) && strncmp(err, "fuzz_cli: ", 10) == 0 && n_out == 0,
                 "cli_parse: an error is one line on the error stream, nothing on the output stream");
    } else if (rc == CLI_HELP) {
        int lines = 0;
        for (long i = 0; i < n_out && i < FZ_CLI_LINE; ++i) {
            lines += out[i] == '\n';
        }
        FZ_CHECK(f, n_err == 0 && strncmp(out, "usage: fuzz_cli ", 16) == 0 && lines == n_opts + 2,
                 "cli_parse: help is the usage (a line per option) on the output stream, nothing on the error stream");
    } else {
        FZ_CHECK(f, n_out == 0 && n_err == 0, "cli_parse: OK prints nothing");
        FZ_CHECK(f, real >= 0.0 && real <= 1.0 && integer >= -5 && integer <= 4294967295LL && index >= 0 && index <= 2
                        && (path == NULL || path[0] != '\0') && (flag == 0 || flag == 1) && (!required || req != NULL)
                        && (req == NULL || req[0] != '\0'),
                 "cli_parse: OK leaves every destination within its option's range, a required option given");
        FZ_CHECK(f, given == 0 || given == 1, "cli_parse: given is a flag");
    }
}

void fz_cli(fz_t *f)
{
    const cli_t cli = { "fuzz_cli", stream(0), stream(1) };
    rewind(cli.out);
    rewind(cli.err);
    check_numbers(f, &cli);
    check_parse(f, &cli);
}
