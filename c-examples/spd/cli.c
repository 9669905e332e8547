/*
 * cli.c: argument parsing for the SPD tracers (cli.h). Limits are those
 * of `rayshoot trace`, so both programs accept the same command lines.
 */
#define _POSIX_C_SOURCE 200809L

#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "whitted.h"

#define SPD_MAX_SIZE 8192u

static void usage(FILE *f, const char *program, const char *about)
{
    fprintf(f,
            "%s\n\n"
            "usage: %s SCENE.nff [--accel NAME] [--size N] [--threads T] [--depth D]\n"
            "       %*s [--epsilon REL] [-o IMAGE.ppm] [--json FILE]\n\n"
            "  --accel NAME   the accelerator, e.g. grid or \"grid:resolution=2\"\n"
            "  --size N       image side: (N+1) x (N+1) corner eye rays (default 512, at most %u)\n"
            "  --threads T    tracing threads (default: the online processors)\n"
            "  --depth D      maximum depth of the ray tree, the eye ray being 1 (default %d)\n"
            "  --epsilon REL  offset of spawned rays, relative to the scene diagonal (default %g)\n"
            "  -o IMAGE.ppm   write the image as binary PPM (P6)\n"
            "  --json FILE    write the report and the ray statistics as JSON\n",
            about, program, (int)strlen(program), "", SPD_MAX_SIZE, SPD_MAX_DEPTH, SPD_EPSILON);
}

static int bad(const char *program, const char *what, const char *value, const char *why)
{
    fprintf(stderr, "%s: %s '%s': %s (try --help)\n", program, what, value, why);
    return 2;
}

static int parse_unsigned(const char *s, unsigned lo, unsigned hi, unsigned *out)
{
    char *end;
    unsigned long v;
    if (!(s[0] >= '0' && s[0] <= '9'))
        return 0;
    errno = 0;
    v = strtoul(s, &end, 10);
    if (*end != '\0' || errno != 0 || v < lo || v > hi)
        return 0;
    *out = (unsigned)v;
    return 1;
}

int spd_parse_args(int argc, char **argv, const char *program, const char *about, spd_options *opts)
{
    int i;
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    char range[64];
    memset(opts, 0, sizeof *opts);
    opts->size = 512;
    opts->threads = cores > 0 ? (unsigned)cores : 1;
    opts->depth = SPD_MAX_DEPTH;
    opts->epsilon = SPD_EPSILON;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *value = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            usage(stdout, program, about);
            return -1;
        }
        if (a[0] != '-' || strcmp(a, "-") == 0) {
            if (opts->scene)
                return bad(program, "unexpected argument", a, "only one scene is traced");
            opts->scene = a;
            continue;
        }
        if (strcmp(a, "--accel") && strcmp(a, "--size") && strcmp(a, "--threads") && strcmp(a, "--depth") &&
            strcmp(a, "--epsilon") && strcmp(a, "-o") && strcmp(a, "--output") && strcmp(a, "--json"))
            return bad(program, "unknown option", a, "see the usage");
        if (!value)
            return bad(program, "option", a, "a value must follow it");
        i++;
        if (strcmp(a, "--accel") == 0) {
            opts->accel = value;
        } else if (strcmp(a, "--size") == 0) {
            snprintf(range, sizeof range, "expected a whole number from 1 to %u", SPD_MAX_SIZE);
            if (!parse_unsigned(value, 1, SPD_MAX_SIZE, &opts->size))
                return bad(program, "--size", value, range);
        } else if (strcmp(a, "--threads") == 0) {
            if (!parse_unsigned(value, 1, 4096, &opts->threads))
                return bad(program, "--threads", value, "expected a whole number from 1 to 4096");
        } else if (strcmp(a, "--depth") == 0) {
            if (!parse_unsigned(value, 1, 64, &opts->depth))
                return bad(program, "--depth", value, "expected a whole number from 1 to 64");
        } else if (strcmp(a, "--epsilon") == 0) {
            char *end;
            opts->epsilon = strtod(value, &end);
            if (*end != '\0' || end == value || !(opts->epsilon >= 0.0 && opts->epsilon < 1.0))
                return bad(program, "--epsilon", value, "expected a number in [0, 1)");
        } else if (strcmp(a, "--json") == 0) {
            opts->json = value;
        } else {
            opts->output = value;
        }
    }
    if (!opts->scene) {
        fprintf(stderr, "%s: no scene given\n\n", program);
        usage(stderr, program, about);
        return 2;
    }
    return 0;
}
