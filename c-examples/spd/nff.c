/*
 * nff.c: the NFF reader. It works on tokens, not lines (the SPD writes a
 * cone's eight numbers on its `c` line, the format description puts them
 * on two more lines; both read). `#` starts a comment to the end of the
 * line. Every error names the 1-based line, what was expected and what
 * was found, like the library's own reader, and no input makes it crash.
 */
#include "nff.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const nff_material NFF_DEFAULT_MATERIAL = {{1.0, 1.0, 1.0}, 1.0, 0.0, 100000.0, 0.0, 1.0};

typedef struct {
    char *src; /* NUL-terminated copy of the text; tokens are cut in place */
    size_t len, pos;
    size_t line;      /* line of the next unread byte */
    size_t last_line; /* line of the last token read (for end-of-file errors) */
} lexer;

typedef struct {
    char *text; /* NUL-terminated by the lexer while it is being looked at */
    size_t len;
    size_t line;
} token;

typedef struct {
    lexer lex;
    nff_scene *scene;
    size_t cap_lights, cap_materials, cap_objects, cap_verts, cap_normals;
    int pending; /* an `f` was read that no object has used yet */
    nff_material pending_material;
    int have_current;
    size_t current; /* the material in use */
    char *err;
    size_t err_size;
} parser;

static int is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

static int next_token(lexer *lx, token *tok)
{
    size_t i = lx->pos, start;
    for (;;) {
        if (i >= lx->len) {
            lx->pos = i;
            return 0;
        }
        if (lx->src[i] == '\n') {
            lx->line++;
            i++;
        } else if (is_blank(lx->src[i])) {
            i++;
        } else if (lx->src[i] == '#') {
            while (i < lx->len && lx->src[i] != '\n')
                i++;
        } else {
            break;
        }
    }
    start = i;
    while (i < lx->len && !is_blank(lx->src[i]) && lx->src[i] != '#' && lx->src[i] != '\0')
        i++;
    if (i == start) /* a NUL byte: a token of its own, never a valid one */
        i++;
    lx->pos = i;
    lx->last_line = lx->line;
    tok->text = lx->src + start;
    tok->len = i - start;
    tok->line = lx->line;
    return 1;
}

static int peek_token(lexer *lx, token *tok)
{
    lexer saved = *lx;
    int r = next_token(lx, tok);
    *lx = saved;
    return r;
}

/* The token as an error message shows it: at most 40 characters. */
static void show(const token *tok, char *out, size_t size)
{
    size_t n = tok->len > 40 ? 40 : tok->len, i;
    for (i = 0; i < n && i + 4 < size; i++)
        out[i] = tok->text[i] == '\0' ? '?' : tok->text[i];
    if (tok->len > 40 && i + 4 < size) {
        memcpy(out + i, "...", 3);
        i += 3;
    }
    out[i] = '\0';
}

static int fail(parser *ps, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(ps->err, ps->err_size, fmt, ap);
    va_end(ap);
    return 0;
}

static int fail_found(parser *ps, const token *tok, const char *expected)
{
    char found[48];
    show(tok, found, sizeof found);
    return fail(ps, "line %lu: expected %s, found '%s'", (unsigned long)tok->line, expected, found);
}

static int fail_eof(parser *ps, const char *entity, const char *expected)
{
    return fail(ps, "line %lu: unexpected end of file in %s (expected %s)", (unsigned long)ps->lex.last_line,
                entity, expected);
}

/* Parses the whole token as a decimal number (hexadecimal is not NFF). */
static int to_double(const token *tok, double *out)
{
    char saved, *end;
    size_t i;
    int ok;
    for (i = 0; i < tok->len; i++)
        if (tok->text[i] == 'x' || tok->text[i] == 'X' || tok->text[i] == '\0')
            return 0;
    saved = tok->text[tok->len];
    tok->text[tok->len] = '\0';
    errno = 0;
    *out = strtod(tok->text, &end);
    /* ERANGE on underflow still gives the nearest double, as Rust's parser
       does; overflow gives an infinity, rejected by the caller */
    ok = end == tok->text + tok->len && tok->len > 0;
    tok->text[tok->len] = saved;
    return ok;
}

static int num(parser *ps, const char *entity, const char *what, double *out)
{
    token tok;
    char expected[128];
    if (!next_token(&ps->lex, &tok))
        return fail_eof(ps, entity, what);
    if (!to_double(&tok, out)) {
        snprintf(expected, sizeof expected, "a number for %s", what);
        return fail_found(ps, &tok, expected);
    }
    if (!isfinite(*out)) {
        snprintf(expected, sizeof expected, "a finite number for %s", what);
        return fail_found(ps, &tok, expected);
    }
    return 1;
}

static int p3(parser *ps, const char *entity, const char *what, double out[3])
{
    return num(ps, entity, what, &out[0]) && num(ps, entity, what, &out[1]) && num(ps, entity, what, &out[2]);
}

static int grow(void **p, size_t *cap, size_t need, size_t elem)
{
    size_t n;
    void *q;
    if (need <= *cap)
        return 1;
    n = *cap ? *cap : 16;
    while (n < need) {
        if (n > ((size_t)-1) / 2 / elem)
            return 0;
        n *= 2;
    }
    q = realloc(*p, n * elem);
    if (!q)
        return 0;
    *p = q;
    *cap = n;
    return 1;
}

static int out_of_memory(parser *ps) { return fail(ps, "line %lu: out of memory", (unsigned long)ps->lex.line); }

/* Adds an object with the surface in use (the last `f`, else the default). */
static int push_object(parser *ps, const nff_object *obj)
{
    nff_scene *s = ps->scene;
    if (ps->pending || !ps->have_current) {
        if (!grow((void **)&s->materials, &ps->cap_materials, s->n_materials + 1, sizeof *s->materials))
            return out_of_memory(ps);
        s->materials[s->n_materials] = ps->pending ? ps->pending_material : NFF_DEFAULT_MATERIAL;
        ps->current = s->n_materials++;
        ps->have_current = 1;
        ps->pending = 0;
    }
    if (!grow((void **)&s->objects, &ps->cap_objects, s->n_objects + 1, sizeof *s->objects))
        return out_of_memory(ps);
    s->objects[s->n_objects] = *obj;
    s->objects[s->n_objects].material = ps->current;
    s->n_objects++;
    s->counts[obj->kind]++;
    return 1;
}

static int keyword(parser *ps, const char *kw)
{
    token tok;
    char expected[64];
    if (!next_token(&ps->lex, &tok)) {
        snprintf(expected, sizeof expected, "'%s'", kw);
        return fail_eof(ps, "view", expected);
    }
    if (tok.len != strlen(kw) || memcmp(tok.text, kw, tok.len) != 0) {
        snprintf(expected, sizeof expected, "'%s' in the view", kw);
        return fail_found(ps, &tok, expected);
    }
    return 1;
}

static int view(parser *ps)
{
    nff_view v;
    int k;
    if (!keyword(ps, "from") || !p3(ps, "view", "the eye position (from)", v.from) || !keyword(ps, "at") ||
        !p3(ps, "view", "the look-at point (at)", v.at) || !keyword(ps, "up") ||
        !p3(ps, "view", "the up vector (up)", v.up) || !keyword(ps, "angle") ||
        !num(ps, "view", "the field of view (angle)", &v.angle) || !keyword(ps, "hither") ||
        !num(ps, "view", "the hither distance", &v.hither) || !keyword(ps, "resolution"))
        return 0;
    for (k = 0; k < 2; k++) {
        token tok;
        char *end, saved;
        unsigned long r;
        int ok;
        if (!next_token(&ps->lex, &tok))
            return fail_eof(ps, "view", "the image resolution");
        saved = tok.text[tok.len];
        tok.text[tok.len] = '\0';
        errno = 0;
        r = strtoul(tok.text, &end, 10);
        ok = tok.text[0] >= '0' && tok.text[0] <= '9' && end == tok.text + tok.len && errno == 0 &&
             r <= 0xFFFFFFFFul;
        tok.text[tok.len] = saved;
        if (!ok)
            return fail_found(ps, &tok, "a whole non-negative number for the image resolution");
        v.resolution[k] = (unsigned)r;
    }
    ps->scene->view = v;
    ps->scene->has_view = 1;
    return 1;
}

static int light(parser *ps)
{
    nff_scene *s = ps->scene;
    double pos[3], colour[3], x;
    token tok;
    if (!p3(ps, "light", "the light position", pos))
        return 0;
    /* the colour is optional: it is there when a number follows */
    if (peek_token(&ps->lex, &tok) && to_double(&tok, &x) && !p3(ps, "light", "the light colour", colour))
        return 0;
    if (!grow((void **)&s->lights, &ps->cap_lights, s->n_lights + 1, sizeof *s->lights))
        return out_of_memory(ps);
    memcpy(s->lights[s->n_lights++], pos, sizeof pos);
    return 1;
}

/* The vertex count of `p` or `pp`: a whole number, at least 3. */
static int vertex_count(parser *ps, const char *entity, size_t entity_line, size_t *out)
{
    token tok;
    char expected[96], *end, saved;
    long long n;
    double x;
    int whole;
    if (!next_token(&ps->lex, &tok)) {
        ps->lex.last_line = entity_line;
        return fail_eof(ps, entity, "the vertex count");
    }
    saved = tok.text[tok.len];
    tok.text[tok.len] = '\0';
    errno = 0;
    n = strtoll(tok.text, &end, 10);
    whole = end == tok.text + tok.len && tok.len > 0 && errno == 0;
    tok.text[tok.len] = saved;
    if (!whole) {
        if (to_double(&tok, &x) && isfinite(x) && x == floor(x)) {
            if (x < 0) {
                char found[48];
                show(&tok, found, sizeof found);
                return fail(ps, "line %lu: negative vertex count %s for the %s", (unsigned long)tok.line, found,
                            entity);
            }
            snprintf(expected, sizeof expected, "a vertex count for the %s small enough to fit in memory",
                     entity);
        } else if (to_double(&tok, &x)) {
            snprintf(expected, sizeof expected, "a whole number for the %s vertex count", entity);
        } else {
            snprintf(expected, sizeof expected, "a vertex count for the %s", entity);
        }
        return fail_found(ps, &tok, expected);
    }
    if (n < 0)
        return fail(ps, "line %lu: negative vertex count %lld for the %s", (unsigned long)tok.line, n, entity);
    if (n < 3)
        return fail(ps, "line %lu: %s with %lld vertices (at least 3 are needed)", (unsigned long)tok.line, entity,
                    n);
    *out = (size_t)n;
    return 1;
}

static int polygon(parser *ps, nff_kind kind, size_t line)
{
    nff_scene *s = ps->scene;
    const char *entity = kind == NFF_PATCH ? "patch" : "polygon";
    nff_object obj;
    size_t n = 0, k;
    if (!vertex_count(ps, entity, line, &n))
        return 0;
    memset(&obj, 0, sizeof obj);
    obj.kind = kind;
    obj.first_vertex = s->n_verts;
    obj.n_vertices = n;
    /* vertices are added as they are read, so a huge count that the text
       cannot back allocates nothing in advance */
    for (k = 0; k < n; k++) {
        double v[3], nv[3] = {0, 0, 0};
        const char *what = kind == NFF_PATCH ? "a patch vertex" : "a polygon vertex";
        char missing[48];
        int ok = p3(ps, entity, what, v) && (kind != NFF_PATCH || p3(ps, entity, "a patch vertex normal", nv));
        if (!ok) {
            if (ps->lex.pos >= ps->lex.len && strstr(ps->err, "unexpected end of file")) {
                if (n - k == 1)
                    snprintf(missing, sizeof missing, "1 more vertex");
                else
                    snprintf(missing, sizeof missing, "%lu more vertices", (unsigned long)(n - k));
                fail_eof(ps, entity, missing);
            }
            s->n_verts = obj.first_vertex;
            return 0;
        }
        if (!grow((void **)&s->verts, &ps->cap_verts, s->n_verts + 1, sizeof *s->verts) ||
            !grow((void **)&s->normals, &ps->cap_normals, s->n_verts + 1, sizeof *s->normals)) {
            s->n_verts = obj.first_vertex;
            return out_of_memory(ps);
        }
        memcpy(s->verts[s->n_verts], v, sizeof v);
        memcpy(s->normals[s->n_verts], nv, sizeof nv);
        s->n_verts++;
    }
    return push_object(ps, &obj);
}

static int run(parser *ps)
{
    static const char *const surface[8] = {
        "the surface colour (red)", "the surface colour (green)", "the surface colour (blue)",
        "the diffuse weight Kd",    "the specular weight Ks",     "the Phong exponent",
        "the transmittance",        "the index of refraction",
    };
    nff_scene *s = ps->scene;
    token tok;
    while (next_token(&ps->lex, &tok)) {
        nff_object obj;
        memset(&obj, 0, sizeof obj);
#define IS(kw) (tok.len == sizeof(kw) - 1 && memcmp(tok.text, kw, tok.len) == 0)
        if (IS("b")) {
            if (!p3(ps, "background", "the background colour", s->background))
                return 0;
        } else if (IS("v")) {
            if (!view(ps))
                return 0;
        } else if (IS("l")) {
            if (!light(ps))
                return 0;
        } else if (IS("f")) {
            double a[8];
            int k;
            for (k = 0; k < 8; k++)
                if (!num(ps, "surface", surface[k], &a[k]))
                    return 0;
            memcpy(ps->pending_material.color, a, 3 * sizeof a[0]);
            ps->pending_material.kd = a[3];
            ps->pending_material.ks = a[4];
            ps->pending_material.shine = a[5];
            ps->pending_material.t = a[6];
            ps->pending_material.ior = a[7];
            ps->pending = 1;
        } else if (IS("s")) {
            obj.kind = NFF_SPHERE;
            if (!p3(ps, "sphere", "the sphere centre", obj.p) || !num(ps, "sphere", "the sphere radius", &obj.p[3]) ||
                !push_object(ps, &obj))
                return 0;
        } else if (IS("c")) {
            obj.kind = NFF_CONE;
            if (!p3(ps, "cone", "the cone base centre", obj.p) ||
                !num(ps, "cone", "the cone base radius", &obj.p[3]) ||
                !p3(ps, "cone", "the cone apex centre", obj.p + 4) ||
                !num(ps, "cone", "the cone apex radius", &obj.p[7]) || !push_object(ps, &obj))
                return 0;
        } else if (IS("p")) {
            if (!polygon(ps, NFF_POLYGON, tok.line))
                return 0;
        } else if (IS("pp")) {
            if (!polygon(ps, NFF_PATCH, tok.line))
                return 0;
        } else {
            char found[48];
            show(&tok, found, sizeof found);
            return fail(ps, "line %lu: unknown entity '%s'", (unsigned long)tok.line, found);
        }
#undef IS
    }
    return 1;
}

int nff_parse(const char *text, size_t len, nff_scene *scene, char *err, size_t err_size)
{
    parser ps;
    int ok;
    memset(scene, 0, sizeof *scene);
    memset(&ps, 0, sizeof ps);
    ps.err = err;
    ps.err_size = err_size;
    if (err_size)
        err[0] = '\0';
    ps.scene = scene;
    /* one byte more, so that any token can be NUL-terminated in place */
    ps.lex.src = malloc(len + 1);
    if (!ps.lex.src) {
        snprintf(err, err_size, "out of memory for %lu bytes of NFF", (unsigned long)len);
        return 0;
    }
    memcpy(ps.lex.src, text, len);
    ps.lex.src[len] = '\0';
    ps.lex.len = len;
    ps.lex.line = ps.lex.last_line = 1;
    ok = run(&ps);
    free(ps.lex.src);
    if (!ok)
        nff_free(scene);
    return ok;
}

int nff_read(const char *path, nff_scene *scene, char *err, size_t err_size)
{
    FILE *f;
    char *buf = NULL;
    size_t len = 0, cap = 0, got;
    int ok;
    memset(scene, 0, sizeof *scene);
    f = fopen(path, "rb");
    if (!f) {
        snprintf(err, err_size, "%s: %s", path, strerror(errno));
        return 0;
    }
    for (;;) {
        if (!grow((void **)&buf, &cap, len + 65536, 1)) {
            snprintf(err, err_size, "%s: out of memory", path);
            free(buf);
            fclose(f);
            return 0;
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0)
            break;
    }
    if (ferror(f)) {
        snprintf(err, err_size, "%s: %s", path, strerror(errno));
        free(buf);
        fclose(f);
        return 0;
    }
    fclose(f);
    ok = nff_parse(buf, len, scene, err, err_size);
    free(buf);
    return ok;
}

void nff_free(nff_scene *scene)
{
    free(scene->lights);
    free(scene->materials);
    free(scene->objects);
    free(scene->verts);
    free(scene->normals);
    memset(scene, 0, sizeof *scene);
}
