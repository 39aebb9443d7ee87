/* drape-run: loads a drape-scene/1 file, runs it and reports (docs/scenes.md describes the command).
 * Exit codes: 0 done, 1 usage or I/O error, 2 JSON syntax error, 3 scene error, 4 simulation failure. */
#include "drape/drape.h"
#include "drape/drape_scene.h"
#include "collider_mesh.h"
#include "edge_strain.h"
#include "obj_export.h"
#include "png_writer.h"
#include "render.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define EXIT_DONE 0
#define EXIT_USAGE 1
#define EXIT_SYNTAX 2
#define EXIT_SCENE 3
#define EXIT_SIMULATION 4

#define DEFAULT_SCENE "samples/scenes/flag.json"
#define DEFAULT_MEMORY_LIMIT ((size_t)1 << 30)
#define MAX_SCENE_BYTES ((size_t)64 << 20)
#define PNG_WIDTH 800
#define PNG_HEIGHT 600
/* The contact sheet (--png-sheet): pictures shrunk SHEET_SHRINK times, SHEET_COLUMNS a row at most,
 * SHEET_MAX of them (evenly spaced when the run makes more), SHEET_GAP pixels between them. */
#define SHEET_SHRINK 4
#define SHEET_COLUMNS 8
#define SHEET_MAX 48
#define SHEET_GAP 2
/* The tEXt keyword of the camera every picture of a sequence carries (its text: --camera's value). */
#define CAMERA_KEYWORD "drape-run camera"

static const char usage_text[] =
    "usage: drape-run [SCENE.json] [--iterations N] [--dump FILE] [--energy FILE]\n"
    "                 [--frames DIR] [--png FILE|DIR|PATTERN] [--png-every N] [--png-sheet FILE]\n"
    "                 [--camera EX,EY,EZ,TX,TY,TZ,FOV] [--memory BYTES] [--quiet]\n"
    "  SCENE.json       a drape-scene/1 file (default " DEFAULT_SCENE ")\n"
    "  --iterations N   run N iterations instead of the scene's simulation.iterations\n"
    "  --dump FILE      write the final positions as CSV: k,l,x,y,z\n"
    "  --energy FILE    write CSV iteration,time,kinetic,internal,gravity,total once per frame\n"
    "  --frames DIR     write one Wavefront OBJ per frame into DIR (created if missing)\n"
    "  --png FILE       render the final frame into a PNG picture (framed on that frame)\n"
    "  --png DIR/ or PATTERN (with one %d, e.g. out/frame_%04d.png)\n"
    "                   a picture every --png-every frames (default 1), named by frame number (DIR/frame_%06d.png),\n"
    "                   all from one camera: --camera, else framed on frame 0 (each picture's tEXt chunk\n"
    "                   \"" CAMERA_KEYWORD "\" holds it as --camera's value)\n"
    "  --png-every N    with --png DIR or PATTERN: a picture of frames 0, N, 2N, ...\n"
    "  --png-sheet FILE with --png DIR or PATTERN: also a contact sheet of the pictures (1/4 size, 8 a row, at most 48)\n"
    "  --camera EX,EY,EZ,TX,TY,TZ,FOV[,UX,UY,UZ]\n"
    "                   the pictures' camera: eye, target, vertical field of view in degrees, up (default 0,1,0)\n"
    "  --memory BYTES   cap the world's memory block (default 1073741824); a larger world fails with exit 4\n"
    "  --quiet          no progress bar\n"
    "exit codes: 0 done, 1 usage or I/O error, 2 JSON syntax error, 3 scene error, 4 simulation failure\n";

typedef struct options {
    const char* scene;
    const char* dump;
    const char* energy;
    const char* frames;
    const char* png;
    const char* png_sheet;
    const char* camera_text;
    int64_t png_every;  /* 0: not given */
    int png_sequence;   /* --png names a folder or a pattern: a picture every png_every frames */
    char png_prefix[4096]; /* a sequence's file names: prefix, the frame number (png_digits wide, zero-padded), suffix */
    char png_suffix[256];
    int png_digits;
    int has_camera;
    drape_render_camera camera;
    int64_t iterations; /* -1: the scene's */
    size_t memory_limit;
    int quiet;
} options;

static int parse_count(const char* s, unsigned long long* out) {
    char* end = NULL;
    if (s == NULL || *s < '0' || *s > '9') {
        return 0;
    }
    errno = 0;
    *out = strtoull(s, &end, 10);
    return errno == 0 && *end == '\0';
}

static int usage_error(const char* what, const char* arg) {
    fprintf(stderr, "drape-run: %s%s%s (try drape-run --help)\n", what, arg ? " " : "", arg ? arg : "");
    return EXIT_USAGE;
}

/* --camera EX,EY,EZ,TX,TY,TZ,FOV[,UX,UY,UZ]: 1 if text is that, with the camera filled. */
static int parse_camera(const char* text, drape_render_camera* camera) {
    double v[10];
    int count = 0;
    const char* at = text;
    for (;;) {
        char* end = NULL;
        if (count == 10) {
            return 0;
        }
        errno = 0;
        v[count] = strtod(at, &end);
        if (end == at || errno != 0 || !isfinite(v[count])) {
            return 0;
        }
        count++;
        if (*end == '\0') {
            break;
        }
        if (*end != ',') {
            return 0;
        }
        at = end + 1;
    }
    if (count != 7 && count != 10) {
        return 0;
    }
    for (int i = 0; i < 3; i++) {
        camera->eye[i] = (float)v[i];
        camera->target[i] = (float)v[3 + i];
        camera->up[i] = count == 10 ? (float)v[7 + i] : (i == 1 ? 1.0f : 0.0f);
    }
    camera->vertical_fov_degrees = (float)v[6];
    return v[6] > 0 && v[6] <= 170;
}

/* A sequence's --png: a folder (an existing one, or a name ending in '/'), or a pattern with one
 * integer conversion (%d, %4d, %04d; %% for a percent sign). Fills the name's parts; 0 if neither. */
static int parse_png_sequence(options* o) {
    const char* path = o->png;
    size_t length = strlen(path);
    struct stat info;
    const char* conversion = NULL;
    size_t i;
    size_t out = 0;
    for (i = 0; i < length; i++) {
        if (path[i] != '%') {
            continue;
        }
        if (path[i + 1] == '%') {
            i++;
            continue;
        }
        if (conversion != NULL) {
            return 0;
        }
        conversion = path + i;
    }
    if (conversion == NULL) {
        int is_folder = (length > 0 && path[length - 1] == '/') || (stat(path, &info) == 0 && S_ISDIR(info.st_mode));
        if (!is_folder || length + 20 >= sizeof o->png_prefix) {
            return 0;
        }
        snprintf(o->png_prefix, sizeof o->png_prefix, "%s%sframe_", path, path[length - 1] == '/' ? "" : "/");
        snprintf(o->png_suffix, sizeof o->png_suffix, ".png");
        o->png_digits = 6;
        return 1;
    }
    {
        const char* spec = conversion + 1;
        int digits = 0;
        if (*spec == '0') {
            spec++;
        }
        while (*spec >= '0' && *spec <= '9' && digits < 100) {
            digits = digits * 10 + (*spec++ - '0');
        }
        if (*spec != 'd' || digits > 18 || (size_t)(conversion - path) >= sizeof o->png_prefix ||
            strlen(spec + 1) >= sizeof o->png_suffix) {
            return 0;
        }
        /* The parts as they are written, with %% made %. */
        for (i = 0; path + i < conversion; i++) {
            o->png_prefix[out++] = path[i];
            if (path[i] == '%') {
                i++;
            }
        }
        o->png_prefix[out] = '\0';
        out = 0;
        for (spec++; *spec != '\0'; spec++) {
            o->png_suffix[out++] = *spec;
            if (*spec == '%') {
                spec++;
            }
        }
        o->png_suffix[out] = '\0';
        o->png_digits = conversion[1] == '0' ? digits : 0;
        return 1;
    }
}

/* Returns -1 when the picture options fit together, else the exit code. */
static int check_picture_options(options* o) {
    if (o->camera_text != NULL) {
        if (!parse_camera(o->camera_text, &o->camera)) {
            return usage_error("--camera expects EX,EY,EZ,TX,TY,TZ,FOV[,UX,UY,UZ] (finite numbers, FOV in (0, 170]), got",
                               o->camera_text);
        }
        o->has_camera = 1;
    }
    if (o->png != NULL) {
        o->png_sequence = parse_png_sequence(o);
    }
    if ((o->png_every > 0 || o->png_sheet != NULL) && !o->png_sequence) {
        return usage_error(o->png == NULL ? "--png-every and --png-sheet need --png DIR/ or PATTERN"
                                          : "--png-every and --png-sheet need --png DIR/ or a PATTERN with one %d, got",
                           o->png);
    }
    if (o->png_sequence && o->png_every == 0) {
        o->png_every = 1;
    }
    return -1;
}

/* Returns -1 when the options are fine, else the exit code. */
static int parse_options(int argc, char** argv, options* o) {
    int i;
    memset(o, 0, sizeof *o);
    o->scene = DEFAULT_SCENE;
    o->iterations = -1;
    o->memory_limit = DEFAULT_MEMORY_LIMIT;
    for (i = 1; i < argc; i++) {
        const char* a = argv[i];
        const char** text_value = NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            fputs(usage_text, stdout);
            return EXIT_DONE;
        } else if (strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
            continue;
        } else if (strcmp(a, "--dump") == 0) {
            text_value = &o->dump;
        } else if (strcmp(a, "--energy") == 0) {
            text_value = &o->energy;
        } else if (strcmp(a, "--frames") == 0) {
            text_value = &o->frames;
        } else if (strcmp(a, "--png") == 0) {
            text_value = &o->png;
        } else if (strcmp(a, "--png-sheet") == 0) {
            text_value = &o->png_sheet;
        } else if (strcmp(a, "--camera") == 0) {
            text_value = &o->camera_text;
        } else if (strcmp(a, "--iterations") == 0 || strcmp(a, "--memory") == 0 || strcmp(a, "--png-every") == 0) {
            unsigned long long value = 0;
            if (i + 1 >= argc) {
                return usage_error("missing value after", a);
            }
            if (!parse_count(argv[i + 1], &value) || value > 1000000000000ull) {
                char what[64];
                snprintf(what, sizeof what, "%s expects a non-negative integer, got", a);
                return usage_error(what, argv[i + 1]);
            }
            if (a[2] == 'i') {
                o->iterations = (int64_t)value;
            } else if (a[2] == 'p') {
                if (value == 0) {
                    return usage_error("--png-every expects a positive integer, got", argv[i + 1]);
                }
                o->png_every = (int64_t)value;
            } else {
                o->memory_limit = (size_t)value;
            }
            i++;
            continue;
        } else if (a[0] == '-' && a[1] != '\0') {
            return usage_error("unknown option", a);
        } else {
            if (o->scene != NULL && strcmp(o->scene, DEFAULT_SCENE) != 0) {
                return usage_error("more than one scene file given:", a);
            }
            o->scene = a;
            continue;
        }
        if (i + 1 >= argc) {
            return usage_error("missing value after", a);
        }
        *text_value = argv[++i];
    }
    return check_picture_options(o);
}

/* Reads a whole file; returns NULL (with errno set) on failure. */
static char* read_file(const char* path, size_t* length) {
    FILE* f = fopen(path, "rb");
    char* data = NULL;
    size_t size = 0;
    size_t capacity = 0;
    if (f == NULL) {
        return NULL;
    }
    for (;;) {
        size_t got;
        if (size == capacity) {
            char* bigger;
            /* Room for one byte past the limit: a file of exactly MAX_SCENE_BYTES reads whole and
             * meets its end; only a larger one fills that byte. */
            if (capacity == MAX_SCENE_BYTES + 1) {
                free(data);
                fclose(f);
                errno = EFBIG;
                return NULL;
            }
            capacity = capacity ? capacity * 2 : 65536;
            if (capacity > MAX_SCENE_BYTES + 1) {
                capacity = MAX_SCENE_BYTES + 1;
            }
            bigger = (char*)realloc(data, capacity);
            if (bigger == NULL) {
                free(data);
                fclose(f);
                errno = ENOMEM;
                return NULL;
            }
            data = bigger;
        }
        got = fread(data + size, 1, capacity - size, f);
        size += got;
        if (got == 0) {
            break;
        }
    }
    if (ferror(f)) {
        int saved = errno ? errno : EIO;
        free(data);
        fclose(f);
        errno = saved;
        return NULL;
    }
    fclose(f);
    *length = size;
    return data;
}

static double now_seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

typedef struct run {
    const options* o;
    const drape_scene* scene;
    drape_world* world;
    drape_surface_id surface;
    int32_t m;
    int32_t n;
    drape_real* xyz;
    drape_real* rest;      /* the rest positions, for the strain of the saved frames */
    double max_strain;     /* the largest edge strain over the saved frames */
    FILE* energy;
    int64_t frame;
    int32_t min_substeps; /* substeps of the steps taken, smallest and largest (0 before any step) */
    int32_t max_substeps;
    /* --png DIR or PATTERN: one camera for every picture (set at the first), the buffers, the contact sheet */
    drape_render_options png_options;
    int png_ready;
    char camera_text[320];
    float* png_xyz;
    uint8_t* png_rgb;
    void* png_scratch;
    size_t png_rgb_size, png_scratch_size;
    drape_render_mesh* meshes;
    float* mesh_storage;
    int64_t pictures;      /* written so far */
    uint8_t* sheet;
    int64_t sheet_stride;  /* every sheet_stride-th picture goes on the sheet */
    int32_t sheet_count, sheet_columns, sheet_width, sheet_height;
} run;

static int32_t collider_meshes(const run* r, const float* xyz, drape_render_mesh* meshes, float* storage,
                               float* floor_height, int* has_floor);
static int write_sequence_picture(run* r);
static void format_camera(const drape_render_camera* c, char* text, size_t size);

static int io_error(const char* path, const char* what) {
    fprintf(stderr, "drape-run: %s: %s: %s\n", path, what, strerror(errno));
    return EXIT_USAGE;
}

static int simulation_error(const run* r, const char* what, drape_result result) {
    fprintf(stderr, "%s: simulation failed: %s: %s\n", r->o->scene, what, drape_result_string(result));
    return EXIT_SIMULATION;
}

/* A step failed: point at simulation.time_step, the usual culprit of an explicit blow-up, and say
 * what the step would have needed. */
static int step_error(const run* r, int64_t iteration, drape_result result) {
    char needed[192] = "";
    drape_surface_info info;
    if (result == DRAPE_ERROR_UNSTABLE && drape_surface_get_info(r->world, r->surface, &info) == DRAPE_OK) {
        if (info.needed_substeps > 0) {
            snprintf(needed, sizeof needed, "; the step took %ld substeps, and the stability estimate asks for %ld "
                     "(raise max_substeps or shorten the time step)", (long)info.last_substeps,
                     (long)info.needed_substeps);
        } else {
            snprintf(needed, sizeof needed, "; the step took %ld substeps, and the stability estimate is not finite",
                     (long)info.last_substeps);
        }
    }
    fprintf(stderr, "%s:%ld:%ld: simulation.time_step: simulation failed at iteration %lld: %s%s%s\n", r->o->scene,
            (long)r->scene->time_step_line, (long)r->scene->time_step_column, (long long)iteration,
            drape_result_string(result),
            result == DRAPE_ERROR_UNSTABLE ? " (the time step is too large for the material and grid spacing)" : "",
            needed);
    return EXIT_SIMULATION;
}

static int write_frame(run* r, int64_t iteration) {
    {
        const size_t count = 3 * (size_t)r->m * (size_t)r->n;
        drape_result result = drape_surface_get_positions(r->world, r->surface, r->xyz, count);
        if (result != DRAPE_OK) {
            return simulation_error(r, "positions", result);
        }
        const double strain = drape_sample_edge_strain(r->xyz, r->rest, r->m, r->n, NULL, NULL);
        r->max_strain = strain > r->max_strain ? strain : r->max_strain;
    }
    if (r->energy != NULL) {
        drape_energy e;
        drape_result result = drape_surface_get_energy(r->world, r->surface, &e);
        if (result != DRAPE_OK) {
            return simulation_error(r, "energy", result);
        }
        if (fprintf(r->energy, "%lld,%.9g,%.9g,%.9g,%.9g,%.9g\n", (long long)iteration,
                    (double)iteration * (double)r->scene->time_step, e.kinetic, e.internal, e.gravity,
                    e.kinetic + e.internal + e.gravity) < 0) {
            return io_error(r->o->energy, "cannot write");
        }
    }
    if (r->o->frames != NULL) {
        char path[4096];
        char error[256];
        snprintf(path, sizeof path, "%s/frame_%06lld.obj", r->o->frames, (long long)r->frame);
        if (drape_sample_write_obj(path, r->world, r->surface, error, sizeof error) != 0) {
            fprintf(stderr, "drape-run: %s: %s\n", path, error);
            return EXIT_USAGE;
        }
    }
    if (r->o->png_sequence && r->frame % r->o->png_every == 0) {
        int code = write_sequence_picture(r);
        if (code != EXIT_DONE) {
            return code;
        }
    }
    r->frame++;
    return EXIT_DONE;
}

static int write_dump(const run* r) {
    FILE* f = fopen(r->o->dump, "w");
    int32_t k;
    int32_t l;
    if (f == NULL) {
        return io_error(r->o->dump, "cannot create");
    }
    fputs("k,l,x,y,z\n", f);
    for (l = 0; l < r->n; l++) {
        for (k = 0; k < r->m; k++) {
            const drape_real* p = &r->xyz[3 * ((size_t)k + (size_t)r->m * (size_t)l)];
            fprintf(f, "%ld,%ld,%.9g,%.9g,%.9g\n", (long)k, (long)l, (double)p[0], (double)p[1], (double)p[2]);
        }
    }
    if (ferror(f) != 0) {
        fclose(f);
        return io_error(r->o->dump, "cannot write");
    }
    if (fclose(f) != 0) {
        return io_error(r->o->dump, "cannot write");
    }
    return EXIT_DONE;
}

/* The colliders as grey meshes: horizontal planes become the floor that takes the shadow, other
 * planes a square around the cloth. meshes and storage hold DRAPE_SCENE_MAX_COLLIDERS colliders. */
static int32_t collider_meshes(const run* r, const float* xyz, drape_render_mesh* meshes, float* storage,
                               float* floor_height, int* has_floor) {
    drape_collider_id ids[DRAPE_SCENE_MAX_COLLIDERS];
    size_t count = 0;
    size_t i;
    int32_t mesh_count = 0;
    float low[3] = {0, 0, 0}, high[3] = {0, 0, 0}, focus[3];
    const float* frames[1] = {xyz};
    *has_floor = 0;
    if (r->scene->collider_count == 0 ||
        drape_world_get_colliders(r->world, ids, DRAPE_SCENE_MAX_COLLIDERS, &count) != DRAPE_OK) {
        return 0;
    }
    drape_render_bounds(frames, 1, r->m * r->n, low, high);
    for (i = 0; i < 3; i++) {
        focus[i] = (low[i] + high[i]) / 2;
    }
    for (i = 0; i < count && i < DRAPE_SCENE_MAX_COLLIDERS; i++) {
        drape_collider_def g;
        drape_collider_grid grids[DRAPE_COLLIDER_MESH_GRIDS];
        float* own = storage + i * DRAPE_COLLIDER_MESH_FLOATS;
        int32_t k, made;
        float extent = 3 * fmaxf(high[0] - low[0], fmaxf(high[1] - low[1], high[2] - low[2]));
        if (drape_collider_get_geometry(r->world, ids[i], &g) != DRAPE_OK) {
            continue;
        }
        if (g.shape == DRAPE_COLLIDER_PLANE && g.normal[1] > 0.99f) {
            float y = (float)g.point[1] - ((float)g.normal[0] * (focus[0] - (float)g.point[0]) +
                                           (float)g.normal[2] * (focus[2] - (float)g.point[2])) / (float)g.normal[1];
            if (!*has_floor || y > *floor_height) {
                *floor_height = y;
            }
            *has_floor = 1;
            continue;
        }
        made = drape_collider_mesh(&g, focus, extent, own, grids);
        for (k = 0; k < made; k++) {
            drape_render_mesh* mesh = &meshes[mesh_count++];
            mesh->xyz = grids[k].xyz;
            mesh->m = grids[k].m;
            mesh->n = grids[k].n;
            mesh->color[0] = 0.62f;
            mesh->color[1] = 0.64f;
            mesh->color[2] = 0.68f;
            mesh->frame = g.shape != DRAPE_COLLIDER_PLANE;
        }
    }
    return mesh_count;
}

/* The final frame's picture from --camera (the look and the floor as the framed picture has them). */
static int write_png_from_camera(const run* r, const float* xyz, const drape_render_mesh* meshes, int32_t mesh_count,
                                 const float* floor_height, char* error, size_t error_size) {
    drape_render_options look;
    char text[320];
    int failed = drape_render_scene_options(&look, xyz, r->m, r->n, meshes, mesh_count, floor_height, PNG_WIDTH,
                                            PNG_HEIGHT, error, error_size);
    if (failed) {
        return failed;
    }
    look.camera = r->o->camera;
    format_camera(&look.camera, text, sizeof text);
    return drape_render_png_options(r->o->png, &look, xyz, r->m, r->n, PNG_WIDTH, PNG_HEIGHT, CAMERA_KEYWORD, text,
                                    error, error_size);
}

static int write_png(const run* r) {
    size_t count = 3 * (size_t)r->m * (size_t)r->n;
    float* xyz = (float*)malloc(count * sizeof *xyz);
    char error[256];
    size_t i;
    int failed;
    if (xyz == NULL) {
        fprintf(stderr, "drape-run: %s: out of memory for the picture\n", r->o->png);
        return EXIT_USAGE;
    }
    for (i = 0; i < count; i++) {
        xyz[i] = (float)r->xyz[i];
    }
    if (r->scene->collider_count > 0) {
        size_t colliders = (size_t)r->scene->collider_count;
        drape_render_mesh* meshes = (drape_render_mesh*)malloc(colliders * DRAPE_COLLIDER_MESH_GRIDS * sizeof *meshes);
        float* storage = (float*)malloc(colliders * DRAPE_COLLIDER_MESH_FLOATS * sizeof *storage);
        float floor_height = 0;
        int has_floor = 0;
        int32_t mesh_count;
        if (meshes == NULL || storage == NULL) {
            free(meshes);
            free(storage);
            free(xyz);
            fprintf(stderr, "drape-run: %s: out of memory for the picture\n", r->o->png);
            return EXIT_USAGE;
        }
        mesh_count = collider_meshes(r, xyz, meshes, storage, &floor_height, &has_floor);
        if (r->o->has_camera) {
            failed = write_png_from_camera(r, xyz, meshes, mesh_count, has_floor ? &floor_height : NULL, error,
                                           sizeof error);
        } else {
            failed = drape_render_scene_png(r->o->png, xyz, r->m, r->n, meshes, mesh_count,
                                            has_floor ? &floor_height : NULL, PNG_WIDTH, PNG_HEIGHT, error, sizeof error);
        }
        free(meshes);
        free(storage);
    } else if (r->o->has_camera) {
        failed = write_png_from_camera(r, xyz, NULL, 0, NULL, error, sizeof error);
    } else {
        failed = drape_render_png_file(r->o->png, xyz, r->m, r->n, PNG_WIDTH, PNG_HEIGHT, error, sizeof error);
    }
    free(xyz);
    if (failed) {
        fprintf(stderr, "drape-run: %s: %s\n", r->o->png, error);
        return EXIT_USAGE;
    }
    return EXIT_DONE;
}

static void format_camera(const drape_render_camera* c, char* text, size_t size) {
    snprintf(text, size, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", (double)c->eye[0], (double)c->eye[1],
             (double)c->eye[2], (double)c->target[0], (double)c->target[1], (double)c->target[2],
             (double)c->vertical_fov_degrees, (double)c->up[0], (double)c->up[1], (double)c->up[2]);
}

/* The buffers of a sequence and its contact sheet, sized for frames frames; EXIT_DONE or EXIT_USAGE. */
static int prepare_sequence(run* r, int64_t frames) {
    const options* o = r->o;
    size_t colliders = (size_t)r->scene->collider_count;
    int64_t pictures = frames / o->png_every + 1;
    char folder[4096];
    char* slash;
    /* The folder the pictures go into (the pattern's own, one level), made when missing. */
    snprintf(folder, sizeof folder, "%s", o->png_prefix);
    slash = strrchr(folder, '/');
    if (slash != NULL && slash != folder) {
        *slash = '\0';
        if (mkdir(folder, 0777) != 0 && errno != EEXIST) {
            return io_error(folder, "cannot create the folder");
        }
    }
    r->png_xyz = (float*)malloc(3 * (size_t)r->m * (size_t)r->n * sizeof *r->png_xyz);
    r->png_rgb_size = drape_render_image_bytes(PNG_WIDTH, PNG_HEIGHT);
    r->png_rgb = (uint8_t*)malloc(r->png_rgb_size);
    if (colliders > 0) {
        r->meshes = (drape_render_mesh*)malloc(colliders * DRAPE_COLLIDER_MESH_GRIDS * sizeof *r->meshes);
        r->mesh_storage = (float*)malloc(colliders * DRAPE_COLLIDER_MESH_FLOATS * sizeof *r->mesh_storage);
    }
    if (o->png_sheet != NULL) {
        r->sheet_stride = (pictures + SHEET_MAX - 1) / SHEET_MAX;
        r->sheet_count = (int32_t)((pictures + r->sheet_stride - 1) / r->sheet_stride);
        r->sheet_columns = r->sheet_count < SHEET_COLUMNS ? r->sheet_count : SHEET_COLUMNS;
        r->sheet_width = r->sheet_columns * (PNG_WIDTH / SHEET_SHRINK + SHEET_GAP) + SHEET_GAP;
        r->sheet_height = ((r->sheet_count + r->sheet_columns - 1) / r->sheet_columns) * (PNG_HEIGHT / SHEET_SHRINK + SHEET_GAP) +
                          SHEET_GAP;
        r->sheet = (uint8_t*)malloc(drape_render_image_bytes(r->sheet_width, r->sheet_height));
        if (r->sheet != NULL) {
            memset(r->sheet, 255, drape_render_image_bytes(r->sheet_width, r->sheet_height));
        }
    }
    if (r->png_xyz == NULL || r->png_rgb == NULL || (colliders > 0 && (r->meshes == NULL || r->mesh_storage == NULL)) ||
        (o->png_sheet != NULL && r->sheet == NULL)) {
        fprintf(stderr, "drape-run: %s: out of memory for the pictures\n", o->png);
        return EXIT_USAGE;
    }
    return EXIT_DONE;
}

/* Shrinks the picture in r->png_rgb SHEET_SHRINK times (box filter) into its place on the sheet. */
static void add_to_sheet(run* r, int32_t slot) {
    const int32_t w = PNG_WIDTH / SHEET_SHRINK, h = PNG_HEIGHT / SHEET_SHRINK;
    const int32_t left = SHEET_GAP + (slot % r->sheet_columns) * (w + SHEET_GAP);
    const int32_t top = SHEET_GAP + (slot / r->sheet_columns) * (h + SHEET_GAP);
    int32_t x, y, dx, dy, c;
    for (y = 0; y < h; y++) {
        for (x = 0; x < w; x++) {
            uint8_t* out = r->sheet + 3 * ((size_t)(top + y) * (size_t)r->sheet_width + (size_t)(left + x));
            for (c = 0; c < 3; c++) {
                unsigned sum = 0;
                for (dy = 0; dy < SHEET_SHRINK; dy++) {
                    for (dx = 0; dx < SHEET_SHRINK; dx++) {
                        sum += r->png_rgb[3 * ((size_t)(y * SHEET_SHRINK + dy) * PNG_WIDTH + (size_t)(x * SHEET_SHRINK + dx)) +
                                          (size_t)c];
                    }
                }
                out[c] = (uint8_t)((sum + SHEET_SHRINK * SHEET_SHRINK / 2) / (SHEET_SHRINK * SHEET_SHRINK));
            }
        }
    }
}

/* The picture of the current frame of a sequence, from the camera of the first (or --camera). */
static int write_sequence_picture(run* r) {
    const options* o = r->o;
    const size_t count = 3 * (size_t)r->m * (size_t)r->n;
    char path[4096 + 256 + 32];
    char error[256];
    float floor_height = 0;
    int has_floor = 0;
    int32_t mesh_count = 0;
    size_t i;
    drape_result result = drape_surface_get_positions(r->world, r->surface, r->xyz, count);
    if (result != DRAPE_OK) {
        return simulation_error(r, "positions", result);
    }
    for (i = 0; i < count; i++) {
        r->png_xyz[i] = (float)r->xyz[i];
    }
    if (r->meshes != NULL) {
        mesh_count = collider_meshes(r, r->png_xyz, r->meshes, r->mesh_storage, &floor_height, &has_floor);
    }
    if (!r->png_ready) {
        if (drape_render_scene_options(&r->png_options, r->png_xyz, r->m, r->n, r->meshes, mesh_count,
                                       has_floor ? &floor_height : NULL, PNG_WIDTH, PNG_HEIGHT, error, sizeof error) != 0) {
            fprintf(stderr, "drape-run: %s: %s\n", o->png, error);
            return EXIT_USAGE;
        }
        if (o->has_camera) {
            r->png_options.camera = o->camera;
        }
        format_camera(&r->png_options.camera, r->camera_text, sizeof r->camera_text);
        r->png_scratch_size = drape_render_scratch_bytes(&r->png_options, PNG_WIDTH, PNG_HEIGHT);
        r->png_scratch = malloc(r->png_scratch_size);
        if (r->png_scratch == NULL) {
            fprintf(stderr, "drape-run: %s: out of memory for the pictures\n", o->png);
            return EXIT_USAGE;
        }
        r->png_ready = 1;
    }
    r->png_options.meshes = r->meshes;
    r->png_options.mesh_count = mesh_count;
    snprintf(path, sizeof path, "%s%0*lld%s", o->png_prefix, o->png_digits, (long long)r->frame, o->png_suffix);
    if (drape_render_rgb(&r->png_options, r->png_xyz, r->m, r->n, PNG_WIDTH, PNG_HEIGHT, r->png_rgb, r->png_rgb_size,
                         r->png_scratch, r->png_scratch_size, error, sizeof error) != 0 ||
        drape_png_write_rgb_text(path, r->png_rgb, PNG_WIDTH, PNG_HEIGHT, DRAPE_PNG_COMPRESSED, CAMERA_KEYWORD,
                                 r->camera_text, error, sizeof error) != 0) {
        fprintf(stderr, "drape-run: %s: %s\n", path, error);
        return EXIT_USAGE;
    }
    if (r->sheet != NULL && r->pictures % r->sheet_stride == 0 && r->pictures / r->sheet_stride < r->sheet_count) {
        add_to_sheet(r, (int32_t)(r->pictures / r->sheet_stride));
    }
    r->pictures++;
    return EXIT_DONE;
}

static int write_sheet(const run* r) {
    char error[256];
    if (drape_png_write_rgb_text(r->o->png_sheet, r->sheet, r->sheet_width, r->sheet_height, DRAPE_PNG_COMPRESSED,
                                 CAMERA_KEYWORD, r->camera_text, error, sizeof error) != 0) {
        fprintf(stderr, "drape-run: %s: %s\n", r->o->png_sheet, error);
        return EXIT_USAGE;
    }
    return EXIT_DONE;
}

static void show_progress(int64_t done, int64_t total) {
    enum { WIDTH = 40 };
    char bar[WIDTH + 1];
    int filled = total > 0 ? (int)(done * WIDTH / total) : WIDTH;
    int i;
    for (i = 0; i < WIDTH; i++) {
        bar[i] = i < filled ? '#' : '.';
    }
    bar[WIDTH] = '\0';
    fprintf(stderr, "\r[%s] %3d%% %lld/%lld", bar, total > 0 ? (int)(done * 100 / total) : 100, (long long)done,
            (long long)total);
    fflush(stderr);
}

static int simulate(run* r, double* seconds) {
    const int64_t iterations = r->o->iterations >= 0 ? r->o->iterations : r->scene->iterations;
    const int progress = !r->o->quiet && isatty(STDERR_FILENO);
    const int64_t progress_every = iterations / 100 > 0 ? iterations / 100 : 1;
    int64_t i;
    int code;
    *seconds = 0.0;
    code = write_frame(r, 0);
    for (i = 1; i <= iterations && code == EXIT_DONE; i++) {
        double start = now_seconds();
        drape_result result = DRAPE_OK;
        drape_surface_info info;
        /* Colliders with a "motion" take the pose of the time this step ends at. */
        if (r->scene->collider_count > 0 &&
            drape_scene_move_colliders(r->scene, r->world, (double)i * (double)r->scene->time_step) != DRAPE_SCENE_OK) {
            result = DRAPE_ERROR_INVALID_ARGUMENT;
        }
        if (result == DRAPE_OK && r->scene->moving_pin_count > 0) {
            /* The pins' "motion" where it is at the end of this step. */
            drape_scene_error error;
            if (drape_scene_apply_motion(r->scene, r->world, r->surface, (double)i * (double)r->scene->time_step,
                                         &error) != DRAPE_SCENE_OK) {
                result = (drape_result)error.core_result;
            }
        }
        if (result == DRAPE_OK) {
            result = drape_world_step(r->world, r->scene->time_step);
        }
        *seconds += now_seconds() - start;
        if (result != DRAPE_OK) {
            code = step_error(r, i, result);
            break;
        }
        if (drape_surface_get_info(r->world, r->surface, &info) == DRAPE_OK && info.asleep == 0) {
            if (r->min_substeps == 0 || info.last_substeps < r->min_substeps) {
                r->min_substeps = info.last_substeps;
            }
            if (info.last_substeps > r->max_substeps) {
                r->max_substeps = info.last_substeps;
            }
        }
        if (i % r->scene->frame_every == 0) {
            code = write_frame(r, i);
        }
        if (progress && (i % progress_every == 0 || i == iterations)) {
            show_progress(i, iterations);
        }
    }
    if (progress) {
        fputs("\r\033[K", stderr);
    }
    return code;
}

static int report_scene_error(const char* file, const drape_scene_error* error, int code) {
    char line[1024];
    drape_scene_format_error(error, file, line, sizeof line);
    fprintf(stderr, "%s\n", line);
    return code;
}

/* Every problem the loader found, one line each as compilers print them, in file order. */
static int report_scene_errors(const char* file, const drape_scene_error* errors, int32_t count, int code) {
    int32_t i;
    int32_t shown = count < DRAPE_SCENE_MAX_ERRORS ? count : DRAPE_SCENE_MAX_ERRORS;
    for (i = 0; i < shown; i++) {
        report_scene_error(file, &errors[i], code);
    }
    if (count > shown) {
        fprintf(stderr, "%s: %ld more errors not shown (drape-run lists the first %d)\n", file, (long)(count - shown),
                DRAPE_SCENE_MAX_ERRORS);
    }
    return code;
}

static int run_scene(const options* o) {
    run r;
    drape_scene scene;
    drape_scene_error error;
    drape_scene_error errors[DRAPE_SCENE_MAX_ERRORS];
    int32_t error_count = 1;
    drape_scene_result sr;
    drape_result result;
    drape_surface_info info;
    size_t length = 0;
    size_t workspace_bytes = 0;
    size_t needed;
    size_t block_bytes;
    void* workspace = NULL;
    void* block = NULL;
    char* text;
    double seconds = 0.0;
    int64_t iterations;
    int code = EXIT_DONE;

    memset(&r, 0, sizeof r);
    r.o = o;
    r.scene = &scene;
    text = read_file(o->scene, &length);
    if (text == NULL) {
        return io_error(o->scene, errno == EFBIG ? "cannot read (larger than 64 MiB)" : "cannot read");
    }
    sr = drape_scene_workspace_size(text, length, &workspace_bytes, &error);
    if (sr == DRAPE_SCENE_OK) {
        workspace = malloc(workspace_bytes > 0 ? workspace_bytes : 1);
        if (workspace == NULL) {
            free(text);
            fprintf(stderr, "drape-run: %s: out of memory for the scene's workspace\n", o->scene);
            return EXIT_USAGE;
        }
        sr = drape_scene_parse_all_errors(text, length, workspace, workspace_bytes, &scene, errors,
                                          DRAPE_SCENE_MAX_ERRORS, &error_count);
    } else {
        errors[0] = error;
    }
    free(text);
    if (sr != DRAPE_SCENE_OK) {
        free(workspace);
        return report_scene_errors(o->scene, errors, error_count, sr == DRAPE_SCENE_ERROR_SYNTAX ? EXIT_SYNTAX : EXIT_SCENE);
    }
    needed = drape_world_memory_size(&scene.world_def);
    block_bytes = needed < o->memory_limit ? needed : o->memory_limit;
    if (posix_memalign(&block, DRAPE_MEMORY_ALIGNMENT, block_bytes > 0 ? block_bytes : 1) != 0) {
        free(workspace);
        fprintf(stderr, "%s: simulation failed: cannot allocate %lu bytes for the world\n", o->scene,
                (unsigned long)block_bytes);
        return EXIT_SIMULATION;
    }
    /* The workspace outlives the build: the pins' motion keys stay there. */
    sr = drape_scene_build(&scene, block, block_bytes, &r.world, &r.surface, &error);
    if (sr != DRAPE_SCENE_OK) {
        free(workspace);
        free(block);
        if (sr == DRAPE_SCENE_ERROR_OUT_OF_MEMORY && needed > o->memory_limit) {
            snprintf(error.message + strlen(error.message), sizeof error.message - strlen(error.message),
                     " (--memory %lu)", (unsigned long)o->memory_limit);
        }
        return report_scene_error(o->scene, &error, sr == DRAPE_SCENE_ERROR_OUT_OF_MEMORY ? EXIT_SIMULATION : EXIT_SCENE);
    }
    result = drape_surface_get_info(r.world, r.surface, &info);
    if (result != DRAPE_OK) {
        code = simulation_error(&r, "surface info", result);
    }
    r.m = info.resolution[0];
    r.n = info.resolution[1];
    if (code == EXIT_DONE) {
        r.xyz = (drape_real*)malloc(3 * (size_t)info.node_count * sizeof *r.xyz);
        r.rest = (drape_real*)malloc(3 * (size_t)info.node_count * sizeof *r.rest);
        if (r.xyz == NULL || r.rest == NULL ||
            drape_surface_get_rest_positions(r.world, r.surface, r.rest, 3 * (size_t)info.node_count) != DRAPE_OK) {
            fprintf(stderr, "%s: simulation failed: out of memory for the positions\n", o->scene);
            code = EXIT_SIMULATION;
        }
    }
    if (code == EXIT_DONE && o->frames != NULL && mkdir(o->frames, 0777) != 0 && errno != EEXIST) {
        code = io_error(o->frames, "cannot create the folder");
    }
    if (code == EXIT_DONE && o->energy != NULL) {
        r.energy = fopen(o->energy, "w");
        if (r.energy == NULL) {
            code = io_error(o->energy, "cannot create");
        } else {
            fputs("iteration,time,kinetic,internal,gravity,total\n", r.energy);
        }
    }
    if (code == EXIT_DONE && o->png_sequence) {
        int64_t run_iterations = o->iterations >= 0 ? o->iterations : scene.iterations;
        code = prepare_sequence(&r, run_iterations / scene.frame_every);
    }
    if (code == EXIT_DONE) {
        code = simulate(&r, &seconds);
    }
    if (code == EXIT_DONE && r.sheet != NULL) {
        code = write_sheet(&r);
    }
    if (r.energy != NULL) {
        if (fclose(r.energy) != 0 && code == EXIT_DONE) {
            code = io_error(o->energy, "cannot write");
        }
    }
    if (code == EXIT_DONE) {
        result = drape_surface_get_positions(r.world, r.surface, r.xyz, 3 * (size_t)info.node_count);
        if (result != DRAPE_OK) {
            code = simulation_error(&r, "positions", result);
        }
    }
    if (code == EXIT_DONE && o->dump != NULL) {
        code = write_dump(&r);
    }
    if (code == EXIT_DONE && o->png != NULL && !o->png_sequence) {
        code = write_png(&r);
    }
    iterations = o->iterations >= 0 ? o->iterations : scene.iterations;
    if (code == EXIT_DONE) {
        /* DESIGN.md section 8: the substeps and the solver's figures, when they exist, after the fields of section 5. */
        printf("vertices=%ld iterations=%lld T=%.3f s t=%.3g s/iteration", (long)info.node_count,
               (long long)iterations, seconds, iterations > 0 ? seconds / (double)iterations : 0.0);
        if (r.max_substeps > 0) {
            printf(" substeps=%ld..%ld", (long)r.min_substeps, (long)r.max_substeps);
        }
        if (drape_surface_get_info(r.world, r.surface, &info) == DRAPE_OK && info.solver_iterations_total > 0) {
            printf(" solver_iterations=%lld", (long long)info.solver_iterations_total);
        }
        /* DESIGN.md section 9: the strain of the saved frames, and the steps that went wrong, when any did. */
        printf(" max_strain=%.4g", r.max_strain);
        if (info.unconverged_steps > 0) printf(" unconverged=%ld", (long)info.unconverged_steps);
        if (info.energy_limited_steps > 0) printf(" limited=%ld", (long)info.energy_limited_steps);
        if (info.overstretched_steps > 0) printf(" overstretched=%ld", (long)info.overstretched_steps);
        if (info.inside_steps > 0) printf(" inside=%ld", (long)info.inside_steps);
        if (info.rejected_steps > 0) printf(" rejected=%ld", (long)info.rejected_steps);
        if (info.failed_steps > 0) printf(" failed=%ld", (long)info.failed_steps);
        printf("\n");
    }
    drape_world_destroy(r.world);
    free(workspace);
    free(r.xyz);
    free(r.rest);
    free(r.png_xyz);
    free(r.png_rgb);
    free(r.png_scratch);
    free(r.meshes);
    free(r.mesh_storage);
    free(r.sheet);
    free(block);
    return code;
}

int main(int argc, char** argv) {
    options o;
    int code = parse_options(argc, argv, &o);
    if (code >= 0) {
        return code;
    }
    return run_scene(&o);
}
