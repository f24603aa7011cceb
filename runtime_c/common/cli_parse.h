/*
 * Command-line parsing of the compiled programs (runtime_c/wip/sim_wip.c, mc_wip.c, wip_longrun.c,
 * runtime_c/biped/sim_biped.c, sim_biped_run.c): each program lists its options in a table, and this
 * parses argv against it with every check a hostile value needs, prints its usage (--help, stdout, exit 0)
 * from the same table, and on any bad input prints ONE line to stderr naming the program, the option, the
 * value and what is allowed:
 *
 *     sim_wip: --tf '1x': not a number; allowed: a number in [0.001, 60] s
 *
 * A number must be the whole argument (no leading blank, nothing after it, not empty), finite, within the
 * range of a double (strtod's ERANGE, overflow or underflow, is an error), and within the option's closed
 * range [lo, hi]; an integer is decimal, within the range of long long (strtoll's ERANGE) and within
 * [lo, hi].  A value is printed with its control characters escaped (\xNN) and cut after 64 bytes, so the
 * message stays one line.  Programs parse all their options before they open any file; CLI_EXIT_USAGE (2)
 * is the exit status of a bad command line, as for the project's other tools (1: the run itself failed).
 *
 * Hand-written; C99 with stdio (host programs, and sim_biped on the emulated MCU through semihosting).
 */
#ifndef CLI_PARSE_H
#define CLI_PARSE_H

#define CLI_EXIT_USAGE 2

/* cli_parse() results */
#define CLI_OK 0        /* every option parsed; run */
#define CLI_HELP 1      /* --help: the usage is printed on stdout; exit 0 */
#define CLI_ERROR 2     /* one line is printed on stderr; exit CLI_EXIT_USAGE */

#include <stdio.h>

/** The program: its name (first word of every message) and its streams (NULL: stdout for --help, stderr
 *  for errors; the fuzzer passes files of its own). */
typedef struct {
    const char *prog;
    FILE *out, *err;
} cli_t;

/** A custom value parser (for values like NAME=FACTOR): returns 1, or prints the error line with
 *  cli_bad_value() and returns 0. */
typedef int (*cli_custom_fn)(const cli_t *cli, const char *opt, const char *value, void *ctx);

/**
 * One option.  Exactly one of real, integer, choices (with index), string, flag, custom is set: that is its
 * kind.  What it holds before cli_parse() is its default (printed by --help when it is within the option's
 * range: a value outside it, e.g. -1, is a default the program decides, said in help).
 */
typedef struct {
    const char *name;              /**< "--tf" */
    const char *metavar;           /**< "S" (usage text; NULL for a flag) */
    const char *help;              /**< what it is, with the symbol of the paper, e.g. "stand-up time t_f" */
    const char *unit;              /**< "s", "rad", "1/s", "-" (real and integer options) */
    double lo, hi;                 /**< the closed range of a real or integer option */
    double *real;                  /**< a number in [lo, hi] */
    long long *integer;            /**< an integer in [lo, hi] */
    const char *const *choices;    /**< one of these words (NULL-terminated); index gets its position (a
                                        default index < 0: none, the program decides) */
    int *index;
    const char **string;           /**< a non-empty string (a file path) */
    int *flag;                     /**< no value: set to 1 */
    cli_custom_fn custom;          /**< a value parsed by custom(cli, name, value, ctx) */
    void *ctx;
    const char *allowed;           /**< custom: what is allowed (usage and errors); others: NULL (derived) */
    int required;                  /**< 1: must be given */
    int *given;                    /**< if not NULL: set to 1 when the option is on the command line (else untouched) */
} cli_option_t;

/**
 * Parse argv[1..argc-1] against opts[0..n-1] (options and their values; no positional arguments).
 * First every option name and the presence of every value is checked (unknown option, missing value -- at
 * the end, or where the next word is one of the option names --, a required option absent), and --help or -h anywhere an option may stand prints the usage; then the values
 * are converted in order (a repeated option: the last one, a custom one: each).
 * @param synopsis one line after "usage: " (the option summary; --help adds a line per option)
 * @return CLI_OK, CLI_HELP or CLI_ERROR (see above); on CLI_ERROR the destinations of options after the
 *         bad one keep their defaults and the program must exit CLI_EXIT_USAGE without writing anything.
 */
int cli_parse(const cli_t *cli, const char *synopsis, const cli_option_t *opts, int n, int argc, char **argv);

/** One real number in [lo, hi] (unit for the message).  1: *out set, nothing printed; 0: *out untouched,
 *  the error line printed. */
int cli_real(const cli_t *cli, const char *opt, const char *text, double lo, double hi, const char *unit,
             double *out);
/** One decimal integer in [lo, hi].  1: *out set, nothing printed; 0: *out untouched, the error line printed. */
int cli_integer(const cli_t *cli, const char *opt, const char *text, long long lo, long long hi, const char *unit,
                long long *out);
/** Print "prog: opt 'value': why; allowed: allowed" (value escaped, see above) on the error stream;
 *  returns 0. */
int cli_bad_value(const cli_t *cli, const char *opt, const char *value, const char *why, const char *allowed);
/** Print "prog: what" on stderr (what: one line made by the program; a user's value goes through
 *  cli_bad_value); returns 0. */
int cli_error(const cli_t *cli, const char *what);

#endif /* CLI_PARSE_H */
