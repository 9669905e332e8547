/*
 * cli.h: the command line of the SPD tracers, that of `rayshoot trace`:
 *
 *     PROGRAM SCENE.nff [--accel NAME] [--size N] [--threads T]
 *                       [--depth D] [--epsilon REL] [-o IMAGE.ppm] [--json FILE]
 */
#ifndef SPD_CLI_H
#define SPD_CLI_H

typedef struct {
    const char *scene;
    const char *accel;  /* NULL: the shooter's default */
    unsigned size;      /* image side N; (N + 1)^2 eye rays */
    unsigned threads;   /* default: the online processors */
    unsigned depth;     /* maximum ray-tree depth, the eye ray being 1 */
    double epsilon;     /* spawn offset relative to the scene diagonal */
    const char *output; /* PPM image, or NULL */
    const char *json;   /* JSON report, or NULL */
} spd_options;

/*
 * Parses argv into *opts. Returns 0 to go on, otherwise the exit code:
 * 2 after printing a usage error (naming the bad argument) to stderr,
 * -1 after printing the help to stdout (exit 0).
 */
int spd_parse_args(int argc, char **argv, const char *program, const char *about, spd_options *opts);

#endif
