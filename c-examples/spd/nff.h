/*
 * nff.h: the scene model of an NFF file (Eric Haines's Neutral File
 * Format, the SPD's) and its reader.
 *
 * Values are kept in double, as the SPD generators computed them; they
 * become float only when handed to a ray shooter. Object i is primitive
 * id i of the scene built from it, so hit ids index `objects` directly.
 */
#ifndef SPD_NFF_H
#define SPD_NFF_H

#include <stddef.h>

typedef enum { NFF_SPHERE, NFF_CONE, NFF_POLYGON, NFF_PATCH } nff_kind;

typedef struct {
    double color[3];
    double kd, ks, shine;
    double t;   /* transmittance: the weight of the refracted ray */
    double ior;
} nff_material;

typedef struct {
    double from[3], at[3], up[3];
    double angle; /* full field of view, degrees */
    double hither;
    unsigned resolution[2];
} nff_view;

typedef struct {
    nff_kind kind;
    size_t material; /* index into nff_scene.materials */
    /* sphere: centre (0..2), radius (3); cone: base (0..2), base radius
       (3), apex (4..6), apex radius (7) */
    double p[8];
    /* polygon and patch: vertices first_vertex .. first_vertex + n - 1 of
       nff_scene.verts (and, for a patch, of nff_scene.normals) */
    size_t first_vertex, n_vertices;
} nff_object;

typedef struct {
    double background[3];
    int has_view;
    nff_view view;
    double (*lights)[3];
    size_t n_lights;
    nff_material *materials;
    size_t n_materials;
    nff_object *objects;
    size_t n_objects;
    double (*verts)[3];
    double (*normals)[3]; /* parallel to verts; zero where no normal given */
    size_t n_verts;
    /* objects per kind: s, c, p, pp */
    size_t counts[4];
} nff_scene;

/* The surface of objects that come before any `f`: matte white, opaque. */
extern const nff_material NFF_DEFAULT_MATERIAL;

/*
 * Reads the NFF file at `path` into *scene. On failure returns 0, leaves
 * *scene empty and writes "line N: what was expected, what was found"
 * (or the system's reason the file could not be read) to err.
 */
int nff_read(const char *path, nff_scene *scene, char *err, size_t err_size);

/* Parses NFF text of `len` bytes; as nff_read otherwise. */
int nff_parse(const char *text, size_t len, nff_scene *scene, char *err, size_t err_size);

void nff_free(nff_scene *scene);

#endif
