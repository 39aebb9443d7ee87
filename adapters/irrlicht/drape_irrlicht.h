/* drape: the Irrlicht adapter (C++11, Irrlicht 1.8). Maps a drape surface into an
 * irr::scene::SMeshBuffer of irr::video::S3DVertex each frame through the vertex adapter
 * (drape/drape_vertex.h), and offers the scene node a game adds to its scene graph. Uses only
 * the public drape headers. MIT licence: see LICENSE.
 *
 * Irrlicht's conventions, and where they are stated:
 * - Left-handed, +x right, +y up, +z forward (into the screen): "the convention used by Unity,
 *   DirectX and Irrlicht" (api.luanti.org/coordinate-system, Luanti being an Irrlicht game).
 *   drape is right-handed with +z towards the viewer, so Irrlicht's z is drape's -z.
 * - Clockwise front faces: the OpenGL driver sets glFrontFace(GL_CW) in
 *   COpenGLDriver::genericDriverInit to match its Direct3D drivers, whose default cull mode
 *   D3DCULL_CCW removes counter-clockwise triangles; the software renderers cull alike.
 * - Texture coordinate (0, 0) is the top-left texel: images are kept top row first and the
 *   OpenGL driver flips only render-target textures (its TextureFlipMatrix), as in Direct3D.
 * - One unit is whatever the game says; this adapter keeps drape's metres (unit_scale 1).
 * - S3DVertex is Pos (3 x f32, offset 0), Normal (3 x f32, 12), Color (SColor, a native
 *   0xAARRGGBB u32, 24), TCoords (2 x f32, 28): 36 bytes (irrlicht/S3DVertex.h).
 *   SMeshBuffer holds 16-bit indices, so a cloth has at most 65536 vertices.
 *
 * Use: create the world and surface, add a ClothSceneNode with addClothSceneNode(), and after
 * each batch of drape_world_step() calls call node->update() before drawing. */
#ifndef DRAPE_IRRLICHT_H
#define DRAPE_IRRLICHT_H

#include <drape/drape.h>
#include <drape/drape_vertex.h>

#include <irrlicht.h>

#include <vector>

namespace drape {
namespace irrlicht {

/// Irrlicht's convention for the vertex adapter: left-handed, y up, z forward, metres, CW front, UV top-left.
drape_vertex_convention convention();

/// A vertex desc that writes irr::video::S3DVertex with 16-bit indices in Irrlicht's convention.
drape_vertex_desc vertex_desc(bool two_sided);

/// The Irrlicht position of a drape point under a convention (its axis permutation and unit scale).
irr::core::vector3df to_irrlicht(const drape_vertex_convention& convention, const drape_real xyz[3]);

/// How a cloth mesh is built; the defaults suit a flag or a curtain seen from both sides.
struct ClothOptions {
    bool two_sided;                      ///< a back copy of every vertex and triangle (default true)
    int32_t diagonal;                    ///< DRAPE_VERTEX_DIAGONAL_*; default ALTERNATE
    bool write_only_moved_rows;          ///< update() rewrites only the rows that moved (default true)
    irr::video::SColor color;            ///< vertex colour; default opaque white
    float uv_scale[2];                   ///< texture repeats along k and l; default 1
    /// The defaults above.
    ClothOptions();
};

/// An SMeshBuffer mirroring one drape surface: indices written by attach(), vertices by update().
class ClothMeshBuffer {
public:
    /// An empty, unattached buffer.
    ClothMeshBuffer();
    /// Drops the SMeshBuffer (it lives on while someone else holds a grab()).
    ~ClothMeshBuffer();

    /// Sizes the buffer for a live surface and writes its indices and current vertices; on error
    /// the buffer is left empty and lastMessage() says why.
    drape_result attach(const drape_world* world, drape_surface_id surface,
                        const ClothOptions& options = ClothOptions());
    /// Copies the surface's current shape into the vertices, refreshes the bounding box and marks
    /// the vertices dirty for hardware buffers; on error the previous vertices stay.
    drape_result update();

    /// The mesh buffer (owned by this object; grab() it to keep it longer).
    irr::scene::SMeshBuffer* getMeshBuffer() const { return buffer_; }
    /// The desc the vertices are written with (layout, convention, options).
    const drape_vertex_desc& getDesc() const { return desc_; }
    /// What the last attach() or update() wrote (vertex range, rows, replaced values).
    const drape_vertex_report& getLastReport() const { return report_; }
    /// "" after a success, else one sentence about the last failure.
    const char* getLastMessage() const { return message_; }
    /// true after a successful attach().
    bool isAttached() const { return attached_; }

private:
    ClothMeshBuffer(const ClothMeshBuffer&);
    ClothMeshBuffer& operator=(const ClothMeshBuffer&);
    drape_result fail(drape_result result, const char* message);

    irr::scene::SMeshBuffer* buffer_;
    const drape_world* world_;
    drape_surface_id surface_;
    drape_vertex_desc desc_;
    drape_vertex_sizes sizes_;
    drape_vertex_tracker tracker_;
    bool use_tracker_;
    bool attached_;
    std::vector<drape_real> scratch_;
    std::vector<uint64_t> row_hashes_;
    drape_vertex_report report_;
    const char* message_;
};

/// A scene node that draws one drape surface; call update() after stepping the world.
class ClothSceneNode : public irr::scene::ISceneNode {
public:
    /// A node under parent; attach() it to a surface before it draws anything.
    ClothSceneNode(irr::scene::ISceneNode* parent, irr::scene::ISceneManager* manager, irr::s32 id = -1);

    /// Binds the node to a surface (see ClothMeshBuffer::attach()).
    drape_result attach(const drape_world* world, drape_surface_id surface,
                        const ClothOptions& options = ClothOptions());
    /// Copies the surface's current shape into the node's mesh buffer.
    drape_result update();
    /// The node's mesh buffer and its drape bookkeeping.
    ClothMeshBuffer& getCloth() { return cloth_; }

    /// Registers the node for the solid pass while it is visible.
    void OnRegisterSceneNode() override;
    /// Draws the mesh buffer with the node's absolute transformation.
    void render() override;
    /// The bounding box of the cloth's current vertices, in node space.
    const irr::core::aabbox3d<irr::f32>& getBoundingBox() const override;
    /// One material: the mesh buffer's.
    irr::u32 getMaterialCount() const override;
    /// The mesh buffer's material (lighting on, back faces culled, vertex colour as diffuse).
    irr::video::SMaterial& getMaterial(irr::u32 index) override;

private:
    ClothMeshBuffer cloth_;
};

/// Adds a ClothSceneNode bound to a surface under parent (the root when NULL); the scene graph
/// owns it. Returns NULL (and fills result when given) if attach() failed.
ClothSceneNode* addClothSceneNode(irr::scene::ISceneManager* manager, const drape_world* world,
                                  drape_surface_id surface, const ClothOptions& options = ClothOptions(),
                                  irr::scene::ISceneNode* parent = 0, irr::s32 id = -1,
                                  drape_result* result = 0);

/// How addColliderSceneNode() draws a collider.
struct ColliderOptions {
    irr::video::SColor color;            ///< vertex and material colour; default light grey
    irr::f32 plane_half_size;            ///< a plane is drawn as a square of side 2 plane_half_size m (default 5)
    drape_real plane_focus[3];           ///< the square is centred where this drape point projects onto the plane
    irr::u32 tessellation;               ///< segments around spheres and capsules (default 24)
    /// The defaults above (focus at drape's origin).
    ColliderOptions();
};

/// A drape collider drawn with Irrlicht's own nodes, as children of this (empty) node: a sphere
/// by a sphere scene node, a capsule by a cylinder mesh and two spheres, a box by a unit cube
/// scene node scaled to its extents, a plane by a flat square mesh. update() reads the collider's
/// current geometry with drape_collider_get_geometry() and poses the node in Irrlicht's frame
/// (drape's z negated), so a moving collider is followed when update() is called every frame.
class ColliderSceneNode : public irr::scene::ISceneNode {
public:
    /// A node under parent; attach() it to a collider before it draws anything.
    ColliderSceneNode(irr::scene::ISceneNode* parent, irr::scene::ISceneManager* manager, irr::s32 id = -1);

    /// Builds the child nodes for a live collider (its shape and sizes never change) and poses them.
    drape_result attach(const drape_world* world, drape_collider_id collider,
                        const ColliderOptions& options = ColliderOptions());
    /// Poses the node at the collider's current geometry and updates the absolute transformations.
    drape_result update();
    /// The geometry the last attach() or update() read, in drape's frame.
    const drape_collider_def& getGeometry() const { return geometry_; }
    /// The child mesh nodes that draw the collider (1 for a sphere, box or plane, 3 for a capsule).
    const irr::core::array<irr::scene::IMeshSceneNode*>& getParts() const { return parts_; }

    /// Registers the children while the node is visible; the node itself draws nothing.
    void OnRegisterSceneNode() override;
    /// Nothing: the children draw the collider.
    void render() override;
    /// An empty box at the node's origin (the children carry their own boxes).
    const irr::core::aabbox3d<irr::f32>& getBoundingBox() const override;

private:
    const drape_world* world_;
    drape_collider_id collider_;
    drape_collider_def geometry_;
    ColliderOptions options_;
    irr::core::array<irr::scene::IMeshSceneNode*> parts_;
    irr::core::aabbox3d<irr::f32> box_;
};

/// Adds a ColliderSceneNode bound to a collider under parent (the root when NULL); the scene graph
/// owns it. Returns NULL (and fills result when given) if attach() failed.
ColliderSceneNode* addColliderSceneNode(irr::scene::ISceneManager* manager, const drape_world* world,
                                        drape_collider_id collider, const ColliderOptions& options = ColliderOptions(),
                                        irr::scene::ISceneNode* parent = 0, irr::s32 id = -1,
                                        drape_result* result = 0);

} // namespace irrlicht
} // namespace drape

#endif
