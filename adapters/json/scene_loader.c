/* drape scene loader: validates a drape-scene/1 text (docs/scenes.md) into core defs and constraint
 * items kept in the caller's workspace, then builds the world through the public API. A scene
 * error does not stop the reading: each read_* function records what is wrong (key path, line
 * and column of the value at fault) and returns whether its output is usable, and checks that
 * depend on an unusable value (node indices on a bad resolution, the spacing on a bad size) are
 * left out, so that one mistake gives one message. Only a JSON syntax error (no tree to read)
 * and a full workspace stop at once. */
#include "drape/drape_scene.h"
#include "drape/drape_json.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef DRAPE_DOUBLE
#define REAL_MAX DBL_MAX
#else
#define REAL_MAX ((double)FLT_MAX)
#endif

#define MAX_SIDE 65536             /* the core's limit on nodes along one side */
#define MAX_RECORDS (1L << 24)     /* the core's limit on nodes and on constraint records */
#define MAX_ITERATION 1000000000000.0
#define NO_LIMIT (-1)

enum { ITEM_PIN, ITEM_FORCE };
enum { SET_NODE, SET_ROW, SET_COLUMN };

/* A "motion" of a pin or a collider: its keyframes keys[first .. first + count) and its pivot. */
typedef struct motion {
    int32_t first;
    int32_t count;    /* 0: it does not move */
    int32_t turns;    /* 1 if a key's rotation is not the identity */
    double pivot[3];  /* the point the rotation turns about */
} motion;

/* One entry of a pin's or force's "nodes" list, resolved against the grid. */
typedef struct item {
    int64_t from;
    int64_t until;
    int32_t kind;
    int32_t set;
    int32_t k; /* the node's k, or the column's k */
    int32_t l; /* the node's l, or the row's l */
    int32_t has_target;
    drape_real vector[3]; /* the pin's target or the force */
    motion motion;        /* a moving pin's "motion" */
} item;

/* One keyframe of a "motion" (of a pin or a collider): the offset and the rotation (a unit
 * quaternion x, y, z, w) at a time (seconds). */
typedef struct motion_key {
    double time;
    double offset[3];
    double rotation[4];
} motion_key;

/* One collider of environment.colliders: the core's def and its motion keys, if any. */
typedef struct scene_collider {
    drape_collider_def def;
    motion motion; /* count 0: static */
} scene_collider;

typedef struct loader {
    const char* text;
    const drape_json_token* tokens;
    item* items;
    int32_t item_capacity;
    int32_t item_count;
    scene_collider* colliders;
    int32_t collider_capacity;
    int32_t collider_count;
    motion_key* keys;       /* the motion keyframes of pins and colliders */
    int32_t key_capacity;
    int32_t key_count;
    int32_t moving_pins;    /* pin records that have motion keys */
    int64_t records[2]; /* pin and force records after expansion */
    int32_t m;
    int32_t n;
    drape_scene* scene;
    drape_scene_error* errors; /* errors[0..error_capacity) receive the first problems found */
    int32_t error_capacity;
    int32_t error_count;       /* problems found, including those past error_capacity */
    drape_scene_result fatal;  /* set by a problem that stops the reading (not a scene error) */
    int32_t grid_known;        /* surface.resolution is valid (or absent), so m and n are */
    char path[128];
    size_t path_length;
} loader;

/* ---- errors and key paths ---- */

static void clear_error(drape_scene_error* error) {
    if (error != NULL) {
        memset(error, 0, sizeof *error);
    }
}

static void set_path_text(loader* L, const char* s) {
    size_t room = sizeof L->path - 1 - L->path_length;
    size_t n = strlen(s);
    if (n > room) {
        n = room;
    }
    memcpy(L->path + L->path_length, s, n);
    L->path_length += n;
    L->path[L->path_length] = '\0';
}

static size_t push_key(loader* L, const char* key) {
    size_t mark = L->path_length;
    if (L->path_length > 0) {
        set_path_text(L, ".");
    }
    set_path_text(L, key);
    return mark;
}

static size_t push_index(loader* L, int32_t index) {
    char part[24];
    size_t mark = L->path_length;
    snprintf(part, sizeof part, "[%ld]", (long)index);
    set_path_text(L, part);
    return mark;
}

static void pop(loader* L, size_t mark) {
    L->path_length = mark;
    L->path[mark] = '\0';
}

/* Records a problem at the current key path and returns result; reading goes on unless result
 * is something other than a scene error. */
static drape_scene_result fail_at(loader* L, drape_scene_result result, int32_t line, int32_t column,
                                  const char* format, ...) {
    if (result != DRAPE_SCENE_ERROR_SCENE && L->fatal == DRAPE_SCENE_OK) {
        L->fatal = result;
    }
    if (L->error_count < L->error_capacity) {
        drape_scene_error* error = &L->errors[L->error_count];
        va_list args;
        memset(error, 0, sizeof *error);
        error->result = result;
        error->line = line;
        error->column = column;
        memcpy(error->path, L->path, L->path_length + 1);
        if (L->path_length == 0) {
            snprintf(error->path, sizeof error->path, "(root)");
        }
        va_start(args, format);
        vsnprintf(error->message, sizeof error->message, format, args);
        va_end(args);
    }
    L->error_count++;
    return result;
}

#define FAIL(L, token, ...) \
    fail_at((L), DRAPE_SCENE_ERROR_SCENE, (L)->tokens[token].line, (L)->tokens[token].column, __VA_ARGS__)

/* Copies at most max bytes of s into out, cut at a UTF-8 character boundary, with "..." if cut. */
static void copy_clipped(char* out, size_t capacity, const char* s, size_t length, size_t max) {
    size_t n = length;
    int clipped = 0;
    if (n > max) {
        n = max;
        while (n > 0 && ((unsigned char)s[n] & 0xc0) == 0x80) {
            n--;
        }
        clipped = 1;
    }
    if (n + 4 > capacity) {
        n = capacity > 4 ? capacity - 4 : 0;
        clipped = 1;
    }
    memcpy(out, s, n);
    if (clipped) {
        memcpy(out + n, "...", 4);
    } else {
        out[n] = '\0';
    }
}

/* What a value is, for "got ..." in messages: the number or literal as written, or its type. */
static const char* describe(const loader* L, int32_t index, char* out, size_t capacity) {
    const drape_json_token* t = &L->tokens[index];
    char clipped[64];
    switch (t->type) {
    case DRAPE_JSON_OBJECT: return "an object";
    case DRAPE_JSON_ARRAY:
        snprintf(out, capacity, "an array of %ld", (long)t->count);
        return out;
    case DRAPE_JSON_STRING:
        copy_clipped(clipped, sizeof clipped, L->text + t->offset, t->length, 40);
        snprintf(out, capacity, "the string \"%s\"", clipped);
        return out;
    default:
        copy_clipped(out, capacity, L->text + t->offset, t->length, 40);
        return out;
    }
}

static drape_scene_result fail_expected(loader* L, int32_t index, const char* expected) {
    char got[96];
    return FAIL(L, index, "expected %s, got %s", expected, describe(L, index, got, sizeof got));
}

/* ---- objects: known keys, unknown keys with a suggestion, duplicates ---- */

/* Rewrites the control characters of a decoded key (NUL included) as \u00XX in place, so that a
 * message shows "simulation\u0000" rather than a name that looks like a known one; returns the new
 * length (cut to fit capacity - 1, never inside an escape). */
static size_t escape_controls(char* name, size_t length, size_t capacity) {
    char shown[72];
    size_t used = 0;
    size_t i;
    for (i = 0; i < length && used + 1 < sizeof shown; i++) {
        const unsigned char c = (unsigned char)name[i];
        if (c < 0x20 || c == 0x7f) {
            if (used + 7 > sizeof shown) {
                break;
            }
            snprintf(shown + used, 7, "\\u%04x", c);
            used += 6;
        } else {
            shown[used++] = (char)c;
        }
    }
    if (used >= capacity) {
        used = capacity - 1;
    }
    memcpy(name, shown, used);
    name[used] = 0;
    return used;
}

/* Optimal string alignment distance (edits, with adjacent transpositions) between two short strings. */
static int32_t edit_distance(const char* a, size_t na, const char* b, size_t nb) {
    int32_t rows[3][65];
    size_t i;
    size_t j;
    if (na > 64) {
        na = 64;
    }
    if (nb > 64) {
        nb = 64;
    }
    for (j = 0; j <= nb; j++) {
        rows[0][j] = (int32_t)j;
    }
    for (i = 1; i <= na; i++) {
        int32_t* row = rows[i % 3];
        const int32_t* above = rows[(i - 1) % 3];
        const int32_t* above2 = rows[(i + 1) % 3];
        row[0] = (int32_t)i;
        for (j = 1; j <= nb; j++) {
            int32_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
            int32_t best = above[j] + 1;
            if (row[j - 1] + 1 < best) {
                best = row[j - 1] + 1;
            }
            if (above[j - 1] + cost < best) {
                best = above[j - 1] + cost;
            }
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] && above2[j - 2] + 1 < best) {
                best = above2[j - 2] + 1;
            }
            row[j] = best;
        }
    }
    return rows[na % 3][nb];
}

/* Finds the values of an object's known keys: values[i] is the token of names[i]'s value or -1.
 * Unknown and repeated keys are recorded and skipped (the first value of a key counts); the
 * result is an error only when the value is not an object. */
static drape_scene_result scan_object(loader* L, int32_t index, const char* const* names, int32_t name_count,
                                      int32_t* values) {
    const drape_json_token* object = &L->tokens[index];
    int32_t member;
    int32_t key = index + 1;
    int32_t i;
    for (i = 0; i < name_count; i++) {
        values[i] = -1;
    }
    if (object->type != DRAPE_JSON_OBJECT) {
        return fail_expected(L, index, "an object");
    }
    for (member = 0; member < object->count; member++) {
        int32_t value = key + 1;
        int32_t found = -1;
        for (i = 0; i < name_count && found < 0; i++) {
            if (drape_json_string_equals(L->text, &L->tokens[key], names[i])) {
                found = i;
            }
        }
        if (found < 0 || values[found] >= 0) {
            char name[72];
            size_t length = 0;
            size_t mark;
            drape_json_string_decode(L->text, &L->tokens[key], name, sizeof name, &length);
            length = escape_controls(name, length < sizeof name ? length : sizeof name - 1, sizeof name);
            if (length >= sizeof name) {
                /* Too long to show whole: keep 60 bytes, cut at a character boundary. */
                length = 60;
                while (length > 0 && ((unsigned char)name[length] & 0xc0) == 0x80) {
                    length--;
                }
                memcpy(name + length, "...", 4);
                length += 3;
            }
            mark = push_key(L, name);
            if (found < 0) {
                int32_t best = 0;
                int32_t best_distance = 1 << 30;
                for (i = 0; i < name_count; i++) {
                    int32_t d = edit_distance(name, length, names[i], strlen(names[i]));
                    if (d < best_distance) {
                        best_distance = d;
                        best = i;
                    }
                }
                FAIL(L, key, "unknown key \"%s\" (did you mean \"%s\"?)", name, names[best]);
            } else {
                const drape_json_token* first = &L->tokens[values[found] - 1];
                FAIL(L, key, "duplicate key \"%s\" (first given at line %ld, column %ld)", name, (long)first->line,
                     (long)first->column);
            }
            pop(L, mark);
            key = L->tokens[value].next;
            continue;
        }
        values[found] = value;
        key = L->tokens[value].next;
    }
    return DRAPE_SCENE_OK;
}

static drape_scene_result fail_missing(loader* L, int32_t object, const char* key, const char* hint) {
    return FAIL(L, object, "missing key \"%s\"%s", key, hint);
}

/* ---- values ---- */

/* A number; one past what drape_real holds is refused with range, the interval the reader takes,
 * and the number as written. */
static drape_scene_result read_number(loader* L, int32_t index, const char* expected, const char* range, double* value) {
    drape_json_result r;
    if (L->tokens[index].type != DRAPE_JSON_NUMBER) {
        return fail_expected(L, index, expected);
    }
    r = drape_json_number(L->text, &L->tokens[index], value);
    if (r == DRAPE_JSON_ERROR_RANGE || fabs(*value) > REAL_MAX) {
        char got[96];
        return FAIL(L, index, "expected %s, got %s (out of range)", range, describe(L, index, got, sizeof got));
    }
    return DRAPE_SCENE_OK;
}

enum { ANY_SIGN, POSITIVE, NON_NEGATIVE };

static drape_scene_result read_real(loader* L, int32_t index, int32_t sign, drape_real* out) {
    static const char* const expectations[] = {"a number", "a number > 0", "a number >= 0"};
    static const char* const forms[] = {"a number in [-%g, %g]", "a number in (0, %g]", "a number in [0, %g]"};
    char range[64];
    double value = 0.0;
    drape_scene_result result;
    if (sign == ANY_SIGN) {
        snprintf(range, sizeof range, forms[sign], REAL_MAX, REAL_MAX);
    } else {
        snprintf(range, sizeof range, forms[sign], REAL_MAX);
    }
    result = read_number(L, index, expectations[sign], range, &value);
    if (result != DRAPE_SCENE_OK) {
        return result;
    }
    *out = (drape_real)value;
    if ((sign == POSITIVE && !(*out > 0)) || (sign == NON_NEGATIVE && value < 0)) {
        return fail_expected(L, index, expectations[sign]);
    }
    return DRAPE_SCENE_OK;
}

/* An integer in [low, high] (high NO_LIMIT: no upper bound but the format's); hint explains high. */
static drape_scene_result read_integer(loader* L, int32_t index, int64_t low, int64_t high, const char* hint,
                                       int64_t* out) {
    char expected[64];
    double value = 0.0;
    drape_scene_result result;
    char range[96];
    snprintf(expected, sizeof expected, "an integer >= %lld", (long long)low);
    snprintf(range, sizeof range, "an integer in [%lld, %lld]%s", (long long)low,
             high == NO_LIMIT ? (long long)MAX_ITERATION : (long long)high, hint);
    result = read_number(L, index, expected, range, &value);
    if (result != DRAPE_SCENE_OK) {
        return result;
    }
    if (value != floor(value) || value < (double)low) {
        return fail_expected(L, index, expected);
    }
    if (value > (high == NO_LIMIT ? MAX_ITERATION : (double)high)) {
        snprintf(expected, sizeof expected, "an integer <= %lld%s",
                 high == NO_LIMIT ? (long long)MAX_ITERATION : (long long)high, hint);
        return fail_expected(L, index, expected);
    }
    *out = (int64_t)value;
    return DRAPE_SCENE_OK;
}

static drape_scene_result read_int32(loader* L, int32_t index, int64_t low, int64_t high, const char* hint,
                                     int32_t* out) {
    int64_t value = 0;
    drape_scene_result result = read_integer(L, index, low, high, hint, &value);
    *out = (int32_t)value;
    return result;
}

/* An array of exactly count numbers. */
static drape_scene_result read_reals(loader* L, int32_t index, int32_t count, int32_t sign, drape_real* out) {
    static const char* const expectations[][4] = {
        {"", "a number", "an array of 2 numbers", "an array of 3 numbers"},
        {"", "a number > 0", "an array of 2 numbers > 0", "an array of 3 numbers > 0"},
        {"", "a number >= 0", "an array of 2 numbers >= 0", "an array of 3 numbers >= 0"}};
    int32_t i;
    int32_t element = index + 1;
    drape_scene_result status = DRAPE_SCENE_OK;
    if (L->tokens[index].type != DRAPE_JSON_ARRAY || L->tokens[index].count != count) {
        return fail_expected(L, index, expectations[sign][count]);
    }
    for (i = 0; i < count; i++) {
        size_t mark = push_index(L, i);
        drape_scene_result result = read_real(L, element, sign, &out[i]);
        pop(L, mark);
        if (result != DRAPE_SCENE_OK) {
            status = result;
        }
        element = L->tokens[element].next;
    }
    return status;
}

/* count numbers of any sign, each within [-limit, limit]: the core's limits (DRAPE_MAX_*), checked
 * here so that the error names the key instead of surfacing later as an unstable step. */
static drape_scene_result read_bounded(loader* L, int32_t index, int32_t count, double limit, const char* what,
                                       drape_real* out) {
    drape_scene_result status = read_reals(L, index, count, ANY_SIGN, out);
    int32_t element = index + 1;
    int32_t i;
    if (status != DRAPE_SCENE_OK) {
        return status;
    }
    for (i = 0; i < count; i++) {
        if (!((double)out[i] <= limit && (double)out[i] >= -limit)) {
            char expected[96];
            size_t mark = push_index(L, i);
            snprintf(expected, sizeof expected, "a number within +-%g (%s)", limit, what);
            status = fail_expected(L, element, expected);
            pop(L, mark);
        }
        element = L->tokens[element].next;
    }
    return status;
}

/* A material tensor: one number for all entries, or [11, 12, 22]. */
static drape_scene_result read_tensor(loader* L, int32_t index, int32_t sign, drape_real out[3]) {
    if (L->tokens[index].type == DRAPE_JSON_ARRAY && L->tokens[index].count == 3) {
        return read_reals(L, index, 3, sign, out);
    }
    if (L->tokens[index].type != DRAPE_JSON_NUMBER) {
        return fail_expected(L, index, sign == ANY_SIGN ? "a number or an array [11, 12, 22] of 3 numbers"
                                                        : "a number >= 0 or an array [11, 12, 22] of 3 numbers >= 0");
    }
    {
        drape_scene_result result = read_real(L, index, sign, &out[0]);
        if (result == DRAPE_SCENE_OK) {
            out[1] = out[0];
            out[2] = out[0];
        }
        return result;
    }
}

/* One of the strings choices[0..count); *out is its index. */
static drape_scene_result read_choice(loader* L, int32_t index, const char* const* choices, int32_t count,
                                      const char* expected, int32_t* out) {
    int32_t i;
    if (L->tokens[index].type == DRAPE_JSON_STRING) {
        for (i = 0; i < count; i++) {
            if (drape_json_string_equals(L->text, &L->tokens[index], choices[i])) {
                *out = i;
                return DRAPE_SCENE_OK;
            }
        }
    }
    return fail_expected(L, index, expected);
}

/* Runs call with the key pushed on the path, if the key was given; a failure goes into status
 * and the caller reads on, except after a problem that stops the reading. */
#define WITH_KEY(L, status, key, value_index, call)            \
    do {                                                       \
        if ((value_index) >= 0) {                              \
            size_t mark_ = push_key((L), (key));               \
            drape_scene_result result_ = (call);               \
            pop((L), mark_);                                   \
            if (result_ != DRAPE_SCENE_OK) {                   \
                (status) = result_;                            \
                if ((L)->fatal != DRAPE_SCENE_OK) {            \
                    return (L)->fatal;                         \
                }                                              \
            }                                                  \
        }                                                      \
    } while (0)

/* ---- sections ---- */

/* A stiffness in physical units given instead of its twin: the twin's key must be absent. */
static drape_scene_result refuse_twin(loader* L, int32_t index, int32_t twin, const char* key, const char* twin_key) {
    if (twin < 0) {
        return DRAPE_SCENE_OK;
    }
    return FAIL(L, index, "give either \"%s\" or \"%s\" (line %ld, column %ld), not both", key, twin_key,
                (long)L->tokens[twin].line, (long)L->tokens[twin].column);
}

/* "stretch_stiffness" Y (N/m) and "bending_stiffness" D (N m) set metric = Y / 8 and curvature =
 * D / 2 entry by entry (docs/materials.md derives both from the energy). */
static drape_scene_result read_stiffness(loader* L, int32_t index, int32_t twin, const char* key, const char* twin_key,
                                         double factor, drape_real out[3]) {
    drape_real stiffness[3] = {0, 0, 0};
    int32_t a;
    drape_scene_result result = refuse_twin(L, index, twin, key, twin_key);
    if (result == DRAPE_SCENE_OK) {
        result = read_tensor(L, index, NON_NEGATIVE, stiffness);
    }
    if (result != DRAPE_SCENE_OK) {
        return result;
    }
    for (a = 0; a < 3; a++) {
        out[a] = (drape_real)((double)stiffness[a] * factor);
    }
    return DRAPE_SCENE_OK;
}

static drape_scene_result read_material(loader* L, int32_t index, drape_material* material) {
    static const char* const names[] = {"density", "damping", "metric", "curvature", "coupling",
                                        "stretch_stiffness", "bending_stiffness", "thickness", "friction"};
    int32_t v[9];
    drape_scene_result status = scan_object(L, index, names, 9, v);
    if (status != DRAPE_SCENE_OK) {
        return status;
    }
    WITH_KEY(L, status, "density", v[0], read_real(L, v[0], POSITIVE, &material->density));
    WITH_KEY(L, status, "damping", v[1], read_real(L, v[1], NON_NEGATIVE, &material->damping));
    WITH_KEY(L, status, "metric", v[2], read_tensor(L, v[2], NON_NEGATIVE, material->metric));
    WITH_KEY(L, status, "curvature", v[3], read_tensor(L, v[3], NON_NEGATIVE, material->curvature));
    WITH_KEY(L, status, "coupling", v[4], read_tensor(L, v[4], ANY_SIGN, material->coupling));
    WITH_KEY(L, status, "stretch_stiffness", v[5],
             read_stiffness(L, v[5], v[2], "stretch_stiffness", "metric", 1.0 / 8.0, material->metric));
    WITH_KEY(L, status, "bending_stiffness", v[6],
             read_stiffness(L, v[6], v[3], "bending_stiffness", "curvature", 1.0 / 2.0, material->curvature));
    WITH_KEY(L, status, "thickness", v[7], read_real(L, v[7], POSITIVE, &material->thickness));
    WITH_KEY(L, status, "friction", v[8], read_real(L, v[8], NON_NEGATIVE, &material->friction));
    return status;
}

static double dot3(const drape_real* a, const drape_real* b) {
    return (double)a[0] * (double)b[0] + (double)a[1] * (double)b[1] + (double)a[2] * (double)b[2];
}

static drape_scene_result read_resolution(loader* L, int32_t index, int32_t resolution[2]) {
    int32_t i;
    int32_t element = index + 1;
    drape_scene_result status = DRAPE_SCENE_OK;
    if (L->tokens[index].type != DRAPE_JSON_ARRAY || L->tokens[index].count != 2) {
        return fail_expected(L, index, "an array of 2 integers [m, n]");
    }
    for (i = 0; i < 2; i++) {
        size_t mark = push_index(L, i);
        drape_scene_result result = read_int32(L, element, 3, MAX_SIDE, " (this build's limit)", &resolution[i]);
        pop(L, mark);
        if (result != DRAPE_SCENE_OK) {
            status = result;
        }
        element = L->tokens[element].next;
    }
    if (status != DRAPE_SCENE_OK) {
        return status;
    }
    if ((int64_t)resolution[0] * resolution[1] > MAX_RECORDS) {
        return FAIL(L, index, "the grid has %lld nodes, more than this build's limit of %ld",
                    (long long)resolution[0] * resolution[1], (long)MAX_RECORDS);
    }
    return DRAPE_SCENE_OK;
}

static drape_scene_result read_surface(loader* L, int32_t index) {
    static const char* const names[] = {"shape", "size", "resolution", "origin", "axis1", "axis2", "material"};
    static const char* const shapes[] = {"rectangle"};
    drape_surface_def* def = &L->scene->surface_def;
    int32_t v[7];
    int32_t shape = 0;
    int32_t a;
    drape_scene_result size_ok = DRAPE_SCENE_OK;
    drape_scene_result resolution_ok = DRAPE_SCENE_OK;
    drape_scene_result axes_ok = DRAPE_SCENE_OK;
    drape_scene_result result;
    drape_scene_result status = scan_object(L, index, names, 7, v);
    if (status != DRAPE_SCENE_OK) {
        L->grid_known = 0;
        return status;
    }
    WITH_KEY(L, status, "shape", v[0], read_choice(L, v[0], shapes, 1, "\"rectangle\" (the only shape of drape-scene/1)", &shape));
    WITH_KEY(L, size_ok, "size", v[1], read_reals(L, v[1], 2, POSITIVE, def->size));
    WITH_KEY(L, resolution_ok, "resolution", v[2], read_resolution(L, v[2], def->resolution));
    WITH_KEY(L, status, "origin", v[3], read_bounded(L, v[3], 3, DRAPE_MAX_COORDINATE, "m, DRAPE_MAX_COORDINATE", def->origin));
    WITH_KEY(L, axes_ok, "axis1", v[4], read_reals(L, v[4], 3, ANY_SIGN, def->axis1));
    WITH_KEY(L, axes_ok, "axis2", v[5], read_reals(L, v[5], 3, ANY_SIGN, def->axis2));
    WITH_KEY(L, status, "material", v[6], read_material(L, v[6], &def->material));
    if (v[2] >= 0) {
        L->scene->resolution_line = L->tokens[v[2]].line;
        L->scene->resolution_column = L->tokens[v[2]].column;
    }
    L->m = def->resolution[0];
    L->n = def->resolution[1];
    L->grid_known = resolution_ok == DRAPE_SCENE_OK;
    if (size_ok != DRAPE_SCENE_OK || resolution_ok != DRAPE_SCENE_OK || axes_ok != DRAPE_SCENE_OK) {
        /* The spacing and the axes' checks would only repeat the problem already reported. */
        return size_ok != DRAPE_SCENE_OK ? size_ok : (resolution_ok != DRAPE_SCENE_OK ? resolution_ok : axes_ok);
    }
    for (a = 0; a < 2; a++) {
        double spacing = (double)def->size[a] / (double)(def->resolution[a] - 1);
        /* The core's limits (docs/robustness.md), so that the file, not the build, is blamed. */
        if (!(spacing >= DRAPE_MIN_SPACING && spacing <= DRAPE_MAX_SPACING)) {
            int32_t at = v[1] >= 0 ? v[1] : (v[2] >= 0 ? v[2] : index);
            size_t mark = push_key(L, v[1] >= 0 ? "size" : "resolution");
            result = FAIL(L, at, "the grid spacing size[%ld] / (resolution[%ld] - 1) is %g m; it must lie "
                          "between %g and %g m", (long)a, (long)a, spacing, DRAPE_MIN_SPACING, DRAPE_MAX_SPACING);
            pop(L, mark);
            status = result;
            break;
        }
    }
    {
        double aa = dot3(def->axis1, def->axis1);
        double bb = dot3(def->axis2, def->axis2);
        double ab = dot3(def->axis1, def->axis2);
        const char* which = NULL;
        const char* why = NULL;
        int32_t at = index;
        if (!(aa > 0.999 && aa < 1.001)) {
            which = "axis1";
            why = "expected a unit vector (axis1 and axis2 must be orthonormal)";
            at = v[4] >= 0 ? v[4] : index;
        } else if (!(bb > 0.999 && bb < 1.001)) {
            which = "axis2";
            why = "expected a unit vector (axis1 and axis2 must be orthonormal)";
            at = v[5] >= 0 ? v[5] : index;
        } else if (!(ab > -1e-3 && ab < 1e-3)) {
            which = v[5] >= 0 ? "axis2" : "axis1";
            why = "expected a vector orthogonal to the other axis (axis1 and axis2 must be orthonormal)";
            at = v[5] >= 0 ? v[5] : (v[4] >= 0 ? v[4] : index);
        }
        if (which != NULL) {
            size_t mark = push_key(L, which);
            result = FAIL(L, at, "%s", why);
            pop(L, mark);
            status = result;
        }
    }
    return status;
}

static drape_scene_result read_fluid(loader* L, int32_t index) {
    static const char* const names[] = {"viscosity", "velocity"};
    drape_world_def* def = &L->scene->world_def;
    drape_real viscosity = 0;
    drape_real velocity[3] = {0, 0, 0};
    int32_t v[2];
    drape_scene_result status = scan_object(L, index, names, 2, v);
    if (status != DRAPE_SCENE_OK) {
        return status;
    }
    WITH_KEY(L, status, "viscosity", v[0], read_real(L, v[0], NON_NEGATIVE, &viscosity));
    WITH_KEY(L, status, "velocity", v[1], read_bounded(L, v[1], 3, DRAPE_MAX_VELOCITY, "m/s, DRAPE_MAX_VELOCITY", velocity));
    if (status == DRAPE_SCENE_OK && viscosity > 0) {
        def->fluid_viscosity = viscosity;
        memcpy(def->fluid_velocity, velocity, sizeof velocity);
    }
    return status;
}


/* ---- colliders (environment.colliders, DESIGN.md section 8) ---- */

/* How far a keyframe's rotation may be from a unit quaternion (it is normalised within that). */
#define QUATERNION_TOLERANCE 1e-3

/* A keyframe's "rotation": [qx, qy, qz, qw], of length 1 within QUATERNION_TOLERANCE; normalised. */
static drape_scene_result read_rotation(loader* L, int32_t index, double q[4]) {
    int32_t i;
    int32_t element = index + 1;
    double length = 0;
    drape_scene_result status = DRAPE_SCENE_OK;
    if (L->tokens[index].type != DRAPE_JSON_ARRAY || L->tokens[index].count != 4) {
        return fail_expected(L, index, "a unit quaternion [qx, qy, qz, qw]");
    }
    for (i = 0; i < 4; i++) {
        size_t mark = push_index(L, i);
        char range[64];
        drape_scene_result result;
        snprintf(range, sizeof range, "a number in [-%g, %g]", REAL_MAX, REAL_MAX);
        result = read_number(L, element, "a number", range, &q[i]);
        pop(L, mark);
        if (result != DRAPE_SCENE_OK) {
            status = result;
        }
        element = L->tokens[element].next;
    }
    if (status != DRAPE_SCENE_OK) {
        return status;
    }
    length = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(fabs(length - 1) <= QUATERNION_TOLERANCE)) {
        return FAIL(L, index, "expected a unit quaternion [qx, qy, qz, qw] (length 1 within %g), its length is %g",
                    QUATERNION_TOLERANCE, length);
    }
    for (i = 0; i < 4; i++) {
        q[i] /= length;
    }
    return DRAPE_SCENE_OK;
}

#define KEYFRAME_FORM "{\"time\": t, \"offset\": [dx, dy, dz], \"rotation\": [qx, qy, qz, qw]}"

/* A list of keyframes KEYFRAME_FORM, times in seconds >= 0 and increasing, each with an offset, a
 * rotation or both (the other defaults to none). Self-contained (it needs only the loader's value
 * readers), so that pins and colliders can share it: the keys go to keys[0..capacity), their number
 * to *count; *turns is set if a rotation is not the identity. */
static drape_scene_result read_keyframes(loader* L, int32_t index, motion_key* keys, int32_t capacity, int32_t* count,
                                         int32_t* turns) {
    static const char* const names[] = {"time", "offset", "rotation"};
    int32_t i;
    int32_t element = index + 1;
    *count = 0;
    *turns = 0;
    if (L->tokens[index].type != DRAPE_JSON_ARRAY || L->tokens[index].count < 1) {
        return fail_expected(L, index, "a non-empty list of keyframes " KEYFRAME_FORM
                                       " or an object {\"pivot\": [x, y, z], \"keys\": [...]}");
    }
    for (i = 0; i < L->tokens[index].count; i++) {
        size_t mark = push_index(L, i);
        int32_t v[3];
        drape_real time = 0;
        motion_key key;
        drape_scene_result status = DRAPE_SCENE_OK;
        drape_scene_result result = scan_object(L, element, names, 3, v);
        if (result == DRAPE_SCENE_OK && (v[0] < 0 || (v[1] < 0 && v[2] < 0))) {
            result = fail_missing(L, element, v[0] < 0 ? "time" : "offset",
                                  " (a keyframe is " KEYFRAME_FORM ", with an offset, a rotation or both)");
        }
        if (result != DRAPE_SCENE_OK) {
            pop(L, mark);
            return result;
        }
        memset(&key, 0, sizeof key);
        key.rotation[3] = 1;
        WITH_KEY(L, status, "time", v[0], read_real(L, v[0], NON_NEGATIVE, &time));
        if (status != DRAPE_SCENE_OK) {
            pop(L, mark);
            return status;
        }
        key.time = (double)time;
        if (i > 0 && !(key.time > keys[i - 1].time)) {
            size_t inner = push_key(L, "time");
            char got[96];
            /* As written: 5e-324 is 0 as a drape_real, and "got 0" after a key at 0 said nothing. */
            describe(L, v[0], got, sizeof got);
            if (key.time != 0 || strtod(got, NULL) == 0) {
                result = FAIL(L, v[0], "expected a time after the previous keyframe's %g s, got %s", keys[i - 1].time, got);
            } else {
                result = FAIL(L, v[0], "expected a time after the previous keyframe's %g s, got %s (0 as a drape_real)",
                              keys[i - 1].time, got);
            }
            pop(L, inner);
            pop(L, mark);
            return result;
        }
        {
            drape_real offset[3] = {0, 0, 0};
            int32_t a;
            WITH_KEY(L, status, "offset", v[1],
                     read_bounded(L, v[1], 3, DRAPE_MAX_COORDINATE, "m, DRAPE_MAX_COORDINATE", offset));
            WITH_KEY(L, status, "rotation", v[2], read_rotation(L, v[2], key.rotation));
            if (status != DRAPE_SCENE_OK) {
                pop(L, mark);
                return status;
            }
            for (a = 0; a < 3; a++) {
                key.offset[a] = (double)offset[a];
            }
        }
        if (key.rotation[0] != 0 || key.rotation[1] != 0 || key.rotation[2] != 0) {
            *turns = 1;
        }
        if (i >= capacity) {
            pop(L, mark);
            return fail_at(L, DRAPE_SCENE_ERROR_BUFFER_TOO_SMALL, L->tokens[element].line, L->tokens[element].column,
                           "the workspace holds no more keyframes");
        }
        keys[i] = key;
        *count = i + 1;
        pop(L, mark);
        element = L->tokens[element].next;
    }
    return DRAPE_SCENE_OK;
}

/* A "motion" (its key path pushed by the caller): a list of keyframes, or an object
 * {"pivot": [x, y, z], "keys": [keyframes]} whose pivot (default the origin) the rotations turn
 * about. The keys are appended to the loader's. */
static drape_scene_result read_motion(loader* L, int32_t index, motion* out) {
    static const char* const names[] = {"pivot", "keys"};
    int32_t keys = index;
    drape_scene_result status = DRAPE_SCENE_OK;
    drape_scene_result result;
    memset(out, 0, sizeof *out);
    out->first = L->key_count;
    if (L->tokens[index].type == DRAPE_JSON_OBJECT) {
        int32_t v[2];
        drape_real pivot[3] = {0, 0, 0};
        int32_t a;
        result = scan_object(L, index, names, 2, v);
        if (result == DRAPE_SCENE_OK && v[1] < 0) {
            result = fail_missing(L, index, "keys", " (the keyframes " KEYFRAME_FORM ")");
        }
        if (result != DRAPE_SCENE_OK) {
            return result;
        }
        WITH_KEY(L, status, "pivot", v[0], read_bounded(L, v[0], 3, DRAPE_MAX_COORDINATE, "m, DRAPE_MAX_COORDINATE", pivot));
        for (a = 0; a < 3; a++) {
            out->pivot[a] = (double)pivot[a];
        }
        {
            size_t mark = push_key(L, "keys");
            result = read_keyframes(L, v[1], L->keys + L->key_count, L->key_capacity - L->key_count, &out->count,
                                    &out->turns);
            pop(L, mark);
        }
        if (status != DRAPE_SCENE_OK) {
            result = status;
        }
    } else {
        result = read_keyframes(L, keys, L->keys + L->key_count, L->key_capacity - L->key_count, &out->count,
                                &out->turns);
    }
    if (result != DRAPE_SCENE_OK) {
        out->count = 0;
        return result;
    }
    L->key_count += out->count;
    return DRAPE_SCENE_OK;
}

/* Fails at value index, under key, with a message. */
static drape_scene_result fail_key(loader* L, const char* key, int32_t index, const char* message) {
    size_t mark = push_key(L, key);
    drape_scene_result result = FAIL(L, index, "%s", message);
    pop(L, mark);
    return result;
}

static double length3(const drape_real* v) {
    return sqrt((double)v[0] * (double)v[0] + (double)v[1] * (double)v[1] + (double)v[2] * (double)v[2]);
}

static drape_scene_result read_axes(loader* L, int32_t index, drape_real axes[9]) {
    int32_t i;
    int32_t j;
    int32_t element = index + 1;
    if (L->tokens[index].type != DRAPE_JSON_ARRAY || L->tokens[index].count != 3) {
        return fail_expected(L, index, "an array of 3 orthonormal vectors [x, y, z]");
    }
    for (i = 0; i < 3; i++) {
        size_t mark = push_index(L, i);
        drape_scene_result result = read_reals(L, element, 3, ANY_SIGN, axes + 3 * i);
        if (result == DRAPE_SCENE_OK && !(fabs(dot3(axes + 3 * i, axes + 3 * i) - 1) < 1e-3)) {
            result = FAIL(L, element, "expected a unit vector (the axes must be orthonormal), its length is %g",
                          length3(axes + 3 * i));
        }
        for (j = 0; j < i && result == DRAPE_SCENE_OK; j++) {
            if (!(fabs(dot3(axes + 3 * i, axes + 3 * j)) < 1e-3)) {
                result = FAIL(L, element, "expected a vector orthogonal to axes[%ld] (the axes must be orthonormal)",
                              (long)j);
            }
        }
        pop(L, mark);
        if (result != DRAPE_SCENE_OK) {
            return result;
        }
        element = L->tokens[element].next;
    }
    return DRAPE_SCENE_OK;
}

static drape_scene_result read_collider(loader* L, int32_t index) {
    /* The keys each shape takes, after "shape", "friction" and "motion". */
    static const char* const names[] = {"shape", "friction", "motion", "point",  "normal",      "center",
                                        "radius", "a",       "b",      "axes",   "half_extents"};
    static const char* const shapes[] = {"plane", "sphere", "capsule", "box"};
    static const int32_t allowed[4][8] = {{3, 4, -1}, {5, 6, -1}, {7, 8, 6, -1}, {5, 10, 9, -1}};
    static const int32_t required[4][3] = {{3, 4, -1}, {5, 6, -1}, {7, 8, 6}, {5, 10, -1}};
    int32_t v[11];
    int32_t shape = 0;
    int32_t i;
    scene_collider c;
    drape_scene_result status = DRAPE_SCENE_OK;
    drape_scene_result result = scan_object(L, index, names, 11, v);
    if (result != DRAPE_SCENE_OK) {
        return result;
    }
    if (v[0] < 0) {
        return fail_missing(L, index, "shape", " (\"plane\", \"sphere\", \"capsule\" or \"box\")");
    }
    WITH_KEY(L, status, "shape", v[0], read_choice(L, v[0], shapes, 4, "\"plane\", \"sphere\", \"capsule\" or \"box\"", &shape));
    if (status != DRAPE_SCENE_OK) {
        return status;
    }
    /* A key of another shape is an error that names it. */
    for (i = 3; i < 11; i++) {
        int32_t j;
        int ok = 0;
        for (j = 0; allowed[shape][j] >= 0; j++) {
            ok |= allowed[shape][j] == i;
        }
        if (v[i] >= 0 && !ok) {
            char message[128];
            snprintf(message, sizeof message, "a %s takes no \"%s\"", shapes[shape], names[i]);
            return fail_key(L, names[i], v[i] - 1, message);
        }
    }
    for (i = 0; i < 3; i++) {
        int32_t key = required[shape][i];
        if (key >= 0 && v[key] < 0) {
            char hint[96];
            snprintf(hint, sizeof hint, " (a %s needs it)", shapes[shape]);
            return fail_missing(L, index, names[key], hint);
        }
    }
    memset(&c, 0, sizeof c);
    c.def = drape_default_collider_def();
    c.def.shape = shape;
    WITH_KEY(L, status, "friction", v[1], read_real(L, v[1], NON_NEGATIVE, &c.def.friction));
    WITH_KEY(L, status, "point", v[3], read_reals(L, v[3], 3, ANY_SIGN, c.def.point));
    WITH_KEY(L, status, "normal", v[4], read_reals(L, v[4], 3, ANY_SIGN, c.def.normal));
    if (v[4] >= 0 && status == DRAPE_SCENE_OK && !(fabs(length3(c.def.normal) - 1) < 1e-3)) {
        char message[96];
        snprintf(message, sizeof message, "expected a unit vector, its length is %g", length3(c.def.normal));
        return fail_key(L, "normal", v[4], message);
    }
    WITH_KEY(L, status, "center", v[5], read_reals(L, v[5], 3, ANY_SIGN, c.def.center));
    WITH_KEY(L, status, "radius", v[6], read_real(L, v[6], POSITIVE, &c.def.radius));
    WITH_KEY(L, status, "a", v[7], read_reals(L, v[7], 3, ANY_SIGN, c.def.a));
    WITH_KEY(L, status, "b", v[8], read_reals(L, v[8], 3, ANY_SIGN, c.def.b));
    if (shape == DRAPE_COLLIDER_CAPSULE && status == DRAPE_SCENE_OK) {
        const drape_real ab[3] = {c.def.b[0] - c.def.a[0], c.def.b[1] - c.def.a[1], c.def.b[2] - c.def.a[2]};
        if (!(length3(ab) > 1e-6 * (double)c.def.radius)) {
            return fail_key(L, "b", v[8], "expected a point other than a (a capsule with a = b is a sphere)");
        }
    }
    WITH_KEY(L, status, "axes", v[9], read_axes(L, v[9], c.def.axes));
    WITH_KEY(L, status, "half_extents", v[10], read_reals(L, v[10], 3, POSITIVE, c.def.half_extents));
    if (status != DRAPE_SCENE_OK) {
        return status;
    }
    if (v[2] >= 0) {
        size_t mark = push_key(L, "motion");
        result = read_motion(L, v[2], &c.motion);
        pop(L, mark);
        if (result != DRAPE_SCENE_OK) {
            return result;
        }
    }
    if (L->collider_count >= L->collider_capacity) {
        return fail_at(L, DRAPE_SCENE_ERROR_BUFFER_TOO_SMALL, L->tokens[index].line, L->tokens[index].column,
                       "the workspace holds no more colliders");
    }
    L->colliders[L->collider_count++] = c;
    return DRAPE_SCENE_OK;
}

static drape_scene_result read_colliders(loader* L, int32_t index) {
    int32_t i;
    int32_t element = index + 1;
    drape_scene_result status = DRAPE_SCENE_OK;
    if (L->tokens[index].type != DRAPE_JSON_ARRAY) {
        return fail_expected(L, index, "a list of colliders");
    }
    if (L->tokens[index].count > DRAPE_SCENE_MAX_COLLIDERS) {
        return FAIL(L, index, "a scene holds at most %ld colliders, this one %ld", (long)DRAPE_SCENE_MAX_COLLIDERS,
                    (long)L->tokens[index].count);
    }
    for (i = 0; i < L->tokens[index].count; i++) {
        size_t mark = push_index(L, i);
        drape_scene_result result = read_collider(L, element);
        pop(L, mark);
        if (result != DRAPE_SCENE_OK) {
            status = result;
            if (L->fatal != DRAPE_SCENE_OK) {
                return L->fatal;
            }
        }
        element = L->tokens[element].next;
    }
    return status;
}

static drape_scene_result read_environment(loader* L, int32_t index) {
    static const char* const names[] = {"gravity", "fluid", "colliders"};
    int32_t v[3];
    drape_scene_result status = scan_object(L, index, names, 3, v);
    if (status != DRAPE_SCENE_OK) {
        return status;
    }
    WITH_KEY(L, status, "gravity", v[0], read_bounded(L, v[0], 3, DRAPE_MAX_ACCELERATION, "m/s^2, DRAPE_MAX_ACCELERATION",
                                                   L->scene->world_def.gravity));
    WITH_KEY(L, status, "fluid", v[1], read_fluid(L, v[1]));
    WITH_KEY(L, status, "colliders", v[2], read_colliders(L, v[2]));
    return status;
}

static drape_scene_result add_item(loader* L, int32_t at, const item* it) {
    int64_t records = it->set == SET_NODE ? 1 : (it->set == SET_ROW ? L->m : L->n);
    if (L->item_count >= L->item_capacity) {
        return fail_at(L, DRAPE_SCENE_ERROR_BUFFER_TOO_SMALL, L->tokens[at].line, L->tokens[at].column,
                       "the workspace holds no more constraint items");
    }
    if (L->records[0] + L->records[1] + records > MAX_RECORDS) {
        return FAIL(L, at, "the pins and forces name more than this build's limit of %ld nodes", (long)MAX_RECORDS);
    }
    L->records[it->kind] += records;
    L->items[L->item_count++] = *it;
    return DRAPE_SCENE_OK;
}

/* One entry of a "nodes" list: [k, l], "C1".."C4", "B1".."B4", {"row": l} or {"column": k}. */
static drape_scene_result read_node_set(loader* L, int32_t index, item* it) {
    static const char* const expected =
        "a node [k, l], a corner \"C1\"..\"C4\", a border \"B1\"..\"B4\", {\"row\": l} or {\"column\": k}";
    static const char* const names[] = {"C1", "C2", "C3", "C4", "B1", "B2", "B3", "B4"};
    const drape_json_token* t = &L->tokens[index];
    char hint[64];
    drape_scene_result result;
    if (t->type == DRAPE_JSON_STRING) {
        int32_t which = -1;
        result = read_choice(L, index, names, 8, expected, &which);
        if (result != DRAPE_SCENE_OK) {
            return result;
        }
        if (which < 4) {
            it->set = SET_NODE;
            it->k = (which == 1 || which == 3) ? L->m - 1 : 0;
            it->l = which >= 2 ? L->n - 1 : 0;
        } else {
            /* B1: k = 0, B2: l = 0, B3: k = m - 1, B4: l = n - 1. */
            it->set = (which == 4 || which == 6) ? SET_COLUMN : SET_ROW;
            it->k = which == 6 ? L->m - 1 : 0;
            it->l = which == 7 ? L->n - 1 : 0;
        }
        return DRAPE_SCENE_OK;
    }
    if (t->type == DRAPE_JSON_ARRAY) {
        size_t mark;
        if (t->count != 2) {
            return fail_expected(L, index, "a node [k, l] of 2 integers");
        }
        it->set = SET_NODE;
        mark = push_index(L, 0);
        snprintf(hint, sizeof hint, " (k of a grid of m = %ld nodes)", (long)L->m);
        result = read_int32(L, index + 1, 0, L->grid_known ? L->m - 1 : MAX_SIDE - 1, L->grid_known ? hint : "",
                            &it->k);
        pop(L, mark);
        mark = push_index(L, 1);
        snprintf(hint, sizeof hint, " (l of a grid of n = %ld nodes)", (long)L->n);
        {
            drape_scene_result second = read_int32(L, index + 2, 0, L->grid_known ? L->n - 1 : MAX_SIDE - 1,
                                                   L->grid_known ? hint : "", &it->l);
            if (second != DRAPE_SCENE_OK) {
                result = second;
            }
        }
        pop(L, mark);
        return result;
    }
    if (t->type == DRAPE_JSON_OBJECT) {
        static const char* const keys[] = {"row", "column"};
        int32_t v[2];
        result = scan_object(L, index, keys, 2, v);
        if (result != DRAPE_SCENE_OK) {
            return result;
        }
        if ((v[0] >= 0) == (v[1] >= 0)) {
            return FAIL(L, index, "expected exactly one of {\"row\": l} or {\"column\": k}");
        }
        if (v[0] >= 0) {
            it->set = SET_ROW;
            snprintf(hint, sizeof hint, " (l of a grid of n = %ld nodes)", (long)L->n);
            WITH_KEY(L, result, "row", v[0],
                     read_int32(L, v[0], 0, L->grid_known ? L->n - 1 : MAX_SIDE - 1, L->grid_known ? hint : "", &it->l));
        } else {
            it->set = SET_COLUMN;
            snprintf(hint, sizeof hint, " (k of a grid of m = %ld nodes)", (long)L->m);
            WITH_KEY(L, result, "column", v[1],
                     read_int32(L, v[1], 0, L->grid_known ? L->m - 1 : MAX_SIDE - 1, L->grid_known ? hint : "", &it->k));
        }
        return result;
    }
    return fail_expected(L, index, expected);
}

static drape_scene_result read_nodes(loader* L, int32_t index, const item* prototype) {
    int32_t i;
    int32_t element = index + 1;
    drape_scene_result status = DRAPE_SCENE_OK;
    if (L->tokens[index].type != DRAPE_JSON_ARRAY) {
        return fail_expected(L, index, "a list of nodes");
    }
    if (L->tokens[index].count == 0) {
        return fail_expected(L, index, "a list of at least one node");
    }
    for (i = 0; i < L->tokens[index].count; i++) {
        item it = *prototype;
        size_t mark = push_index(L, i);
        drape_scene_result result = read_node_set(L, element, &it);
        if (result == DRAPE_SCENE_OK) {
            result = add_item(L, element, &it);
        }
        pop(L, mark);
        if (result != DRAPE_SCENE_OK) {
            status = result;
            if (L->fatal != DRAPE_SCENE_OK) {
                return L->fatal;
            }
        }
        element = L->tokens[element].next;
    }
    return status;
}

static drape_scene_result read_interval(loader* L, int32_t from_index, int32_t until_index, item* it) {
    drape_scene_result from_ok = DRAPE_SCENE_OK;
    it->from = 0;
    it->until = DRAPE_FOREVER;
    WITH_KEY(L, from_ok, "from", from_index, read_integer(L, from_index, 0, NO_LIMIT, "", &it->from));
    if (until_index >= 0 && L->tokens[until_index].type != DRAPE_JSON_NULL) {
        char expected[64];
        size_t mark = push_key(L, "until");
        drape_scene_result result;
        if (from_ok == DRAPE_SCENE_OK) {
            snprintf(expected, sizeof expected, "an integer > from (%lld) or null", (long long)it->from);
        } else {
            snprintf(expected, sizeof expected, "an integer >= 0 or null");
        }
        if (L->tokens[until_index].type != DRAPE_JSON_NUMBER) {
            result = fail_expected(L, until_index, expected);
        } else {
            result = read_integer(L, until_index, 0, NO_LIMIT, "", &it->until);
            if (result == DRAPE_SCENE_OK && from_ok == DRAPE_SCENE_OK && it->until <= it->from) {
                result = fail_expected(L, until_index, expected);
            }
        }
        pop(L, mark);
        if (result != DRAPE_SCENE_OK) {
            return result;
        }
    }
    return from_ok;
}

static drape_scene_result read_constraint(loader* L, int32_t index, int32_t kind) {
    static const char* const pin_names[] = {"nodes", "from", "until", "target", "motion"};
    static const char* const force_names[] = {"nodes", "force", "from", "until"};
    int32_t v[5];
    int32_t nodes;
    int32_t from;
    int32_t until;
    int32_t vector;
    item prototype;
    drape_scene_result vector_ok = DRAPE_SCENE_OK;
    drape_scene_result nodes_ok = DRAPE_SCENE_OK;
    drape_scene_result status = scan_object(L, index, kind == ITEM_PIN ? pin_names : force_names, kind == ITEM_PIN ? 5 : 4, v);
    drape_scene_result result;
    if (status != DRAPE_SCENE_OK) {
        return status;
    }
    memset(&prototype, 0, sizeof prototype);
    prototype.kind = kind;
    nodes = v[0];
    from = kind == ITEM_PIN ? v[1] : v[2];
    until = kind == ITEM_PIN ? v[2] : v[3];
    vector = kind == ITEM_PIN ? v[3] : v[1];
    if (nodes < 0) {
        status = fail_missing(L, index, "nodes", " (the nodes it acts on)");
    }
    if (kind == ITEM_FORCE && vector < 0) {
        status = fail_missing(L, index, "force", " (the force [x, y, z] on each node)");
    }
    result = read_interval(L, from, until, &prototype);
    if (result != DRAPE_SCENE_OK) {
        status = result;
    }
    if (vector >= 0) {
        prototype.has_target = kind == ITEM_PIN;
        WITH_KEY(L, vector_ok, kind == ITEM_PIN ? "target" : "force", vector,
                 kind == ITEM_PIN
                     ? read_bounded(L, vector, 3, DRAPE_MAX_COORDINATE, "m, DRAPE_MAX_COORDINATE", prototype.vector)
                     : read_bounded(L, vector, 3, DRAPE_MAX_FORCE, "N, DRAPE_MAX_FORCE", prototype.vector));
    }
    if (kind == ITEM_PIN) {
        WITH_KEY(L, status, "motion", v[4], read_motion(L, v[4], &prototype.motion));
    }
    {
        int32_t first = L->item_count;
        int64_t records = L->records[ITEM_PIN];
        WITH_KEY(L, nodes_ok, "nodes", nodes, read_nodes(L, nodes, &prototype));
        if (prototype.motion.count > 0) {
            L->moving_pins += (int32_t)(L->records[ITEM_PIN] - records);
        }
        if (nodes >= 0 && nodes_ok == DRAPE_SCENE_OK && prototype.has_target &&
            (L->item_count - first != 1 || L->items[first].set != SET_NODE)) {
            size_t mark = push_key(L, "target");
            status = FAIL(L, vector, "a target needs exactly one node, but \"nodes\" names more");
            pop(L, mark);
        }
    }
    return status != DRAPE_SCENE_OK ? status : (vector_ok != DRAPE_SCENE_OK ? vector_ok : nodes_ok);
}

static drape_scene_result read_constraints(loader* L, int32_t index, int32_t kind) {
    int32_t i;
    int32_t element = index + 1;
    drape_scene_result status = DRAPE_SCENE_OK;
    if (L->tokens[index].type != DRAPE_JSON_ARRAY) {
        return fail_expected(L, index, kind == ITEM_PIN ? "a list of pins" : "a list of forces");
    }
    for (i = 0; i < L->tokens[index].count; i++) {
        size_t mark = push_index(L, i);
        drape_scene_result result = read_constraint(L, element, kind);
        pop(L, mark);
        if (result != DRAPE_SCENE_OK) {
            status = result;
            if (L->fatal != DRAPE_SCENE_OK) {
                return L->fatal;
            }
        }
        element = L->tokens[element].next;
    }
    return status;
}

static drape_scene_result read_substeps(loader* L, int32_t index, int32_t* substeps) {
    if (L->tokens[index].type == DRAPE_JSON_STRING && drape_json_string_equals(L->text, &L->tokens[index], "auto")) {
        *substeps = DRAPE_SUBSTEPS_AUTO;
        return DRAPE_SCENE_OK;
    }
    if (L->tokens[index].type != DRAPE_JSON_NUMBER) {
        return fail_expected(L, index, "a positive integer or \"auto\"");
    }
    return read_int32(L, index, 1, 100000, " (this build's limit)", substeps);
}

static drape_scene_result read_integrator(loader* L, int32_t index, int32_t* integrator) {
    static const char* const names[] = {"euler", "verlet", "semi-implicit", "implicit"};
    static const int32_t values[] = {DRAPE_INTEGRATOR_EULER, DRAPE_INTEGRATOR_VERLET, DRAPE_INTEGRATOR_SEMI_IMPLICIT,
                                     DRAPE_INTEGRATOR_IMPLICIT};
    int32_t choice = 0;
    drape_scene_result result =
        read_choice(L, index, names, 4, "\"euler\", \"verlet\", \"semi-implicit\" or \"implicit\"", &choice);
    if (result == DRAPE_SCENE_OK) {
        *integrator = values[choice];
    }
    return result;
}

static drape_scene_result read_tolerance(loader* L, int32_t index, drape_real* tolerance) {
    drape_scene_result result = read_real(L, index, POSITIVE, tolerance);
    if (result == DRAPE_SCENE_OK && !(*tolerance < 1)) {
        return FAIL(L, index, "expected a number in (0, 1), got %g", (double)*tolerance);
    }
    return result;
}

static drape_scene_result read_boolean(loader* L, int32_t index, int32_t* out) {
    if (L->tokens[index].type != DRAPE_JSON_TRUE && L->tokens[index].type != DRAPE_JSON_FALSE) {
        return fail_expected(L, index, "true or false");
    }
    *out = L->tokens[index].type == DRAPE_JSON_TRUE;
    return DRAPE_SCENE_OK;
}

static drape_scene_result read_simulation(loader* L, int32_t index) {
    static const char* const names[] = {"integrator", "time_step", "iterations", "frame_every", "substeps",
                                        "boundary",   "pins",      "forces",     "solver_tolerance",
                                        "solver_iterations", "newton_tolerance", "newton_iterations", "tethers",
                                        "self_collision", "preset", "strain_limit", "strain_retry", "geometry",
                                        "implicit_scheme"};
    static const char* const boundaries[] = {"inward", "zeroed"};
    static const char* const presets[] = {"paper", "game"};
    static const char* const geometries[] = {"paper", "centred"};
    static const char* const schemes[] = {"backward_euler", "bdf2", "projected", "bdf2_projected"};
    drape_surface_def* def = &L->scene->surface_def;
    int32_t v[19];
    int32_t boundary = 0, preset = 0, geometry_choice = 0;
    drape_scene_result boundary_ok = DRAPE_SCENE_OK;
    drape_scene_result status = scan_object(L, index, names, 19, v);
    if (status != DRAPE_SCENE_OK) {
        return status;
    }
    /* The preset first: every other key given overrides its value (docs/characters.md). */
    WITH_KEY(L, status, "preset", v[14], read_choice(L, v[14], presets, 2, "\"paper\" or \"game\"", &preset));
    if (status == DRAPE_SCENE_OK && preset == 1) {
        drape_surface_def_use_game_preset(def);
    }
    WITH_KEY(L, status, "integrator", v[0], read_integrator(L, v[0], &def->integrator));
    WITH_KEY(L, status, "time_step", v[1], read_real(L, v[1], POSITIVE, &L->scene->time_step));
    if (v[1] >= 0) {
        L->scene->time_step_line = L->tokens[v[1]].line;
        L->scene->time_step_column = L->tokens[v[1]].column;
    }
    WITH_KEY(L, status, "iterations", v[2], read_integer(L, v[2], 0, NO_LIMIT, "", &L->scene->iterations));
    WITH_KEY(L, status, "frame_every", v[3], read_integer(L, v[3], 1, NO_LIMIT, "", &L->scene->frame_every));
    WITH_KEY(L, status, "substeps", v[4], read_substeps(L, v[4], &def->substeps));
    if (v[5] >= 0) {
        WITH_KEY(L, boundary_ok, "boundary", v[5],
                 read_choice(L, v[5], boundaries, 2, "\"inward\" or \"zeroed\"", &boundary));
        def->boundary = boundary == 0 ? DRAPE_BOUNDARY_INWARD : DRAPE_BOUNDARY_ZEROED;
    }
    WITH_KEY(L, status, "pins", v[6], read_constraints(L, v[6], ITEM_PIN));
    WITH_KEY(L, status, "forces", v[7], read_constraints(L, v[7], ITEM_FORCE));
    WITH_KEY(L, status, "solver_tolerance", v[8], read_tolerance(L, v[8], &def->solver_tolerance));
    WITH_KEY(L, status, "solver_iterations", v[9], read_int32(L, v[9], 1, 100000, "", &def->solver_iterations));
    WITH_KEY(L, status, "newton_tolerance", v[10], read_tolerance(L, v[10], &def->newton_tolerance));
    WITH_KEY(L, status, "newton_iterations", v[11], read_int32(L, v[11], 1, 1000, "", &def->newton_iterations));
    WITH_KEY(L, status, "tethers", v[12], read_boolean(L, v[12], &def->tethers));
    WITH_KEY(L, status, "self_collision", v[13], read_boolean(L, v[13], &def->self_collision));
    WITH_KEY(L, status, "strain_limit", v[15], read_real(L, v[15], NON_NEGATIVE, &def->strain_limit));
    WITH_KEY(L, status, "strain_retry", v[16], read_boolean(L, v[16], &def->strain_retry));
    if (v[17] >= 0) {
        WITH_KEY(L, status, "geometry", v[17], read_choice(L, v[17], geometries, 2, "\"paper\" or \"centred\"", &geometry_choice));
        def->geometry = geometry_choice == 0 ? DRAPE_GEOMETRY_PAPER : DRAPE_GEOMETRY_CENTRED;
    }
    /* The choices in the order of the DRAPE_IMPLICIT_* values (0 to 3). */
    WITH_KEY(L, status, "implicit_scheme", v[18],
             read_choice(L, v[18], schemes, 4, "\"backward_euler\", \"bdf2\", \"projected\" or \"bdf2_projected\"",
                         &def->implicit_scheme));
    /* Tethers hold free nodes to pins: with none in the file they would hold nothing. */
    if (status == DRAPE_SCENE_OK && v[12] >= 0 && def->tethers && L->records[ITEM_PIN] == 0) {
        status = fail_key(L, "tethers", v[12], "tethers need at least one pin in simulation.pins (they hold free nodes within reach of pinned ones)");
    }
    /* Said at the key rather than left to the core's refusal: one Newton step cannot hold tethers. */
    if (status == DRAPE_SCENE_OK && v[11] >= 0 && def->tethers && def->integrator == DRAPE_INTEGRATOR_IMPLICIT &&
        def->newton_iterations < 2) {
        status = fail_key(L, "newton_iterations", v[11], drape_message_string(DRAPE_MESSAGE_TETHERS_NEWTON));
    }
    return status != DRAPE_SCENE_OK ? status : boundary_ok;
}

static drape_scene_result read_root(loader* L) {
    static const char* const names[] = {"format", "description", "surface", "environment", "simulation"};
    static const char* const formats[] = {DRAPE_SCENE_FORMAT};
    int32_t v[5];
    int32_t format = 0;
    drape_scene_result status = scan_object(L, 0, names, 5, v);
    if (status != DRAPE_SCENE_OK) {
        return status;
    }
    if (v[0] < 0) {
        status = fail_missing(L, 0, "format", " (expected \"format\": \"" DRAPE_SCENE_FORMAT "\")");
    }
    WITH_KEY(L, status, "format", v[0], read_choice(L, v[0], formats, 1, "\"" DRAPE_SCENE_FORMAT "\"", &format));
    if (v[1] >= 0 && L->tokens[v[1]].type != DRAPE_JSON_STRING) {
        WITH_KEY(L, status, "description", v[1], fail_expected(L, v[1], "a string"));
    }
    L->m = L->scene->surface_def.resolution[0];
    L->n = L->scene->surface_def.resolution[1];
    L->grid_known = 1;
    WITH_KEY(L, status, "surface", v[2], read_surface(L, v[2]));
    WITH_KEY(L, status, "environment", v[3], read_environment(L, v[3]));
    WITH_KEY(L, status, "simulation", v[4], read_simulation(L, v[4]));
    return status;
}

/* ---- public functions ---- */

/* Each token may become one constraint item and one motion key at most. */
static size_t bytes_per_token(void) {
    return sizeof(drape_json_token) + sizeof(item) + sizeof(motion_key);
}

/* A collider takes at least 7 tokens ({"shape": "plane", "point": [...], ...} takes 13, a sphere
 * 10) and a keyframe 8, so these capacities can never run out before the tokens do. */
static size_t collider_capacity_for(size_t tokens) { return tokens / 7 + 1; }
static size_t key_capacity_for(size_t tokens) { return tokens / 8 + 1; }

static size_t align8(size_t bytes) { return (bytes + 7) & ~(size_t)7; }

static size_t workspace_bytes_for(size_t tokens) {
    return align8(tokens * bytes_per_token()) + align8(collider_capacity_for(tokens) * sizeof(scene_collider)) +
           key_capacity_for(tokens) * sizeof(motion_key);
}

static drape_scene_result json_failure(drape_scene_error* error, const drape_json_error* json) {
    if (error != NULL) {
        error->result = DRAPE_SCENE_ERROR_SYNTAX;
        error->line = json->line;
        error->column = json->column;
        error->path[0] = '\0';
        snprintf(error->message, sizeof error->message, "%s", json->message);
    }
    return DRAPE_SCENE_ERROR_SYNTAX;
}

static drape_scene_result argument_failure(drape_scene_error* error, const char* message) {
    if (error != NULL) {
        error->result = DRAPE_SCENE_ERROR_INVALID_ARGUMENT;
        snprintf(error->message, sizeof error->message, "%s", message);
    }
    return DRAPE_SCENE_ERROR_INVALID_ARGUMENT;
}

drape_scene_result drape_scene_workspace_size(const char* text, size_t length, size_t* bytes,
                                              drape_scene_error* error) {
    drape_json_error json;
    size_t count = 0;
    clear_error(error);
    if ((text == NULL && length > 0) || bytes == NULL) {
        return argument_failure(error, "text or bytes is NULL");
    }
    *bytes = 0;
    if (drape_json_parse(text, length, DRAPE_SCENE_MAX_DEPTH, NULL, 0, &count, &json) != DRAPE_JSON_OK) {
        return json_failure(error, &json);
    }
    *bytes = workspace_bytes_for(count);
    return DRAPE_SCENE_OK;
}

/* Sorts the recorded errors by line and column (stable: the loader's order breaks ties). */
static void sort_errors(drape_scene_error* errors, int32_t count) {
    int32_t i;
    for (i = 1; i < count; i++) {
        drape_scene_error moving = errors[i];
        int32_t j = i;
        while (j > 0 && (errors[j - 1].line > moving.line ||
                         (errors[j - 1].line == moving.line && errors[j - 1].column > moving.column))) {
            errors[j] = errors[j - 1];
            j--;
        }
        errors[j] = moving;
    }
}

/* Both public parse functions: errors[0..capacity) receive the problems, *found counts them. */
static drape_scene_result parse_scene(const char* text, size_t length, void* workspace, size_t workspace_bytes,
                                      drape_scene* scene, drape_scene_error* errors, int32_t capacity,
                                      int32_t* found) {
    loader L;
    drape_json_error json;
    drape_json_token* tokens = (drape_json_token*)workspace;
    size_t token_capacity = workspace_bytes / bytes_per_token();
    size_t count = 0;
    drape_json_result parsed;
    drape_scene_result result;
    drape_scene_error* first = capacity > 0 ? errors : NULL;
    int32_t i;
    for (i = 0; i < capacity; i++) {
        clear_error(&errors[i]);
    }
    *found = 1; /* every early return below reports one problem */
    if ((text == NULL && length > 0) || scene == NULL || (workspace == NULL && workspace_bytes > 0)) {
        return argument_failure(first, "text, workspace or scene is NULL");
    }
    if ((uintptr_t)workspace % DRAPE_SCENE_WORKSPACE_ALIGNMENT != 0) {
        return argument_failure(first, "the workspace is not aligned to DRAPE_SCENE_WORKSPACE_ALIGNMENT");
    }
    memset(scene, 0, sizeof *scene);
    parsed = drape_json_parse(text, length, DRAPE_SCENE_MAX_DEPTH, workspace != NULL ? tokens : NULL, token_capacity,
                              &count, &json);
    if (parsed == DRAPE_JSON_ERROR_TOO_MANY_TOKENS || (parsed == DRAPE_JSON_OK && (workspace == NULL || workspace_bytes < workspace_bytes_for(count)))) {
        if (first != NULL) {
            first->result = DRAPE_SCENE_ERROR_BUFFER_TOO_SMALL;
            snprintf(first->message, sizeof first->message, "the workspace needs %lu bytes, it has %lu",
                     (unsigned long)workspace_bytes_for(count), (unsigned long)workspace_bytes);
        }
        return DRAPE_SCENE_ERROR_BUFFER_TOO_SMALL;
    }
    if (parsed != DRAPE_JSON_OK) {
        return json_failure(first, &json);
    }
    *found = 0;
    memset(&L, 0, sizeof L);
    L.text = text;
    L.tokens = tokens;
    L.items = (item*)(void*)(tokens + count);
    L.item_capacity = (int32_t)count;
    L.colliders = (scene_collider*)(void*)((unsigned char*)workspace + align8(count * bytes_per_token()));
    L.collider_capacity = (int32_t)collider_capacity_for(count);
    L.keys = (motion_key*)(void*)((unsigned char*)L.colliders +
                                  align8(collider_capacity_for(count) * sizeof(scene_collider)));
    L.key_capacity = (int32_t)key_capacity_for(count);
    L.scene = scene;
    L.errors = errors;
    L.error_capacity = capacity;
    scene->world_def = drape_default_world_def();
    scene->surface_def = drape_default_surface_def();
    scene->time_step = (drape_real)0.001;
    scene->iterations = 20000;
    scene->frame_every = 50;
    scene->resolution_line = 1;
    scene->resolution_column = 1;
    scene->time_step_line = 1;
    scene->time_step_column = 1;
    result = read_root(&L);
    *found = L.error_count;
    if (L.error_count > 0) {
        return L.fatal != DRAPE_SCENE_OK ? L.fatal : DRAPE_SCENE_ERROR_SCENE;
    }
    if (result != DRAPE_SCENE_OK) {
        return result; /* not reached: every failure records an error */
    }
    scene->world_def.surface_capacity = 1;
    scene->world_def.node_capacity = (uint32_t)(L.m * L.n);
    scene->world_def.constraint_capacity = (uint32_t)(L.records[ITEM_PIN] + L.records[ITEM_FORCE]);
    scene->pin_count = (int32_t)L.records[ITEM_PIN];
    scene->force_count = (int32_t)L.records[ITEM_FORCE];
    scene->internal_items = L.items;
    scene->internal_item_count = L.item_count;
    scene->world_def.collider_capacity = (uint32_t)L.collider_count;
    scene->collider_count = L.collider_count;
    scene->internal_colliders = L.colliders;
    scene->internal_keys = L.keys;
    scene->moving_pin_count = L.moving_pins;
    return DRAPE_SCENE_OK;
}

drape_scene_result drape_scene_parse(const char* text, size_t length, void* workspace, size_t workspace_bytes,
                                     drape_scene* scene, drape_scene_error* error) {
    int32_t found = 0;
    return parse_scene(text, length, workspace, workspace_bytes, scene, error, error != NULL ? 1 : 0, &found);
}

drape_scene_result drape_scene_parse_all_errors(const char* text, size_t length, void* workspace,
                                                size_t workspace_bytes, drape_scene* scene,
                                                drape_scene_error* errors, int32_t capacity, int32_t* error_count) {
    int32_t found = 0;
    drape_scene_result result;
    if (errors == NULL || capacity < 0) {
        capacity = 0;
    }
    result = parse_scene(text, length, workspace, workspace_bytes, scene, errors, capacity, &found);
    if (result == DRAPE_SCENE_OK) {
        found = 0;
    }
    sort_errors(errors, found < capacity ? found : capacity);
    if (error_count != NULL) {
        *error_count = found;
    }
    return result;
}

static drape_scene_result build_failure(const drape_scene* scene, drape_scene_error* error, drape_scene_result result,
                                        drape_result core, const char* path, const char* message) {
    if (error != NULL) {
        error->result = result;
        error->core_result = (int32_t)core;
        error->line = scene->resolution_line;
        error->column = scene->resolution_column;
        snprintf(error->path, sizeof error->path, "%s", path);
        snprintf(error->message, sizeof error->message, "%s", message);
    }
    return result;
}

/* The rotation f of the way from q0 to q1 (unit quaternions) on the shortest arc: q and -q are
 * the same rotation, so the one nearer q0 is taken. */
static void slerp(const double* q0, const double* q1, double f, double* out) {
    double d = q0[0] * q1[0] + q0[1] * q1[1] + q0[2] * q1[2] + q0[3] * q1[3];
    double sign = 1;
    double w0 = 1 - f;
    double w1 = f;
    double length = 0;
    int32_t i;
    if (d < 0) {
        d = -d;
        sign = -1;
    }
    /* Nearly parallel: the sine weights lose their digits, and the straight line is as good. */
    if (d < 0.9995) {
        const double angle = acos(d);
        w0 = sin((1 - f) * angle) / sin(angle);
        w1 = sin(f * angle) / sin(angle);
    }
    for (i = 0; i < 4; i++) {
        out[i] = w0 * q0[i] + sign * w1 * q1[i];
        length += out[i] * out[i];
    }
    length = sqrt(length);
    for (i = 0; i < 4; i++) {
        out[i] /= length;
    }
}

/* A motion at time t: the offset linear between keys and the rotation by slerp, the first key's
 * before it, the last key's after it. */
static void motion_at(const motion_key* keys, int32_t count, double t, double offset[3], double rotation[4]) {
    int32_t a;
    int32_t i = 0;
    if (t <= keys[0].time || count == 1) {
        memcpy(offset, keys[0].offset, sizeof keys[0].offset);
        memcpy(rotation, keys[0].rotation, sizeof keys[0].rotation);
        return;
    }
    if (t >= keys[count - 1].time) {
        memcpy(offset, keys[count - 1].offset, sizeof keys[0].offset);
        memcpy(rotation, keys[count - 1].rotation, sizeof keys[0].rotation);
        return;
    }
    while (i + 1 < count && keys[i + 1].time <= t) {
        i++;
    }
    {
        const double f = (t - keys[i].time) / (keys[i + 1].time - keys[i].time);
        for (a = 0; a < 3; a++) {
            offset[a] = keys[i].offset[a] + f * (keys[i + 1].offset[a] - keys[i].offset[a]);
        }
        slerp(keys[i].rotation, keys[i + 1].rotation, f, rotation);
    }
}

/* The row-major matrix of a unit quaternion (x, y, z, w). */
static void quaternion_matrix(const double* q, double m[9]) {
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    m[0] = 1 - 2 * (y * y + z * z);
    m[1] = 2 * (x * y - z * w);
    m[2] = 2 * (x * z + y * w);
    m[3] = 2 * (x * y + z * w);
    m[4] = 1 - 2 * (x * x + z * z);
    m[5] = 2 * (y * z - x * w);
    m[6] = 2 * (x * z - y * w);
    m[7] = 2 * (y * z + x * w);
    m[8] = 1 - 2 * (x * x + y * y);
}

/* Where a motion takes point p at time t: pivot + R (p - pivot) + offset. A motion that never
 * turns gives p + offset, rounded as it was before rotations existed. */
static void motion_point(const motion* mo, const motion_key* keys, const double* p, double t, double out[3]) {
    double offset[3];
    double q[4];
    int32_t a;
    motion_at(keys + mo->first, mo->count, t, offset, q);
    if (!mo->turns) {
        for (a = 0; a < 3; a++) {
            out[a] = p[a] + offset[a];
        }
        return;
    }
    {
        double m[9];
        double d[3];
        quaternion_matrix(q, m);
        for (a = 0; a < 3; a++) {
            d[a] = p[a] - mo->pivot[a];
        }
        for (a = 0; a < 3; a++) {
            out[a] = mo->pivot[a] + m[3 * a] * d[0] + m[3 * a + 1] * d[1] + m[3 * a + 2] * d[2] + offset[a];
        }
    }
}

/* Where a moving pin of node [k, l] sits at time t: its target (or the rest position, computed as
 * the core computes it) carried by the pin's motion. */
static void motion_target(const drape_scene* scene, const item* it, int32_t k, int32_t l, double t, drape_real out[3]) {
    const drape_surface_def* def = &scene->surface_def;
    double base[3];
    double moved[3];
    int32_t a;
    for (a = 0; a < 3; a++) {
        drape_real b = it->vector[a];
        if (!it->has_target) {
            const drape_real h1 = def->size[0] / (drape_real)(def->resolution[0] - 1);
            const drape_real h2 = def->size[1] / (drape_real)(def->resolution[1] - 1);
            const drape_real u = h1 * (drape_real)k, v = h2 * (drape_real)l;
            b = def->origin[a] + u * def->axis1[a] + v * def->axis2[a];
        }
        base[a] = (double)b;
    }
    motion_point(&it->motion, (const motion_key*)scene->internal_keys, base, t, moved);
    for (a = 0; a < 3; a++) {
        out[a] = (drape_real)moved[a];
    }
}

static drape_result add_record(const drape_scene* scene, drape_world* world, drape_surface_id surface_id,
                               const item* it, int32_t k, int32_t l) {
    if (it->kind == ITEM_PIN) {
        drape_pin_def pin = drape_default_pin_def();
        pin.node[0] = k;
        pin.node[1] = l;
        pin.from = it->from;
        pin.until = it->until;
        pin.has_target = it->has_target;
        memcpy(pin.target, it->vector, sizeof pin.target);
        if (it->motion.count > 0) {
            /* A moving pin starts where its motion is at time 0. */
            pin.has_target = 1;
            motion_target(scene, it, k, l, 0.0, pin.target);
        }
        return drape_surface_add_pin(world, surface_id, &pin);
    } else {
        drape_force_def force = drape_default_force_def();
        force.node[0] = k;
        force.node[1] = l;
        force.from = it->from;
        force.until = it->until;
        memcpy(force.force, it->vector, sizeof force.force);
        return drape_surface_add_force(world, surface_id, &force);
    }
}

drape_scene_result drape_scene_build(const drape_scene* scene, void* memory, size_t bytes, drape_world** out_world,
                                     drape_surface_id* out_surface, drape_scene_error* error) {
    const item* items;
    drape_world* world = NULL;
    drape_surface_id surface_id;
    drape_result r;
    size_t needed;
    int32_t i;
    char message[256];
    clear_error(error);
    if (out_world != NULL) {
        *out_world = NULL;
    }
    if (out_surface != NULL) {
        memset(out_surface, 0, sizeof *out_surface);
    }
    if (scene == NULL || out_world == NULL || out_surface == NULL || scene->internal_items == NULL) {
        return argument_failure(error, "scene, out_world or out_surface is NULL, or the scene was not parsed");
    }
    items = (const item*)scene->internal_items;
    needed = drape_world_memory_size(&scene->world_def);
    if (memory == NULL || bytes < needed) {
        snprintf(message, sizeof message,
                 "the world of this %ld x %ld grid needs %lu bytes of memory, but the block has %lu",
                 (long)scene->surface_def.resolution[0], (long)scene->surface_def.resolution[1],
                 (unsigned long)needed, (unsigned long)(memory == NULL ? 0 : bytes));
        return build_failure(scene, error, DRAPE_SCENE_ERROR_OUT_OF_MEMORY, DRAPE_ERROR_OUT_OF_MEMORY,
                             "surface.resolution", message);
    }
    r = drape_world_create(&scene->world_def, memory, bytes, &world);
    if (r != DRAPE_OK) {
        snprintf(message, sizeof message, "the core could not create the world: %s", drape_result_string(r));
        return build_failure(scene, error, r == DRAPE_ERROR_OUT_OF_MEMORY ? DRAPE_SCENE_ERROR_OUT_OF_MEMORY
                                                                          : DRAPE_SCENE_ERROR_CORE,
                             r, "environment", message);
    }
    r = drape_surface_create(world, &scene->surface_def, &surface_id);
    if (r != DRAPE_OK) {
        int32_t why = DRAPE_MESSAGE_NONE;
        /* The core's reason (a stiffness past what the real resolves, a thickness too large) names the limit. */
        drape_world_last_message(world, &why);
        drape_world_destroy(world);
        snprintf(message, sizeof message, "the core could not create the surface: %s (%s)", drape_result_string(r),
                 drape_message_string(why));
        return build_failure(scene, error, r == DRAPE_ERROR_OUT_OF_MEMORY ? DRAPE_SCENE_ERROR_OUT_OF_MEMORY
                                                                          : DRAPE_SCENE_ERROR_CORE,
                             r, "surface", message);
    }
    for (i = 0; i < scene->internal_item_count && r == DRAPE_OK; i++) {
        const item* it = &items[i];
        int32_t j;
        if (it->set == SET_NODE) {
            r = add_record(scene, world, surface_id, it, it->k, it->l);
        } else if (it->set == SET_ROW) {
            for (j = 0; j < scene->surface_def.resolution[0] && r == DRAPE_OK; j++) {
                r = add_record(scene, world, surface_id, it, j, it->l);
            }
        } else {
            for (j = 0; j < scene->surface_def.resolution[1] && r == DRAPE_OK; j++) {
                r = add_record(scene, world, surface_id, it, it->k, j);
            }
        }
    }
    if (r != DRAPE_OK) {
        drape_world_destroy(world);
        snprintf(message, sizeof message, "the core could not add a pin or force: %s", drape_result_string(r));
        return build_failure(scene, error, DRAPE_SCENE_ERROR_CORE, r, "simulation", message);
    }
    for (i = 0; i < scene->collider_count && r == DRAPE_OK; i++) {
        drape_collider_id collider_id;
        r = drape_collider_create(world, &((const scene_collider*)scene->internal_colliders)[i].def, &collider_id);
    }
    if (r == DRAPE_OK) {
        r = drape_scene_move_colliders(scene, world, 0.0) == DRAPE_SCENE_OK ? DRAPE_OK : DRAPE_ERROR_INVALID_ARGUMENT;
    }
    if (r != DRAPE_OK) {
        int32_t why = DRAPE_MESSAGE_NONE;
        drape_world_last_message(world, &why);
        drape_world_destroy(world);
        snprintf(message, sizeof message, "the core could not create a collider: %s (%s)", drape_result_string(r),
                 drape_message_string(why));
        return build_failure(scene, error, DRAPE_SCENE_ERROR_CORE, r, "environment.colliders", message);
    }
    *out_world = world;
    *out_surface = surface_id;
    return DRAPE_SCENE_OK;
}

drape_scene_result drape_scene_move_colliders(const drape_scene* scene, drape_world* world, double time) {
    drape_collider_id ids[DRAPE_SCENE_MAX_COLLIDERS];
    size_t count = 0;
    int32_t i;
    const scene_collider* colliders;
    const motion_key* keys;
    if (scene == NULL || world == NULL || scene->collider_count < 0 || scene->collider_count > DRAPE_SCENE_MAX_COLLIDERS ||
        (scene->collider_count > 0 && (scene->internal_colliders == NULL || scene->internal_keys == NULL))) {
        return DRAPE_SCENE_ERROR_INVALID_ARGUMENT;
    }
    if (scene->collider_count == 0) {
        return DRAPE_SCENE_OK;
    }
    colliders = (const scene_collider*)scene->internal_colliders;
    keys = (const motion_key*)scene->internal_keys;
    /* The scene's world made its colliders in file order and never destroys one, so its slots
     * list them in that order. */
    if (drape_world_get_colliders(world, ids, DRAPE_SCENE_MAX_COLLIDERS, &count) != DRAPE_OK ||
        count != (size_t)scene->collider_count) {
        return DRAPE_SCENE_ERROR_INVALID_ARGUMENT;
    }
    for (i = 0; i < scene->collider_count; i++) {
        const motion* mo = &colliders[i].motion;
        double offset[3];
        double q[4];
        drape_real translation[3];
        drape_real rotation[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        int32_t a;
        if (mo->count == 0) {
            continue;
        }
        motion_at(keys + mo->first, mo->count, time, offset, q);
        if (!mo->turns) {
            for (a = 0; a < 3; a++) {
                translation[a] = (drape_real)offset[a];
            }
        } else {
            /* x -> pivot + R (x - pivot) + offset is the pose (R, pivot - R pivot + offset). */
            double m[9];
            int32_t j;
            quaternion_matrix(q, m);
            for (j = 0; j < 9; j++) {
                rotation[j] = (drape_real)m[j];
            }
            for (a = 0; a < 3; a++) {
                translation[a] = (drape_real)(mo->pivot[a] -
                                              (m[3 * a] * mo->pivot[0] + m[3 * a + 1] * mo->pivot[1] +
                                               m[3 * a + 2] * mo->pivot[2]) +
                                              offset[a]);
            }
        }
        if (drape_collider_set_pose(world, ids[i], mo->turns ? rotation : NULL, translation) != DRAPE_OK) {
            return DRAPE_SCENE_ERROR_INVALID_ARGUMENT;
        }
    }
    return DRAPE_SCENE_OK;
}

drape_scene_result drape_scene_apply_motion(const drape_scene* scene, drape_world* world, drape_surface_id surface_id,
                                            double time, drape_scene_error* error) {
    const item* items;
    int32_t pin = 0;
    int32_t i;
    clear_error(error);
    if (scene == NULL || scene->internal_items == NULL || !(time >= 0) || !(time < HUGE_VAL)) {
        return argument_failure(error, "scene is NULL or not parsed, or time is not a finite number >= 0");
    }
    items = (const item*)scene->internal_items;
    for (i = 0; i < scene->internal_item_count; i++) {
        const item* it = &items[i];
        const int32_t count = it->set == SET_NODE ? 1 : (it->set == SET_ROW ? scene->surface_def.resolution[0]
                                                                           : scene->surface_def.resolution[1]);
        int32_t j;
        if (it->kind != ITEM_PIN) {
            continue;
        }
        for (j = 0; j < count && it->motion.count > 0; j++) {
            const int32_t k = it->set == SET_NODE ? it->k : (it->set == SET_ROW ? j : it->k);
            const int32_t l = it->set == SET_NODE ? it->l : (it->set == SET_ROW ? it->l : j);
            drape_real target[3];
            drape_result r;
            motion_target(scene, it, k, l, time, target);
            r = drape_surface_set_pin_targets(world, surface_id, pin + j, 1, target);
            if (r != DRAPE_OK) {
                char message[256];
                snprintf(message, sizeof message, "the core refused a pin target: %s", drape_result_string(r));
                return build_failure(scene, error, DRAPE_SCENE_ERROR_CORE, r, "simulation.pins", message);
            }
        }
        pin += count;
    }
    return DRAPE_SCENE_OK;
}

size_t drape_scene_format_error(const drape_scene_error* error, const char* file, char* out, size_t capacity) {
    int n;
    if (error == NULL) {
        return 0;
    }
    if (file == NULL) {
        file = "scene";
    }
    if (error->line <= 0) {
        n = snprintf(out, capacity, "%s: %s", file, error->message);
    } else if (error->path[0] == '\0') {
        n = snprintf(out, capacity, "%s:%ld:%ld: %s", file, (long)error->line, (long)error->column, error->message);
    } else {
        n = snprintf(out, capacity, "%s:%ld:%ld: %s: %s", file, (long)error->line, (long)error->column, error->path,
                     error->message);
    }
    return n < 0 ? 0 : (size_t)n;
}

const char* drape_scene_result_string(drape_scene_result result) {
    switch (result) {
    case DRAPE_SCENE_OK: return "ok";
    case DRAPE_SCENE_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case DRAPE_SCENE_ERROR_SYNTAX: return "JSON syntax error";
    case DRAPE_SCENE_ERROR_SCENE: return "scene error";
    case DRAPE_SCENE_ERROR_BUFFER_TOO_SMALL: return "workspace too small";
    case DRAPE_SCENE_ERROR_OUT_OF_MEMORY: return "out of memory";
    case DRAPE_SCENE_ERROR_CORE: return "refused by the core";
    }
    return "unknown result";
}
