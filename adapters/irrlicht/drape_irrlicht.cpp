/* drape: the Irrlicht adapter. See drape_irrlicht.h. MIT licence: see LICENSE. */
#include "drape_irrlicht.h"

#include <cmath>
#include <cstddef>

namespace drape {
namespace irrlicht {

static_assert(sizeof(irr::video::S3DVertex) == 36, "S3DVertex is expected to be 36 bytes");
static_assert(offsetof(irr::video::S3DVertex, Pos) == 0, "S3DVertex::Pos offset");
static_assert(offsetof(irr::video::S3DVertex, Normal) == 12, "S3DVertex::Normal offset");
static_assert(offsetof(irr::video::S3DVertex, Color) == 24, "S3DVertex::Color offset");
static_assert(offsetof(irr::video::S3DVertex, TCoords) == 28, "S3DVertex::TCoords offset");
static_assert(sizeof(irr::video::SColor) == 4, "SColor is one u32");

static const uint32_t max_vertices_16bit = 65536;

drape_vertex_convention convention()
{
    // Unity's preset is the same left-handed, y-up, z-forward, clockwise frame; Irrlicht differs
    // only in its texture origin.
    drape_vertex_convention result;
    (void)drape_vertex_get_preset(DRAPE_VERTEX_PRESET_UNITY, &result);
    result.uv_origin = DRAPE_VERTEX_UV_TOP_LEFT;
    return result;
}

drape_vertex_desc vertex_desc(bool two_sided)
{
    drape_vertex_desc desc = drape_vertex_default_desc();
    desc.layout.stride = sizeof(irr::video::S3DVertex);
    desc.layout.position.format = DRAPE_VERTEX_FORMAT_FLOAT32;
    desc.layout.position.offset = offsetof(irr::video::S3DVertex, Pos);
    desc.layout.normal.format = DRAPE_VERTEX_FORMAT_FLOAT32;
    desc.layout.normal.offset = offsetof(irr::video::S3DVertex, Normal);
    desc.layout.color.format = DRAPE_VERTEX_FORMAT_ARGB8_U32;
    desc.layout.color.offset = offsetof(irr::video::S3DVertex, Color);
    desc.layout.uv.format = DRAPE_VERTEX_FORMAT_FLOAT32;
    desc.layout.uv.offset = offsetof(irr::video::S3DVertex, TCoords);
    desc.convention = convention();
    desc.two_sided = two_sided ? 1 : 0;
    desc.index_size = sizeof(irr::u16);
    return desc;
}

irr::core::vector3df to_irrlicht(const drape_vertex_convention& convention, const drape_real xyz[3])
{
    float out[3];
    for (int axis = 0; axis < 3; ++axis) {
        const int32_t source = convention.axes[axis];
        const drape_real value = xyz[(source < 0 ? -source : source) - 1];
        out[axis] = (float)((source < 0 ? -value : value) * convention.unit_scale);
    }
    return irr::core::vector3df(out[0], out[1], out[2]);
}

ClothOptions::ClothOptions()
    : two_sided(true), diagonal(DRAPE_VERTEX_DIAGONAL_ALTERNATE), write_only_moved_rows(true),
      color(255, 255, 255, 255)
{
    uv_scale[0] = 1;
    uv_scale[1] = 1;
}

ClothMeshBuffer::ClothMeshBuffer()
    : buffer_(new irr::scene::SMeshBuffer()), world_(0), surface_(), desc_(vertex_desc(true)), sizes_(),
      tracker_(), use_tracker_(false), attached_(false), report_(), message_("")
{
    report_.message = "";
}

ClothMeshBuffer::~ClothMeshBuffer()
{
    buffer_->drop();
}

drape_result ClothMeshBuffer::fail(drape_result result, const char* message)
{
    message_ = message;
    return result;
}

drape_result ClothMeshBuffer::attach(const drape_world* world, drape_surface_id surface, const ClothOptions& options)
{
    attached_ = false;
    buffer_->Vertices.set_used(0);
    buffer_->Indices.set_used(0);
    buffer_->BoundingBox.reset(0, 0, 0);
    buffer_->setDirty();

    drape_vertex_desc desc = vertex_desc(options.two_sided);
    desc.diagonal = options.diagonal;
    desc.uv_scale[0] = options.uv_scale[0];
    desc.uv_scale[1] = options.uv_scale[1];
    const irr::video::SColor c = options.color;
    desc.color[0] = (drape_real)c.getRed() / 255;
    desc.color[1] = (drape_real)c.getGreen() / 255;
    desc.color[2] = (drape_real)c.getBlue() / 255;
    desc.color[3] = (drape_real)c.getAlpha() / 255;

    drape_vertex_sizes sizes;
    drape_result result = drape_vertex_query_surface(&desc, world, surface, &sizes, &report_);
    if (result != DRAPE_OK) {
        return fail(result, report_.message);
    }
    if (sizes.vertex_count > max_vertices_16bit) {
        return fail(DRAPE_ERROR_INVALID_ARGUMENT,
                    "the surface needs more than 65536 vertices, beyond SMeshBuffer's 16-bit indices");
    }
    drape_surface_info info;
    result = drape_surface_get_info(world, surface, &info);
    if (result != DRAPE_OK) {
        return fail(result, "drape_surface_get_info refused the surface");
    }

    buffer_->Vertices.set_used(sizes.vertex_count);
    buffer_->Indices.set_used(sizes.index_count);
    result = drape_vertex_write_indices(&desc, info.resolution[0], info.resolution[1], buffer_->Indices.pointer(),
                                        sizes.index_bytes, &report_);
    if (result != DRAPE_OK) {
        buffer_->Vertices.set_used(0);
        buffer_->Indices.set_used(0);
        return fail(result, report_.message);
    }

    desc_ = desc;
    sizes_ = sizes;
    world_ = world;
    surface_ = surface;
    scratch_.assign(sizes.scratch_reals, 0);
    use_tracker_ = options.write_only_moved_rows;
    if (use_tracker_) {
        row_hashes_.assign((size_t)info.resolution[1], 0);
        (void)drape_vertex_tracker_init(&tracker_, row_hashes_.data(), row_hashes_.size());
    }
    attached_ = true;
    result = update();
    if (result != DRAPE_OK) {
        attached_ = false;
        buffer_->Vertices.set_used(0);
        buffer_->Indices.set_used(0);
    }
    return result;
}

drape_result ClothMeshBuffer::update()
{
    if (!attached_) {
        return fail(DRAPE_ERROR_INVALID_ARGUMENT, "the cloth mesh buffer is not attached to a surface");
    }
    const drape_result result = drape_vertex_write_surface(
        &desc_, world_, surface_, use_tracker_ ? &tracker_ : 0, scratch_.data(), scratch_.size(),
        buffer_->Vertices.pointer(), sizes_.vertex_bytes, &report_);
    if (result != DRAPE_OK) {
        return fail(result, report_.message);
    }
    message_ = "";
    if (report_.vertices_written > 0) {
        buffer_->recalculateBoundingBox();
        buffer_->setDirty(irr::scene::EBT_VERTEX);
    }
    return DRAPE_OK;
}

ClothSceneNode::ClothSceneNode(irr::scene::ISceneNode* parent, irr::scene::ISceneManager* manager, irr::s32 id)
    : irr::scene::ISceneNode(parent, manager, id)
{
    irr::video::SMaterial& material = cloth_.getMeshBuffer()->Material;
    material.Lighting = true;
    material.BackfaceCulling = true;
    material.ColorMaterial = irr::video::ECM_DIFFUSE;
}

drape_result ClothSceneNode::attach(const drape_world* world, drape_surface_id surface, const ClothOptions& options)
{
    // OpenGL and Direct3D light the vertex colour (ColorMaterial); Burning's Video lights the
    // material colours only, so both carry the cloth colour.
    irr::video::SMaterial& material = cloth_.getMeshBuffer()->Material;
    material.DiffuseColor = options.color;
    material.AmbientColor = options.color;
    return cloth_.attach(world, surface, options);
}

drape_result ClothSceneNode::update()
{
    return cloth_.update();
}

void ClothSceneNode::OnRegisterSceneNode()
{
    if (IsVisible) {
        SceneManager->registerNodeForRendering(this, irr::scene::ESNRP_SOLID);
    }
    ISceneNode::OnRegisterSceneNode();
}

void ClothSceneNode::render()
{
    if (!cloth_.isAttached()) {
        return;
    }
    irr::video::IVideoDriver* driver = SceneManager->getVideoDriver();
    driver->setTransform(irr::video::ETS_WORLD, AbsoluteTransformation);
    driver->setMaterial(cloth_.getMeshBuffer()->Material);
    driver->drawMeshBuffer(cloth_.getMeshBuffer());
}

const irr::core::aabbox3d<irr::f32>& ClothSceneNode::getBoundingBox() const
{
    return cloth_.getMeshBuffer()->getBoundingBox();
}

irr::u32 ClothSceneNode::getMaterialCount() const
{
    return 1;
}

irr::video::SMaterial& ClothSceneNode::getMaterial(irr::u32 index)
{
    (void)index;
    return cloth_.getMeshBuffer()->Material;
}

namespace {

/* Makes a Node under parent (the root when 0), attaches it to the drape object, and hands it to
 * the scene graph; 0 and the reason in *result when that fails. */
template <class Node, class Handle, class Options>
Node* add_attached_node(irr::scene::ISceneManager* manager, const drape_world* world, Handle handle,
                        const Options& options, irr::scene::ISceneNode* parent, irr::s32 id, drape_result* result)
{
    if (manager == 0) {
        if (result != 0) {
            *result = DRAPE_ERROR_INVALID_ARGUMENT;
        }
        return 0;
    }
    Node* node = new Node(parent != 0 ? parent : manager->getRootSceneNode(), manager, id);
    const drape_result attached = node->attach(world, handle, options);
    if (result != 0) {
        *result = attached;
    }
    if (attached != DRAPE_OK) {
        node->remove();
        node->drop();
        return 0;
    }
    node->drop(); // the parent keeps the node alive
    return node;
}

} // namespace

ClothSceneNode* addClothSceneNode(irr::scene::ISceneManager* manager, const drape_world* world,
                                  drape_surface_id surface, const ClothOptions& options,
                                  irr::scene::ISceneNode* parent, irr::s32 id, drape_result* result)
{
    return add_attached_node<ClothSceneNode>(manager, world, surface, options, parent, id, result);
}

ColliderOptions::ColliderOptions() : color(255, 170, 170, 175), plane_half_size(5), tessellation(24)
{
    plane_focus[0] = 0;
    plane_focus[1] = 0;
    plane_focus[2] = 0;
}

ColliderSceneNode::ColliderSceneNode(irr::scene::ISceneNode* parent, irr::scene::ISceneManager* manager, irr::s32 id)
    : irr::scene::ISceneNode(parent, manager, id), world_(0), collider_(), geometry_(drape_default_collider_def()),
      box_(0, 0, 0, 0, 0, 0)
{
}

/// A direction of drape's frame in Irrlicht's, of unit length.
static irr::core::vector3df direction_to_irrlicht(const drape_real d[3])
{
    irr::core::vector3df v = to_irrlicht(convention(), d);
    return v.normalize();
}

drape_result ColliderSceneNode::attach(const drape_world* world, drape_collider_id collider,
                                       const ColliderOptions& options)
{
    removeAll();
    parts_.clear();
    world_ = 0;
    drape_collider_def g;
    const drape_result result = drape_collider_get_geometry(world, collider, &g);
    if (result != DRAPE_OK) {
        return result;
    }
    world_ = world;
    collider_ = collider;
    geometry_ = g;
    options_ = options;
    irr::scene::ISceneManager* smgr = SceneManager;
    const irr::scene::IGeometryCreator* creator = smgr->getGeometryCreator();
    const irr::s32 tess = (irr::s32)(options.tessellation < 3 ? 3 : options.tessellation);
    switch (g.shape) {
    case DRAPE_COLLIDER_SPHERE:
        parts_.push_back(smgr->addSphereSceneNode((irr::f32)g.radius, tess, this));
        break;
    case DRAPE_COLLIDER_CAPSULE: {
        const drape_real d[3] = {g.b[0] - g.a[0], g.b[1] - g.a[1], g.b[2] - g.a[2]};
        const irr::f32 length = (irr::f32)std::sqrt((double)(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
        // The cylinder runs along +y from the node's origin (the end a) to b; a sphere closes each end.
        irr::scene::IMesh* mesh = creator->createCylinderMesh((irr::f32)g.radius, length, (irr::u32)tess,
                                                              options.color, false);
        // Irrlicht 1.8 tilts the normals of the cylinder's top ring upwards (as for a cap it was not
        // asked for), which shades the side like a cone: make every normal radial.
        for (irr::u32 b = 0; b < mesh->getMeshBufferCount(); ++b) {
            irr::scene::IMeshBuffer* mb = mesh->getMeshBuffer(b);
            for (irr::u32 v = 0; v < mb->getVertexCount(); ++v) {
                const irr::core::vector3df p = mb->getPosition(v);
                mb->getNormal(v) = irr::core::vector3df(p.X, 0, p.Z).normalize();
            }
        }
        parts_.push_back(smgr->addMeshSceneNode(mesh, this));
        mesh->drop();
        parts_.push_back(smgr->addSphereSceneNode((irr::f32)g.radius, tess, this));
        parts_.push_back(smgr->addSphereSceneNode((irr::f32)g.radius, tess, this, -1, irr::core::vector3df(0, length, 0)));
        break;
    }
    case DRAPE_COLLIDER_BOX:
        // A unit cube (corners at +-0.5) scaled to the full extents along the box's own axes.
        parts_.push_back(smgr->addCubeSceneNode(1.0f, this, -1, irr::core::vector3df(0, 0, 0),
                                                irr::core::vector3df(0, 0, 0),
                                                irr::core::vector3df((irr::f32)(2 * g.half_extents[0]),
                                                                     (irr::f32)(2 * g.half_extents[1]),
                                                                     (irr::f32)(2 * g.half_extents[2]))));
        break;
    default: { // DRAPE_COLLIDER_PLANE: a square in the node's x-z plane, its normal the node's +y
        const irr::u32 tiles = 32; // small triangles: the plain software driver drops those reaching behind the camera
        const irr::f32 tile = 2 * options.plane_half_size / (irr::f32)tiles;
        irr::scene::IMesh* mesh = creator->createPlaneMesh(irr::core::dimension2df(tile, tile),
                                                           irr::core::dimension2du(tiles, tiles));
        parts_.push_back(smgr->addMeshSceneNode(mesh, this));
        mesh->drop();
        break;
    }
    }
    for (irr::u32 i = 0; i < parts_.size(); ++i) {
        irr::scene::IMeshSceneNode* part = parts_[i];
        smgr->getMeshManipulator()->setVertexColors(part->getMesh(), options.color);
        // Burning's Video lights the material colours, the other drivers the vertex colours.
        irr::video::SMaterial& material = part->getMaterial(0);
        material.Lighting = true;
        material.DiffuseColor = options.color;
        material.AmbientColor = options.color;
        material.ColorMaterial = irr::video::ECM_DIFFUSE;
        material.BackfaceCulling = g.shape != DRAPE_COLLIDER_PLANE; // a plane is seen from both sides
    }
    return update();
}

drape_result ColliderSceneNode::update()
{
    if (world_ == 0) {
        return DRAPE_ERROR_INVALID_ARGUMENT;
    }
    drape_collider_def g;
    const drape_result result = drape_collider_get_geometry(world_, collider_, &g);
    if (result != DRAPE_OK) {
        return result;
    }
    geometry_ = g;
    const drape_vertex_convention frame = convention();
    // The node's origin and its axes (columns of the rotation) in Irrlicht's frame. Negating z
    // turns drape's right-handed axes into a left-handed set, so the third axis is re-derived
    // (boxes and the other shapes are symmetric under it): the rotation stays proper.
    irr::core::vector3df origin, x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
    switch (g.shape) {
    case DRAPE_COLLIDER_SPHERE:
        origin = to_irrlicht(frame, g.center);
        break;
    case DRAPE_COLLIDER_CAPSULE: {
        origin = to_irrlicht(frame, g.a);
        y = to_irrlicht(frame, g.b) - origin;
        y.normalize();
        break;
    }
    case DRAPE_COLLIDER_BOX:
        origin = to_irrlicht(frame, g.center);
        x = direction_to_irrlicht(&g.axes[0]);
        y = direction_to_irrlicht(&g.axes[3]);
        z = direction_to_irrlicht(&g.axes[6]);
        if (x.crossProduct(y).dotProduct(z) < 0) z = -z;
        break;
    default: {
        drape_real along = 0;
        for (int i = 0; i < 3; ++i) along += (options_.plane_focus[i] - g.point[i]) * g.normal[i];
        drape_real centre[3];
        for (int i = 0; i < 3; ++i) centre[i] = options_.plane_focus[i] - along * g.normal[i];
        origin = to_irrlicht(frame, centre);
        y = direction_to_irrlicht(g.normal);
        break;
    }
    }
    if (g.shape == DRAPE_COLLIDER_CAPSULE || g.shape == DRAPE_COLLIDER_PLANE) {
        // Any x perpendicular to y; then z = x cross y makes (x, y, z) a proper rotation.
        const irr::core::vector3df reference = std::fabs(y.X) < 0.9f ? irr::core::vector3df(1, 0, 0)
                                                                      : irr::core::vector3df(0, 0, 1);
        x = reference - y * reference.dotProduct(y);
        x.normalize();
        z = x.crossProduct(y);
    }
    irr::core::matrix4 rotation; // Irrlicht keeps the image of each axis in M[0..2], M[4..6], M[8..10]
    rotation[0] = x.X; rotation[1] = x.Y; rotation[2] = x.Z;
    rotation[4] = y.X; rotation[5] = y.Y; rotation[6] = y.Z;
    rotation[8] = z.X; rotation[9] = z.Y; rotation[10] = z.Z;
    setPosition(origin);
    setRotation(rotation.getRotationDegrees());
    updateAbsolutePosition();
    for (irr::u32 i = 0; i < parts_.size(); ++i) {
        parts_[i]->updateAbsolutePosition();
    }
    return DRAPE_OK;
}

void ColliderSceneNode::OnRegisterSceneNode()
{
    ISceneNode::OnRegisterSceneNode(); // the children, while visible
}

void ColliderSceneNode::render()
{
}

const irr::core::aabbox3d<irr::f32>& ColliderSceneNode::getBoundingBox() const
{
    return box_;
}

ColliderSceneNode* addColliderSceneNode(irr::scene::ISceneManager* manager, const drape_world* world,
                                        drape_collider_id collider, const ColliderOptions& options,
                                        irr::scene::ISceneNode* parent, irr::s32 id, drape_result* result)
{
    return add_attached_node<ColliderSceneNode>(manager, world, collider, options, parent, id, result);
}

} // namespace irrlicht
} // namespace drape
