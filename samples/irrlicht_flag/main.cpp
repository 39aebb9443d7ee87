/* irrlicht_flag: the flag in wind (samples/scenes/flag_wind.json), or another scene, drawn by
 * Irrlicht's software renderer through the drape Irrlicht adapter, with the checks
 * `make engine-test` relies on:
 *   1. every frame, each vertex of the mesh buffer equals its node's drape position mirrored
 *      in z, Irrlicht being left-handed (tolerance 1e-5); normals are unit, UVs and colours as
 *      specified, and the front triangles wind clockwise about the normals (Irrlicht's fronts);
 *   2. at rest, a single-sided cloth is drawn when seen from the side its normals face and
 *      culled entirely from the other side (Irrlicht's culling agrees with the winding);
 *   3. the screenshot written to disk, read back, shows the cloth: a large share of the pixels
 *      in the box its vertices project into are cloth-red, and almost none outside the box are
 *      (the sky and the mast are not red).
 * A scene with colliders (environment.colliders, e.g. samples/scenes/cape.json) is drawn with
 * every collider as Irrlicht nodes (drape::irrlicht::ColliderSceneNode, posed every frame from
 * drape_collider_get_geometry; keyframed colliders and pins move through drape_scene_move_colliders
 * and drape_scene_apply_motion), the camera framing cloth and colliders from --view, and three
 * more checks:
 *   4. after every step, every node is at least 0.9 x the material's thickness outside every
 *      collider (signed distances written out here from the shapes' definitions);
 *   5. every frame, each vertex of the collider nodes, through the node's absolute transformation
 *      and mirrored back in z, lies on or inside the collider's current geometry read from drape,
 *      the vertices reach the collider's extent, and the nodes travel at least --min-travel;
 *   6. in the screenshot each collider's colour (sphere gold, capsule blue, box green, plane grey)
 *      fills part of the box the collider projects into and, but for planes, appears nowhere
 *      outside the boxes of the colliders of its shape.
 * Exit codes: 0 all checks passed; 1 usage, I/O or device error; 2 scene file error;
 * 3 simulation failure; 4 a check failed. MIT licence: see LICENSE. */
#include "drape_irrlicht.h"

#include <drape/drape.h>
#include <drape/drape_scene.h>
#include <drape/drape_vertex.h>

#include <irrlicht.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

using namespace irr;

namespace {

const double position_tolerance = 1e-5;
const double normal_tolerance = 1e-4;
const double uv_tolerance = 1e-6;
const double min_front_winding_fraction = 0.95;
const double min_bbox_coverage = 0.25;
const double max_outside_fraction = 0.001;
const u32 min_cloth_pixels = 2000;
const int red_margin = 8;
const video::SColor background(255, 190, 210, 230);
const video::SColor cloth_color(255, 200, 40, 30);

struct Options {
    const char* scene_path;
    const char* screenshot_path;
    long iterations;
    int steps_per_frame;
    u32 width;
    u32 height;
    video::E_DRIVER_TYPE driver;
    double view[3]; // scenes with colliders: the direction the camera looks from, in drape's frame
    double min_travel; // scenes with colliders: the collider nodes must move at least this far, m
};

struct Simulation {
    void* memory;
    drape_world* world;
    drape_surface_id surface;
    drape_real time_step;
    int node_count;
    int resolution[2];
    drape_scene scene;                // kept for the colliders' and pins' motion keyframes
    std::vector<uint64_t> workspace;  // the scene lives in it
    drape_real thickness;             // the surface's material thickness (collision distance)
    Simulation() : memory(0), world(0), surface(), time_step(0), node_count(0), scene(), thickness(0)
    {
        resolution[0] = resolution[1] = 0;
    }
};

struct VertexCheck {
    double max_position_error;
    double max_normal_error;
    double max_uv_error;
    u32 wrong_colors;
    double front_winding_fraction;
    long frames_checked;
};

struct PixelCount {
    core::rect<s32> box;
    u32 inside;
    u32 outside;
    u32 box_area;
    u32 outside_area;
};

void usage()
{
    std::fprintf(stderr,
                 "usage: irrlicht_flag [SCENE.json] --screenshot FILE [--iterations N] [--steps-per-frame N]\n"
                 "                     [--size WIDTHxHEIGHT] [--driver burnings|software] [--view DX,DY,DZ]\n"
                 "                     [--min-travel METRES]\n");
}

bool parse_options(int argc, char** argv, Options* o)
{
    o->scene_path = "samples/scenes/flag_wind.json";
    o->screenshot_path = 0;
    o->iterations = 1500;
    o->steps_per_frame = 10;
    o->width = 640;
    o->height = 480;
    o->driver = video::EDT_BURNINGSVIDEO;
    o->view[0] = 0.9; // from the right (+x), behind (-z) and above
    o->view[1] = 0.3;
    o->view[2] = -0.45;
    o->min_travel = 0;
    for (int i = 1; i < argc; ++i) {
        const char* a = argv[i];
        const bool has_value = i + 1 < argc;
        if (std::strcmp(a, "--screenshot") == 0 && has_value) {
            o->screenshot_path = argv[++i];
        } else if (std::strcmp(a, "--iterations") == 0 && has_value) {
            o->iterations = std::strtol(argv[++i], 0, 10);
            if (o->iterations < 0) return false;
        } else if (std::strcmp(a, "--steps-per-frame") == 0 && has_value) {
            o->steps_per_frame = (int)std::strtol(argv[++i], 0, 10);
            if (o->steps_per_frame < 1) return false;
        } else if (std::strcmp(a, "--size") == 0 && has_value) {
            unsigned w = 0, h = 0;
            if (std::sscanf(argv[++i], "%ux%u", &w, &h) != 2 || w < 16 || h < 16 || w > 8192 || h > 8192) return false;
            o->width = w;
            o->height = h;
        } else if (std::strcmp(a, "--driver") == 0 && has_value) {
            const char* d = argv[++i];
            if (std::strcmp(d, "burnings") == 0) o->driver = video::EDT_BURNINGSVIDEO;
            else if (std::strcmp(d, "software") == 0) o->driver = video::EDT_SOFTWARE;
            else return false;
        } else if (std::strcmp(a, "--view") == 0 && has_value) {
            double* v = o->view;
            if (std::sscanf(argv[++i], "%lf,%lf,%lf", &v[0], &v[1], &v[2]) != 3 ||
                !(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > 1e-12))
                return false;
        } else if (std::strcmp(a, "--min-travel") == 0 && has_value) {
            o->min_travel = std::strtod(argv[++i], 0);
            if (!(o->min_travel >= 0)) return false;
        } else if (a[0] != '-') {
            o->scene_path = a;
        } else {
            return false;
        }
    }
    return o->screenshot_path != 0;
}

bool read_file(const char* path, std::vector<char>* text)
{
    std::FILE* f = std::fopen(path, "rb");
    if (f == 0) return false;
    char chunk[4096];
    size_t got;
    while ((got = std::fread(chunk, 1, sizeof chunk, f)) > 0) text->insert(text->end(), chunk, chunk + got);
    const bool ok = std::ferror(f) == 0;
    std::fclose(f);
    return ok;
}

/// Loads a drape-scene/1 file and builds its world; returns an exit code (0 on success).
int load_scene(const char* path, Simulation* sim)
{
    std::vector<char> text;
    if (!read_file(path, &text)) {
        std::fprintf(stderr, "irrlicht_flag: %s: cannot read the scene file\n", path);
        return 1;
    }
    drape_scene_error error;
    size_t workspace_bytes = 0;
    drape_scene_result sr = drape_scene_workspace_size(text.data(), text.size(), &workspace_bytes, &error);
    // uint64_t storage keeps the workspace aligned to DRAPE_SCENE_WORKSPACE_ALIGNMENT.
    std::vector<uint64_t>& workspace = sim->workspace;
    workspace.assign(workspace_bytes / sizeof(uint64_t) + 1, 0);
    drape_scene& scene = sim->scene;
    if (sr == DRAPE_SCENE_OK) {
        sr = drape_scene_parse(text.data(), text.size(), workspace.data(), workspace.size() * sizeof(uint64_t),
                               &scene, &error);
    }
    if (sr == DRAPE_SCENE_OK) {
        const size_t bytes = drape_world_memory_size(&scene.world_def);
        if (posix_memalign(&sim->memory, DRAPE_MEMORY_ALIGNMENT, bytes) != 0) {
            std::fprintf(stderr, "irrlicht_flag: out of memory for the world (%zu bytes)\n", bytes);
            return 1;
        }
        sr = drape_scene_build(&scene, sim->memory, bytes, &sim->world, &sim->surface, &error);
    }
    if (sr != DRAPE_SCENE_OK) {
        char line[512];
        drape_scene_format_error(&error, path, line, sizeof line);
        std::fprintf(stderr, "irrlicht_flag: %s\n", line);
        return 2;
    }
    drape_surface_info info;
    drape_surface_get_info(sim->world, sim->surface, &info);
    sim->time_step = scene.time_step;
    sim->thickness = scene.surface_def.material.thickness;
    sim->node_count = info.node_count;
    sim->resolution[0] = info.resolution[0];
    sim->resolution[1] = info.resolution[1];
    return 0;
}

/// Records the largest of an error and the errors so far; NaN counts as huge.
void track(double error, double* worst)
{
    if (error != error) error = 1e30;
    if (error > *worst) *worst = error;
}

/// Compares the mesh buffer with the surface: positions, unit normals, back copies, UVs,
/// colours and winding. The expected Irrlicht position is written out here, independently of
/// the adapter: Irrlicht is drape mirrored in z (left-handed, z into the screen), in metres.
void check_vertices(drape::irrlicht::ClothMeshBuffer& cloth, const Simulation& sim, VertexCheck* check)
{
    std::vector<drape_real> xyz(3 * (size_t)sim.node_count);
    drape_surface_get_positions(sim.world, sim.surface, xyz.data(), xyz.size());
    const drape_vertex_desc& desc = cloth.getDesc();
    const scene::SMeshBuffer* mb = cloth.getMeshBuffer();
    const video::S3DVertex* v = mb->Vertices.const_pointer();
    const u32 copies = desc.two_sided ? 2 : 1;
    const int m = sim.resolution[0], n = sim.resolution[1];
    for (int node = 0; node < sim.node_count; ++node) {
        const drape_real* p = &xyz[3 * (size_t)node];
        const core::vector3df expected((f32)p[0], (f32)p[1], (f32)-p[2]);
        track((drape::irrlicht::to_irrlicht(desc.convention, p) - expected).getLength(), &check->max_position_error);
        const int k = node % m, l = node / m;
        // UV origin top-left with the image upright: u grows with k, v = 0 on the last row l = n - 1.
        const core::vector2df uv((f32)k / (f32)(m - 1), 1.0f - (f32)l / (f32)(n - 1));
        for (u32 c = 0; c < copies; ++c) {
            const u32 i = (u32)node * copies + c;
            const core::vector3df d = v[i].Pos - expected;
            track(std::fmax(std::fabs(d.X), std::fmax(std::fabs(d.Y), std::fabs(d.Z))), &check->max_position_error);
            track(std::fabs(v[i].Normal.getLength() - 1.0), &check->max_normal_error);
            track(std::fmax(std::fabs(v[i].TCoords.X - uv.X), std::fabs(v[i].TCoords.Y - uv.Y)), &check->max_uv_error);
            if (v[i].Color != cloth_color) ++check->wrong_colors;
        }
        if (copies == 2) track((v[2 * node].Normal + v[2 * node + 1].Normal).getLength(), &check->max_normal_error);
    }
    // Front triangles come first; in a left-handed frame a clockwise triangle's right-hand cross
    // product points to the viewer, i.e. along the normals of its front-side vertices.
    const u32 front_triangles = mb->Indices.size() / 3 / copies;
    const u16* idx = mb->Indices.const_pointer();
    u32 agreeing = 0;
    for (u32 t = 0; t < front_triangles; ++t) {
        const u32 a = idx[3 * t], b = idx[3 * t + 1], c = idx[3 * t + 2];
        const core::vector3df face = (v[b].Pos - v[a].Pos).crossProduct(v[c].Pos - v[a].Pos);
        if (face.dotProduct(v[a].Normal + v[b].Normal + v[c].Normal) > 0) ++agreeing;
    }
    const double fraction = front_triangles > 0 ? (double)agreeing / front_triangles : 0.0;
    if (check->frames_checked == 0 || fraction < check->front_winding_fraction) check->front_winding_fraction = fraction;
    ++check->frames_checked;
}

/// The cloth is the only red thing in the picture: the sky is blue-grey and the mast grey.
bool is_cloth(const video::SColor& c)
{
    const int r = (int)c.getRed(), g = (int)c.getGreen(), b = (int)c.getBlue();
    return r >= 2 * g + red_margin && r >= 2 * b + red_margin;
}

/// The screen rectangle of the points added to it that are in front of the camera, clipped to the screen.
struct ScreenBox {
    scene::ISceneCollisionManager* collision;
    core::rect<s32> box{0, 0, 0, 0};
    bool any = false;

    explicit ScreenBox(scene::ISceneManager* smgr) : collision(smgr->getSceneCollisionManager()) {}
    void add(const core::vector3df& world)
    {
        const core::position2d<s32> p = collision->getScreenCoordinatesFrom3DPosition(world);
        if (p.X == -10000 && p.Y == -10000) return; // behind the camera
        if (!any) box = core::rect<s32>(p, p);
        else box.addInternalPoint(p);
        any = true;
    }
    core::rect<s32> clipped(u32 width, u32 height) const
    {
        core::rect<s32> result = box;
        result.LowerRightCorner += core::position2d<s32>(1, 1);
        result.clipAgainst(core::rect<s32>(0, 0, (s32)width, (s32)height));
        return result;
    }
};

/// The screen rectangle the cloth's vertices project into, clipped to the screen.
core::rect<s32> projected_box(scene::ISceneManager* smgr, const scene::SMeshBuffer* mb, u32 width, u32 height)
{
    ScreenBox box(smgr);
    for (u32 i = 0; i < mb->Vertices.size(); ++i) box.add(mb->Vertices[i].Pos);
    return box.clipped(width, height);
}

/// Counts cloth pixels inside box and outside box grown by a two-pixel margin.
PixelCount count_pixels(video::IImage* image, const core::rect<s32>& box)
{
    PixelCount count;
    count.box = box;
    count.inside = 0;
    count.outside = 0;
    count.box_area = 0;
    count.outside_area = 0;
    core::rect<s32> margin = box;
    margin.UpperLeftCorner -= core::position2d<s32>(2, 2);
    margin.LowerRightCorner += core::position2d<s32>(2, 2);
    const core::dimension2d<u32> size = image->getDimension();
    for (u32 y = 0; y < size.Height; ++y) {
        for (u32 x = 0; x < size.Width; ++x) {
            const core::position2d<s32> p((s32)x, (s32)y);
            const bool cloth = is_cloth(image->getPixel(x, y));
            if (box.isPointInside(p)) {
                ++count.box_area;
                if (cloth) ++count.inside;
            } else if (!margin.isPointInside(p)) {
                ++count.outside_area;
                if (cloth) ++count.outside;
            }
        }
    }
    return count;
}

void draw_frame(video::IVideoDriver* driver, scene::ISceneManager* smgr)
{
    driver->beginScene(true, true, background);
    smgr->drawAll();
    driver->endScene();
}

u32 count_cloth_pixels(video::IVideoDriver* driver)
{
    video::IImage* shot = driver->createScreenShot();
    if (shot == 0) return 0;
    const core::dimension2d<u32> size = shot->getDimension();
    u32 n = 0;
    for (u32 y = 0; y < size.Height; ++y)
        for (u32 x = 0; x < size.Width; ++x)
            if (is_cloth(shot->getPixel(x, y))) ++n;
    shot->drop();
    return n;
}

/// Check 2: a single-sided cloth at rest, seen from its front (drawn) and its back (culled).
bool check_culling(IrrlichtDevice* device, const Simulation& sim, u32* front_pixels, u32* back_pixels)
{
    video::IVideoDriver* driver = device->getVideoDriver();
    scene::ISceneManager* smgr = device->getSceneManager();
    drape::irrlicht::ClothOptions single;
    single.two_sided = false;
    single.color = cloth_color;
    scene::ICameraSceneNode* previous = smgr->getActiveCamera();
    drape::irrlicht::ClothSceneNode* node = drape::irrlicht::addClothSceneNode(smgr, sim.world, sim.surface, single);
    if (node == 0) return false;
    node->getMaterial(0).Lighting = false; // plain vertex colour: this check is about culling alone
    const scene::SMeshBuffer* mb = node->getCloth().getMeshBuffer();
    core::vector3df normal(0, 0, 0);
    for (u32 i = 0; i < mb->Vertices.size(); ++i) normal += mb->Vertices[i].Normal;
    normal.normalize();
    const core::vector3df centre = mb->getBoundingBox().getCenter();
    const f32 distance = 3.0f * mb->getBoundingBox().getExtent().getLength();
    scene::ICameraSceneNode* camera = smgr->addCameraSceneNode(0, centre + normal * distance, centre);
    camera->setFarValue(10 * distance);
    // Any up vector not parallel to the view direction will do.
    camera->setUpVector(std::fabs(normal.Y) < 0.9f ? core::vector3df(0, 1, 0) : core::vector3df(1, 0, 0));
    smgr->setActiveCamera(camera);
    draw_frame(driver, smgr);
    *front_pixels = count_cloth_pixels(driver);
    camera->setPosition(centre - normal * distance);
    camera->updateAbsolutePosition();
    draw_frame(driver, smgr);
    *back_pixels = count_cloth_pixels(driver);
    smgr->setActiveCamera(previous);
    camera->remove();
    node->remove();
    return true;
}

/* ---- colliders (scenes with environment.colliders) ---- */

const double clearance_factor = 0.9;      // every node stays >= 0.9 thickness from every collider
const double pose_tolerance = 1e-4;       // m: a collider node's vertices lie on or inside its collider
const double extent_tolerance = 0.02;     // share of the collider's size the nodes' extent may fall short by
const u32 min_collider_pixels = 150;      // pixels of a collider's colour inside the box it projects into

/// The colour each shape is drawn in: none is red, none is the sky's.
video::SColor collider_color(int32_t shape)
{
    switch (shape) {
    case DRAPE_COLLIDER_SPHERE: return video::SColor(255, 235, 185, 50);  // gold
    case DRAPE_COLLIDER_CAPSULE: return video::SColor(255, 60, 110, 210); // blue
    case DRAPE_COLLIDER_BOX: return video::SColor(255, 60, 170, 70);      // green
    default: return video::SColor(255, 150, 150, 150);                    // plane: grey
    }
}

/// Whether a pixel has the hue of a shape's colour (lit or unlit; the cloth, the sky and the other
/// shapes' colours do not pass).
bool is_collider_color(int32_t shape, const video::SColor& c)
{
    const int r = (int)c.getRed(), g = (int)c.getGreen(), b = (int)c.getBlue();
    switch (shape) {
    case DRAPE_COLLIDER_SPHERE: return r >= 2 * b + red_margin && g >= 2 * b + red_margin && 3 * g >= 2 * r;
    case DRAPE_COLLIDER_CAPSULE: return b >= 2 * r + red_margin && b >= g + red_margin;
    case DRAPE_COLLIDER_BOX: return g >= 2 * r + red_margin && g >= 2 * b + red_margin;
    default: {
        const int hi = std::max(r, std::max(g, b)), lo = std::min(r, std::min(g, b));
        return hi - lo <= 10 && hi >= 24;
    }
    }
}

const char* shape_name(int32_t shape)
{
    switch (shape) {
    case DRAPE_COLLIDER_SPHERE: return "sphere";
    case DRAPE_COLLIDER_CAPSULE: return "capsule";
    case DRAPE_COLLIDER_BOX: return "box";
    default: return "plane";
    }
}

/// Signed distance from p to a collider (negative inside), written out here from the shapes'
/// definitions in drape.h, independently of the core's contact code.
double signed_distance(const drape_collider_def& g, const double p[3])
{
    switch (g.shape) {
    case DRAPE_COLLIDER_PLANE: {
        double d = 0;
        for (int i = 0; i < 3; ++i) d += (p[i] - (double)g.point[i]) * (double)g.normal[i];
        return d;
    }
    case DRAPE_COLLIDER_SPHERE: {
        double d2 = 0;
        for (int i = 0; i < 3; ++i) d2 += (p[i] - (double)g.center[i]) * (p[i] - (double)g.center[i]);
        return std::sqrt(d2) - (double)g.radius;
    }
    case DRAPE_COLLIDER_CAPSULE: {
        double ab[3], ap[3], ab2 = 0, t = 0;
        for (int i = 0; i < 3; ++i) {
            ab[i] = (double)g.b[i] - (double)g.a[i];
            ap[i] = p[i] - (double)g.a[i];
            ab2 += ab[i] * ab[i];
            t += ap[i] * ab[i];
        }
        t = std::min(1.0, std::max(0.0, t / ab2));
        double d2 = 0;
        for (int i = 0; i < 3; ++i) d2 += (ap[i] - t * ab[i]) * (ap[i] - t * ab[i]);
        return std::sqrt(d2) - (double)g.radius;
    }
    default: { // box: the distance outside, or minus the depth inside
        double outside2 = 0, inside = -1e300;
        for (int a = 0; a < 3; ++a) {
            double q = 0;
            for (int i = 0; i < 3; ++i) q += (p[i] - (double)g.center[i]) * (double)g.axes[3 * a + i];
            const double d = std::fabs(q) - (double)g.half_extents[a];
            if (d > 0) outside2 += d * d;
            inside = std::max(inside, d);
        }
        return outside2 > 0 ? std::sqrt(outside2) : inside;
    }
    }
}

/// The collider's axis-aligned extent in drape's frame (not for planes).
void collider_bounds(const drape_collider_def& g, double low[3], double high[3])
{
    for (int i = 0; i < 3; ++i) {
        switch (g.shape) {
        case DRAPE_COLLIDER_SPHERE:
            low[i] = (double)g.center[i] - (double)g.radius;
            high[i] = (double)g.center[i] + (double)g.radius;
            break;
        case DRAPE_COLLIDER_CAPSULE:
            low[i] = std::min((double)g.a[i], (double)g.b[i]) - (double)g.radius;
            high[i] = std::max((double)g.a[i], (double)g.b[i]) + (double)g.radius;
            break;
        default: {
            double reach = 0;
            for (int a = 0; a < 3; ++a) reach += std::fabs((double)g.axes[3 * a + i]) * (double)g.half_extents[a];
            low[i] = (double)g.center[i] - reach;
            high[i] = (double)g.center[i] + reach;
        }
        }
    }
}

/// Irrlicht's point back in drape's frame: z negated (left-handed to right-handed), metres.
void irrlicht_to_drape(const core::vector3df& v, double p[3])
{
    p[0] = (double)v.X;
    p[1] = (double)v.Y;
    p[2] = -(double)v.Z;
}

struct ColliderCheck {
    double min_clearance;      // smallest signed distance of any node to any collider, after any step
    int32_t closest_shape;
    long steps_checked;
    double max_pose_error;     // largest distance of a collider node's vertex outside its collider
    double max_extent_shortfall; // largest share of a collider's size its nodes fall short of reaching
    long frames_checked;
    double max_travel;         // farthest any collider node moved from where it started, m
};

/// Check 4, after every step: each node is at least 0.9 thickness outside each collider.
void check_clearance(const Simulation& sim, const std::vector<drape_collider_id>& ids, ColliderCheck* check)
{
    std::vector<drape_real> xyz(3 * (size_t)sim.node_count);
    drape_surface_get_positions(sim.world, sim.surface, xyz.data(), xyz.size());
    for (size_t c = 0; c < ids.size(); ++c) {
        drape_collider_def g;
        if (drape_collider_get_geometry(sim.world, ids[c], &g) != DRAPE_OK) {
            check->min_clearance = -1e30;
            continue;
        }
        for (int node = 0; node < sim.node_count; ++node) {
            const double p[3] = {(double)xyz[3 * (size_t)node], (double)xyz[3 * (size_t)node + 1],
                                 (double)xyz[3 * (size_t)node + 2]};
            double d = signed_distance(g, p);
            if (d != d) d = -1e30;
            if ((check->steps_checked == 0 && c == 0 && node == 0) || d < check->min_clearance) {
                check->min_clearance = d;
                check->closest_shape = g.shape;
            }
        }
    }
    ++check->steps_checked;
}

/// Check 5, every frame: every vertex of each collider's Irrlicht nodes, taken through the node's
/// absolute transformation and mirrored back into drape's frame, lies on or inside the collider's
/// current geometry (read from drape), and the vertices reach its extent along each axis. Also
/// records how far the nodes travelled (--min-travel asks for motion).
void check_collider_nodes(const Simulation& sim, const std::vector<drape_collider_id>& ids,
                          const std::vector<drape::irrlicht::ColliderSceneNode*>& nodes,
                          const std::vector<core::vector3df>& start, ColliderCheck* check)
{
    for (size_t c = 0; c < nodes.size(); ++c) {
        drape_collider_def g; // read from drape here, not from the node
        if (drape_collider_get_geometry(sim.world, ids[c], &g) != DRAPE_OK) {
            check->max_pose_error = 1e30;
            continue;
        }
        double low[3] = {1e300, 1e300, 1e300}, high[3] = {-1e300, -1e300, -1e300};
        const core::array<scene::IMeshSceneNode*>& parts = nodes[c]->getParts();
        for (u32 k = 0; k < parts.size(); ++k) {
            const core::matrix4& to_world = parts[k]->getAbsoluteTransformation();
            scene::IMesh* mesh = parts[k]->getMesh();
            for (u32 b = 0; b < mesh->getMeshBufferCount(); ++b) {
                const scene::IMeshBuffer* mb = mesh->getMeshBuffer(b);
                for (u32 v = 0; v < mb->getVertexCount(); ++v) {
                    core::vector3df w = mb->getPosition(v);
                    to_world.transformVect(w);
                    double p[3];
                    irrlicht_to_drape(w, p);
                    const double d = signed_distance(g, p);
                    track(g.shape == DRAPE_COLLIDER_PLANE ? std::fabs(d) : d, &check->max_pose_error);
                    for (int i = 0; i < 3; ++i) {
                        low[i] = std::min(low[i], p[i]);
                        high[i] = std::max(high[i], p[i]);
                    }
                }
            }
        }
        if (g.shape != DRAPE_COLLIDER_PLANE) {
            double want_low[3], want_high[3];
            collider_bounds(g, want_low, want_high);
            double size = 0;
            for (int i = 0; i < 3; ++i) size = std::max(size, want_high[i] - want_low[i]);
            for (int i = 0; i < 3; ++i) {
                track((low[i] - want_low[i]) / size, &check->max_extent_shortfall);
                track((want_high[i] - high[i]) / size, &check->max_extent_shortfall);
            }
        }
        track((nodes[c]->getAbsolutePosition() - start[c]).getLength(), &check->max_travel);
    }
    ++check->frames_checked;
}

/// The screen rectangle a collider's nodes' vertices project into (those in front of the camera).
core::rect<s32> projected_collider_box(scene::ISceneManager* smgr, const drape::irrlicht::ColliderSceneNode* node,
                                       u32 width, u32 height)
{
    ScreenBox box(smgr);
    const core::array<scene::IMeshSceneNode*>& parts = node->getParts();
    for (u32 k = 0; k < parts.size(); ++k) {
        scene::IMesh* mesh = parts[k]->getMesh();
        for (u32 b = 0; b < mesh->getMeshBufferCount(); ++b) {
            const scene::IMeshBuffer* mb = mesh->getMeshBuffer(b);
            for (u32 v = 0; v < mb->getVertexCount(); ++v) {
                core::vector3df w = mb->getPosition(v);
                parts[k]->getAbsoluteTransformation().transformVect(w);
                box.add(w);
            }
        }
    }
    return box.clipped(width, height);
}

struct ColliderPixels {
    int32_t shape;
    core::rect<s32> box;
    u32 inside;       // pixels of the shape's colour inside its box
    u32 box_area;
    u32 outside;      // pixels of the shape's colour outside the boxes of every collider of that shape
};

/// Check 6: in the screenshot read back from disk, each collider's colour covers part of the box
/// it projects into, and (but for planes, whose square may reach behind the camera) appears
/// nowhere outside the boxes of the colliders of its shape.
std::vector<ColliderPixels> count_collider_pixels(video::IImage* image, scene::ISceneManager* smgr,
                                                  const std::vector<drape::irrlicht::ColliderSceneNode*>& nodes)
{
    const core::dimension2d<u32> size = image->getDimension();
    std::vector<ColliderPixels> out(nodes.size());
    for (size_t c = 0; c < nodes.size(); ++c) {
        out[c].shape = nodes[c]->getGeometry().shape;
        out[c].box = projected_collider_box(smgr, nodes[c], size.Width, size.Height);
        out[c].inside = out[c].box_area = out[c].outside = 0;
    }
    for (u32 y = 0; y < size.Height; ++y) {
        for (u32 x = 0; x < size.Width; ++x) {
            const video::SColor pixel = image->getPixel(x, y);
            const core::position2d<s32> p((s32)x, (s32)y);
            for (size_t c = 0; c < out.size(); ++c) {
                const bool ours = is_collider_color(out[c].shape, pixel);
                if (out[c].box.isPointInside(p)) {
                    ++out[c].box_area;
                    if (ours) ++out[c].inside;
                }
                if (!ours || out[c].shape == DRAPE_COLLIDER_PLANE) continue;
                bool in_any = false;
                for (size_t o = 0; o < out.size() && !in_any; ++o) {
                    if (out[o].shape != out[c].shape) continue;
                    core::rect<s32> margin = out[o].box;
                    margin.UpperLeftCorner -= core::position2d<s32>(2, 2);
                    margin.LowerRightCorner += core::position2d<s32>(2, 2);
                    in_any = margin.isPointInside(p);
                }
                if (!in_any) ++out[c].outside;
            }
        }
    }
    return out;
}

} // namespace

int main(int argc, char** argv)
{
    Options o;
    if (!parse_options(argc, argv, &o)) {
        usage();
        return 1;
    }
    Simulation sim;
    const int loaded = load_scene(o.scene_path, &sim);
    if (loaded != 0) return loaded;

    SIrrlichtCreationParameters params;
    params.DriverType = o.driver;
    params.WindowSize = core::dimension2d<u32>(o.width, o.height);
    params.Bits = 32;
    params.LoggingLevel = ELL_WARNING;
    IrrlichtDevice* device = createDeviceEx(params);
    if (device == 0) {
        std::fprintf(stderr, "irrlicht_flag: Irrlicht could not open a %ux%u window (no X display? run under xvfb-run)\n",
                     o.width, o.height);
        return 1;
    }
    device->setWindowCaption(sim.scene.collider_count > 0 ? L"drape: cloth and colliders (Irrlicht)"
                                                          : L"drape: flag in wind (Irrlicht)");
    video::IVideoDriver* driver = device->getVideoDriver();
    scene::ISceneManager* smgr = device->getSceneManager();

    u32 culled_front = 0, culled_back = 0;
    const bool culling_ran = check_culling(device, sim, &culled_front, &culled_back);

    drape::irrlicht::ClothOptions options;
    options.color = cloth_color;
    drape_result attached = DRAPE_OK;
    drape::irrlicht::ClothSceneNode* flag =
        drape::irrlicht::addClothSceneNode(smgr, sim.world, sim.surface, options, 0, -1, &attached);
    if (flag == 0) {
        std::fprintf(stderr, "irrlicht_flag: the cloth node could not be attached: %s\n", drape_result_string(attached));
        device->drop();
        return 3;
    }
    // Scenes with colliders: every collider drawn by Irrlicht's nodes, framed with the cloth.
    std::vector<drape_collider_id> collider_ids;
    std::vector<drape::irrlicht::ColliderSceneNode*> collider_nodes;
    std::vector<core::vector3df> collider_start;
    if (sim.scene.collider_count > 0) {
        size_t count = 0;
        collider_ids.resize((size_t)sim.scene.collider_count);
        if (drape_world_get_colliders(sim.world, collider_ids.data(), collider_ids.size(), &count) != DRAPE_OK) {
            std::fprintf(stderr, "irrlicht_flag: drape_world_get_colliders failed\n");
            device->drop();
            return 3;
        }
        collider_ids.resize(std::min(count, collider_ids.size()));
        // The view's bounds: the cloth and every collider but the planes, in drape's frame.
        std::vector<drape_real> xyz(3 * (size_t)sim.node_count);
        drape_surface_get_positions(sim.world, sim.surface, xyz.data(), xyz.size());
        double low[3] = {1e300, 1e300, 1e300}, high[3] = {-1e300, -1e300, -1e300};
        for (size_t i = 0; i < xyz.size(); ++i) {
            low[i % 3] = std::min(low[i % 3], (double)xyz[i]);
            high[i % 3] = std::max(high[i % 3], (double)xyz[i]);
        }
        for (size_t c = 0; c < collider_ids.size(); ++c) {
            drape_collider_def g;
            if (drape_collider_get_geometry(sim.world, collider_ids[c], &g) != DRAPE_OK || g.shape == DRAPE_COLLIDER_PLANE)
                continue;
            double lo[3], hi[3];
            collider_bounds(g, lo, hi);
            for (int a = 0; a < 3; ++a) {
                low[a] = std::min(low[a], lo[a]);
                high[a] = std::max(high[a], hi[a]);
            }
        }
        drape_real focus[3];
        double radius = 0;
        for (int a = 0; a < 3; ++a) {
            focus[a] = (drape_real)((low[a] + high[a]) / 2);
            radius += (high[a] - low[a]) * (high[a] - low[a]) / 4;
        }
        radius = std::sqrt(radius);
        for (size_t c = 0; c < collider_ids.size(); ++c) {
            drape_collider_def g;
            drape_collider_get_geometry(sim.world, collider_ids[c], &g);
            drape::irrlicht::ColliderOptions co;
            co.color = collider_color(g.shape);
            co.plane_half_size = (f32)(4 * radius);
            for (int a = 0; a < 3; ++a) co.plane_focus[a] = focus[a];
            drape_result made = DRAPE_OK;
            drape::irrlicht::ColliderSceneNode* node =
                drape::irrlicht::addColliderSceneNode(smgr, sim.world, collider_ids[c], co, 0, -1, &made);
            if (node == 0) {
                std::fprintf(stderr, "irrlicht_flag: collider %zu could not be attached: %s\n", c,
                             drape_result_string(made));
                device->drop();
                return 3;
            }
            collider_nodes.push_back(node);
            collider_start.push_back(node->getAbsolutePosition());
        }
        // The camera looks at the bounds' centre from o.view (drape's frame), far enough for the
        // bounding sphere to fit the vertical field of view.
        const core::vector3df target = drape::irrlicht::to_irrlicht(drape::irrlicht::convention(), focus);
        core::vector3df view((f32)o.view[0], (f32)o.view[1], (f32)-o.view[2]);
        view.normalize();
        const f32 fov = core::PI / 2.5f; // Irrlicht's default
        const f32 distance = (f32)(1.15 * radius / std::sin(fov / 2));
        scene::ICameraSceneNode* camera = smgr->addCameraSceneNode(0, target + view * distance, target);
        camera->setNearValue(0.1f * distance); // a depth range of 1:100 keeps the software z-buffers exact
        camera->setFarValue(10 * distance);
        // A directional light from above, over the camera's right shoulder.
        const core::vector3df right = core::vector3df(0, 1, 0).crossProduct(-view).normalize();
        const core::vector3df from = (view + right * 0.6f + core::vector3df(0, 1.2f, 0)).normalize();
        scene::ILightSceneNode* light = smgr->addLightSceneNode(0, core::vector3df(0, 0, 0), video::SColorf(0.9f, 0.9f, 0.9f));
        light->setLightType(video::ELT_DIRECTIONAL);
        light->setRotation((-from).getHorizontalAngle());
        light->getLightData().AmbientColor = video::SColorf(0.25f, 0.25f, 0.25f);
    } else {
        // The rest flag spans x 0..15 and y 0..10 at z 0; the wind blows it towards -z (Irrlicht).
        scene::ICameraSceneNode* camera =
            smgr->addCameraSceneNode(0, core::vector3df(12.0f, 5.5f, -17.0f), core::vector3df(5.0f, 1.5f, -2.5f));
        camera->setFarValue(500.0f);
        // The mast: the pinned border B2 (l = 0) runs up it from the origin to (0, 10, 0).
        scene::IMesh* mast_mesh = smgr->getGeometryCreator()->createCylinderMesh(0.15f, 21.0f, 12, video::SColor(255, 128, 128, 128));
        scene::IMeshSceneNode* mast = smgr->addMeshSceneNode(mast_mesh, 0, -1, core::vector3df(0.0f, -10.5f, 0.0f));
        mast_mesh->drop();
        mast->getMaterial(0).DiffuseColor = video::SColor(255, 128, 128, 128);
        mast->getMaterial(0).AmbientColor = video::SColor(255, 128, 128, 128);
        // A directional light: Burning's Video attenuates point lights in its own way.
        scene::ILightSceneNode* light = smgr->addLightSceneNode(0, core::vector3df(0, 0, 0), video::SColorf(0.9f, 0.9f, 0.9f));
        light->setLightType(video::ELT_DIRECTIONAL);
        light->setRotation(core::vector3df(40.0f, -30.0f, 0.0f)); // shining down and away from the camera
        // Ambient light on the light, not the scene: Burning's Video adds the scene's ambient
        // without the material's colour, which would wash the cloth out to grey.
        light->getLightData().AmbientColor = video::SColorf(0.2f, 0.2f, 0.2f);
    }

    VertexCheck vertex_check;
    std::memset(&vertex_check, 0, sizeof vertex_check);
    check_vertices(flag->getCloth(), sim, &vertex_check);
    ColliderCheck collider_check;
    std::memset(&collider_check, 0, sizeof collider_check);
    if (!collider_nodes.empty()) check_collider_nodes(sim, collider_ids, collider_nodes, collider_start, &collider_check);
    long iteration = 0;
    long frames = 0;
    int failure = 0;
    while (iteration < o.iterations && device->run()) {
        for (int s = 0; s < o.steps_per_frame && iteration < o.iterations; ++s, ++iteration) {
            // Colliders and pins with a "motion" take the pose of the time this step ends at.
            const double end_time = (double)(iteration + 1) * (double)sim.time_step;
            if (sim.scene.collider_count > 0 && drape_scene_move_colliders(&sim.scene, sim.world, end_time) != DRAPE_SCENE_OK) {
                std::fprintf(stderr, "irrlicht_flag: step %ld: the colliders' motion was refused\n", iteration);
                failure = 3;
                break;
            }
            drape_scene_error motion_error;
            if (sim.scene.moving_pin_count > 0 &&
                drape_scene_apply_motion(&sim.scene, sim.world, sim.surface, end_time, &motion_error) != DRAPE_SCENE_OK) {
                std::fprintf(stderr, "irrlicht_flag: step %ld: the pins' motion was refused\n", iteration);
                failure = 3;
                break;
            }
            const drape_result r = drape_world_step(sim.world, sim.time_step);
            if (r != DRAPE_OK) {
                std::fprintf(stderr, "irrlicht_flag: step %ld: %s\n", iteration, drape_result_string(r));
                failure = 3;
                break;
            }
            if (!collider_ids.empty()) check_clearance(sim, collider_ids, &collider_check);
        }
        if (failure != 0) break;
        for (size_t c = 0; c < collider_nodes.size(); ++c) {
            const drape_result moved = collider_nodes[c]->update();
            if (moved != DRAPE_OK) {
                std::fprintf(stderr, "irrlicht_flag: collider %zu: %s\n", c, drape_result_string(moved));
                failure = 3;
            }
        }
        if (failure != 0) break;
        if (!collider_nodes.empty()) check_collider_nodes(sim, collider_ids, collider_nodes, collider_start, &collider_check);
        const drape_result u = flag->update();
        if (u != DRAPE_OK) {
            std::fprintf(stderr, "irrlicht_flag: update: %s\n", flag->getCloth().getLastMessage());
            failure = 3;
            break;
        }
        check_vertices(flag->getCloth(), sim, &vertex_check);
        draw_frame(driver, smgr);
        ++frames;
    }
    if (failure != 0) {
        device->drop();
        return failure;
    }
    draw_frame(driver, smgr);

    video::IImage* shot = driver->createScreenShot();
    if (shot == 0 || !driver->writeImageToFile(shot, o.screenshot_path)) {
        std::fprintf(stderr, "irrlicht_flag: %s: cannot write the screenshot\n", o.screenshot_path);
        if (shot != 0) shot->drop();
        device->drop();
        return 1;
    }
    shot->drop();
    video::IImage* saved = driver->createImageFromFile(o.screenshot_path);
    if (saved == 0) {
        std::fprintf(stderr, "irrlicht_flag: %s: cannot read the screenshot back\n", o.screenshot_path);
        device->drop();
        return 1;
    }
    const scene::SMeshBuffer* mb = flag->getCloth().getMeshBuffer();
    const PixelCount pixels = count_pixels(saved, projected_box(smgr, mb, saved->getDimension().Width,
                                                                saved->getDimension().Height));
    const std::vector<ColliderPixels> collider_pixels = count_collider_pixels(saved, smgr, collider_nodes);
    saved->drop();

    const double coverage = pixels.box_area > 0 ? (double)pixels.inside / pixels.box_area : 0.0;
    const double outside = pixels.outside_area > 0 ? (double)pixels.outside / pixels.outside_area : 1.0;
    const bool vertices_ok = vertex_check.max_position_error <= position_tolerance &&
                             vertex_check.max_normal_error <= normal_tolerance &&
                             vertex_check.max_uv_error <= uv_tolerance && vertex_check.wrong_colors == 0 &&
                             vertex_check.front_winding_fraction >= min_front_winding_fraction;
    const bool culling_ok = culling_ran && culled_front >= min_cloth_pixels && culled_back == 0;
    const bool screenshot_ok = pixels.inside >= min_cloth_pixels && coverage >= min_bbox_coverage &&
                               outside <= max_outside_fraction;

    std::printf("irrlicht_flag: driver=\"%ls\" vertices=%u iterations=%ld frames=%ld\n", driver->getName(),
                mb->getVertexCount(), iteration, frames);
    std::printf("  check vertices: %s (over %ld frames: max |position error| %.3g <= %.0e, max |normal| error %.3g, "
                "max uv error %.3g, %u wrong colours, front triangles clockwise about their normals %.1f%% >= %.0f%%)\n",
                vertices_ok ? "ok" : "FAILED", vertex_check.frames_checked, vertex_check.max_position_error,
                position_tolerance, vertex_check.max_normal_error, vertex_check.max_uv_error, vertex_check.wrong_colors,
                100 * vertex_check.front_winding_fraction, 100 * min_front_winding_fraction);
    std::printf("  check culling: %s (single-sided cloth at rest: %u pixels from the front, %u from the back)\n",
                culling_ok ? "ok" : "FAILED", culled_front, culled_back);
    std::printf("  check screenshot %s: %s (projected box [%d,%d]-[%d,%d]: %u of %u pixels are cloth, %.1f%% >= %.0f%%; "
                "%u cloth pixels outside it)\n",
                o.screenshot_path, screenshot_ok ? "ok" : "FAILED", pixels.box.UpperLeftCorner.X,
                pixels.box.UpperLeftCorner.Y, pixels.box.LowerRightCorner.X, pixels.box.LowerRightCorner.Y,
                pixels.inside, pixels.box_area, 100 * coverage, 100 * min_bbox_coverage, pixels.outside);
    int passed = (vertices_ok ? 1 : 0) + (culling_ok ? 1 : 0) + (screenshot_ok ? 1 : 0);
    int checks = 3;
    if (!collider_nodes.empty()) {
        const double required = clearance_factor * (double)sim.thickness;
        const bool clearance_ok = collider_check.steps_checked == iteration && collider_check.min_clearance >= required;
        const bool poses_ok = collider_check.frames_checked == frames + 1 && collider_check.max_pose_error <= pose_tolerance &&
                              collider_check.max_extent_shortfall <= extent_tolerance &&
                              collider_check.max_travel >= o.min_travel;
        bool colliders_seen = true;
        for (size_t c = 0; c < collider_pixels.size(); ++c) {
            if (collider_pixels[c].inside < min_collider_pixels || collider_pixels[c].outside > 0) colliders_seen = false;
        }
        std::printf("  check clearance: %s (after each of %ld steps, every node against %zu colliders: smallest signed "
                    "distance %.4f m (to a %s) >= %.1f x thickness = %.4f m)\n",
                    clearance_ok ? "ok" : "FAILED", collider_check.steps_checked, collider_ids.size(),
                    collider_check.min_clearance, shape_name(collider_check.closest_shape), clearance_factor, required);
        std::printf("  check collider nodes: %s (over %ld frames, z mirrored back: vertices outside their collider by at "
                    "most %.3g m <= %.0e, extent short by at most %.2g%% <= %.0f%%; the nodes moved up to %.3f m >= %.3f m)\n",
                    poses_ok ? "ok" : "FAILED", collider_check.frames_checked, collider_check.max_pose_error,
                    pose_tolerance, 100 * collider_check.max_extent_shortfall, 100 * extent_tolerance,
                    collider_check.max_travel, o.min_travel);
        std::printf("  check collider pixels: %s (", colliders_seen ? "ok" : "FAILED");
        for (size_t c = 0; c < collider_pixels.size(); ++c) {
            const ColliderPixels& cp = collider_pixels[c];
            std::printf("%s%s [%d,%d]-[%d,%d]: %u of %u pixels its colour >= %u", c > 0 ? "; " : "", shape_name(cp.shape),
                        cp.box.UpperLeftCorner.X, cp.box.UpperLeftCorner.Y, cp.box.LowerRightCorner.X,
                        cp.box.LowerRightCorner.Y, cp.inside, cp.box_area, min_collider_pixels);
            if (cp.shape != DRAPE_COLLIDER_PLANE) std::printf(", %u outside", cp.outside);
        }
        std::printf(")\n");
        passed += (clearance_ok ? 1 : 0) + (poses_ok ? 1 : 0) + (colliders_seen ? 1 : 0);
        checks += 3;
    }
    std::printf("irrlicht_flag: %d passed, %d failed\n", passed, checks - passed);
    device->drop();
    drape_world_destroy(sim.world);
    std::free(sim.memory);
    return passed == checks ? 0 : 4;
}
