// Meshes loaded the way OMPL.app loads them (RigidBodyGeometry + detail/assimpUtil):
// assimp with OMPL.app's post-processing flags, node transforms applied from the root
// (which holds assimp's COLLADA unit scale and up-axis conversion), triangles for FCL,
// and the robot centre as the mean of every loaded vertex (getRobotCenter).
#pragma once

#include <array>
#include <string>
#include <vector>

namespace runner
{
    using Vec3 = std::array<double, 3>;

    struct LoadedMesh
    {
        std::string path;
        std::vector<Vec3> triangles;     // 3 corners per triangle, world (file) coordinates
        Vec3 vertexMean{0.0, 0.0, 0.0};  // mean of all vertices of all meshes (any primitive)
        unsigned long vertexCount = 0;   // vertices of all meshes, counted as in the mean
        unsigned int meshCount = 0;
        unsigned long faceCount = 0;     // faces of any primitive type
        Vec3 triangleMin{0.0, 0.0, 0.0}, triangleMax{0.0, 0.0, 0.0};
        Vec3 vertexMin{0.0, 0.0, 0.0}, vertexMax{0.0, 0.0, 0.0};
    };

    /// Load a mesh file with assimp as OMPL.app does; throws std::runtime_error naming the
    /// file when assimp fails or the file has no mesh.
    LoadedMesh loadMesh(const std::string &path);

    /// The mesh facts as one JSON object (used by --describe and by the Python tests).
    std::string describeJson(const LoadedMesh &mesh);
}  // namespace runner
